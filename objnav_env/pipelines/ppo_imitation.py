"""Imitation warm start for PPO (the PIRLNav recipe: imitate first, then reinforce).

The teacher is a frontier explorer (:mod:`objnav_env.agents.frontier_explorer`; ``--teacher``
``frontier`` or the uncertainty-aware ``frontier_verify``): not privileged, its action is a
function of the same map the ego crops are made of, so a policy can learn it from them.
``collect --perception/--method/--tuning`` collect where perception makes mistakes
while the settings (the observation) stay those of the policy being trained.

``collect`` runs teacher episodes on training scenes and stores the ``ego_maps``
observations, the teacher's actions and the discounted returns; with ``--student`` it is
DAgger: the student drives (with probability 1 − ``beta``) and the teacher labels every
state. ``pretrain`` fits a fresh PPO policy's action mean to the teacher's actions (MSE)
and its value head to the returns, and saves it as an SB3 checkpoint that ``train.py
--init`` fine-tunes with PPO.

Examples:
    python -m objnav_env.pipelines.ppo_imitation collect --episodes 0:300 --out data/bc/teacher_0.npz
    python -m objnav_env.pipelines.ppo_imitation pretrain --data data/bc/*.npz --out runs/ppo/bc.zip

``pretrain --widen CHECKPOINT`` starts from a trained policy with fewer input channels or
task values (``ppo_gt`` for the belief observation): its weights are copied where the inputs
match (channels by name, ``target`` onto ``accepted``; task values by position) and the new
inputs start at zero weight, so the widened policy acts exactly like the old one until the
new inputs carry something.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from objnav_env.agents import POLICIES
from objnav_env.agents.base import Policy
from objnav_env.agents.ppo.policy import (
    load_ppo,
)
from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.core.shards import EpisodeShards
from objnav_env.evaluation.rollout import rollout
from objnav_env.pipelines._parser import CommandParser
from objnav_env.training.ppo import make_model, make_vec_env, widen_from


def _episode_range(text: str, total: int) -> list[int]:
    """``START:STOP[:STEP]`` → episode indices (clipped to the split's size)."""
    parts = [int(p) for p in text.split(":")]
    if not 2 <= len(parts) <= 3:
        raise ValueError(f"episode range must be START:STOP[:STEP], got {text!r}")
    start, stop, step = parts[0], parts[1], parts[2] if len(parts) == 3 else 1
    indices = list(range(start, min(stop, total), step))
    if not indices:
        raise ValueError(f"no episodes in {text!r} (the split has {total})")
    return indices


class DaggerPolicy(Policy):
    """Acts like the teacher, or (DAgger) with probability ``1 - beta`` like the student;
    the teacher labels every state either way (:attr:`label`: the last label).

    Args:
        teacher: the labelling policy.
        student: an SB3 model, or None (pure teacher rollouts).
        beta: probability of the teacher's action when a student is given.
        rng: draws the teacher/student choice.
    """

    def __init__(
        self, teacher: Policy, student: Any | None, beta: float, rng: np.random.Generator
    ) -> None:
        self.teacher, self.student, self.beta, self.rng = teacher, student, beta, rng
        self.label: Any = None

    def reset(self) -> None:
        self.teacher.reset()

    def act(self, observation: dict[str, np.ndarray]) -> Any:
        self.label = self.teacher.act(observation)
        if self.student is not None and self.rng.random() >= self.beta:
            action, _ = self.student.predict(observation, deterministic=True)
            return action
        return self.label


def collect(
    settings: PPOSettings,
    episodes: str,
    out: Path,
    max_steps: int = 500,
    student: Path | None = None,
    beta: float = 0.5,
    seed: int = 0,
    progress: bool = True,
    teacher: str = "frontier",
    env_overrides: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Roll out teacher (or DAgger) episodes on the training split and save the samples.

    Each finished episode is kept in ``<out>.parts/`` as it ends
    (:class:`~objnav_env.core.shards.EpisodeShards`), so the same command after a kill
    collects only the episodes it lacks; every episode draws from its own seed, so the output
    equals an uninterrupted run's. The folder is removed once ``out`` is written.

    Args:
        env_overrides: ``gymnasium.make`` options replacing the settings' (perception,
            method, tuning) while collecting.
    """
    kwargs = {**settings.env_kwargs(), **dict(env_overrides or {})}
    kwargs["task"] = {**kwargs.get("task", {}), "max_steps": max_steps}
    env = gym.make(f"objnav_env:{settings.env_id}", split="train", **kwargs)
    model = load_ppo(student, device="cpu") if student is not None else None
    teacher_policy = POLICIES.build(teacher, env=env)
    identity = {
        "env": kwargs,
        "student": str(student) if student else None,
        "beta": beta,
        "seed": seed,
        "teacher": teacher,
        "gamma": settings.gamma,
        "episodes": episodes,
    }
    shards = EpisodeShards(out.with_name(out.name + ".parts"), identity)
    keys = ("local", "global", "task", "action", "return", "episode", "success")
    indices = _episode_range(episodes, len(env.unwrapped.episodes.episodes))
    for index in tqdm(indices, desc="imitation data", disable=not progress):
        if shards.has(index):
            continue
        # One generator per episode: a resumed collection draws what an uninterrupted one does.
        policy = DaggerPolicy(teacher_policy, model, beta, np.random.default_rng([seed, index]))
        episode: dict[str, list] = {k: [] for k in keys}
        rewards = []
        for step in rollout(env, policy, index, seed=seed * 100_003 + index):
            if step.index == 0:
                continue
            for key in ("local", "global", "task"):
                episode[key].append(step.previous_observation[key])
            episode["action"].append(np.asarray(policy.label, dtype=np.float32))
            episode["episode"].append(np.int32(index))
            rewards.append(step.reward)
        returns = np.zeros(len(rewards), dtype=np.float32)
        running = 0.0
        for t in reversed(range(len(rewards))):
            running = rewards[t] + settings.gamma * running
            returns[t] = running
        arrays = {k: np.stack(episode[k]) for k in ("local", "global", "task", "action", "episode")}
        shards.save(
            index,
            {**arrays, "return": returns, "success": np.float64(step.info["metrics"]["success"])},
        )
    env.close()
    parts = [shards.load(index) for index in indices]
    successes = [float(part["success"]) for part in parts]
    buffers = {
        k: [part[k] for part in parts]
        for k in ("local", "global", "task", "action", "return", "episode")
    }
    arrays = {k: np.concatenate(v) for k, v in buffers.items()}
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f".{out.stem}.partial.npz")
    np.savez_compressed(partial, **arrays)
    os.replace(partial, out)
    shutil.rmtree(shards.folder)
    summary = {
        "samples": len(arrays["action"]),
        "episodes": len(successes),
        "success_rate": float(np.mean(successes)),
    }
    labels = {
        "student": str(student) if student else None,
        "beta": beta,
        "teacher": teacher,
        "env_overrides": env_overrides or {},
    }
    out.with_suffix(".json").write_text(json.dumps({**summary, **labels}))
    return summary


def load_samples(paths: list[Path]) -> dict[str, np.ndarray]:
    parts = [np.load(p) for p in paths]
    return {
        k: np.concatenate([p[k] for p in parts])
        for k in ("local", "global", "task", "action", "return")
    }


def pretrain(
    settings: PPOSettings,
    data: list[Path],
    out: Path,
    epochs: int = 8,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
    init: Path | None = None,
    progress: bool = True,
    widen: str | Path | None = None,
) -> dict[str, float]:
    """Fit a PPO policy's action mean and value to the samples; save it as an SB3 zip
    (starting from ``init``, or from ``widen``'s weights on a wider observation) and the
    per-epoch losses beside it (``<out>.losses.json``, the imitation's learning curve)."""
    import torch
    from torch.nn import functional as F

    torch.manual_seed(settings.seed)
    samples = load_samples(data)
    env = make_vec_env(settings, n_envs=1)
    if init is not None:
        model = load_ppo(init, env=env, device="cpu")
    else:
        model = make_model(settings, env)
        if widen is not None:
            widen_from(model, settings, widen)
    policy = model.policy
    parameters = [p for name, p in policy.named_parameters() if name != "log_std"]
    optimiser = torch.optim.Adam(parameters, lr=learning_rate)
    count = len(samples["action"])
    rng = np.random.default_rng(settings.seed)
    returns = torch.as_tensor(samples["return"])
    history = []
    for epoch in tqdm(range(epochs), desc="pretrain", disable=not progress):
        order = rng.permutation(count)
        losses = []
        for start in range(0, count, batch_size):
            batch = order[start : start + batch_size]
            observation = {
                k: torch.as_tensor(samples[k][batch]) for k in ("local", "global", "task")
            }
            observation = policy.obs_to_tensor({k: v.numpy() for k, v in observation.items()})[0]
            target = torch.as_tensor(samples["action"][batch])
            distribution = policy.get_distribution(observation)
            mean = distribution.distribution.mean
            action_loss = F.mse_loss(mean, target)
            value_loss = F.mse_loss(policy.predict_values(observation).squeeze(1), returns[batch])
            loss = action_loss + 0.05 * value_loss
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            losses.append((action_loss.item(), value_loss.item()))
        action_loss, value_loss = np.mean(losses, axis=0)
        history.append(
            {"epoch": epoch + 1, "action_mse": float(action_loss), "value_mse": float(value_loss)}
        )
        if progress:
            print(f"epoch {epoch + 1}: action MSE {action_loss:.4f}, value MSE {value_loss:.3f}")
    out.parent.mkdir(parents=True, exist_ok=True)
    model.save(out)
    out.with_suffix(".losses.json").write_text(
        json.dumps({"samples": count, "learning_rate": learning_rate, "epochs": history}, indent=1)
    )
    env.close()
    return {"samples": count, **(history[-1] if history else {})}


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.split("\n\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    c = commands.add_parser("collect", help="teacher / DAgger rollouts on training episodes")
    c.add_argument("--episodes", default="0:300", help="train episode indices START:STOP[:STEP]")
    c.add_argument("--out", type=Path, required=True)
    c.add_argument("--max-steps", type=int, default=500)
    c.add_argument(
        "--student", type=Path, help="DAgger: a checkpoint that drives with probability 1 - beta"
    )
    c.add_argument("--beta", type=float, default=0.5)
    c.add_argument("--seed", type=int, default=0)
    c.add_argument(
        "--teacher",
        default="frontier",
        help="teacher policy: frontier (default) or frontier_verify",
    )
    c.add_argument(
        "--perception", help="collect with this perception model instead of the settings'"
    )
    c.add_argument("--method", help="collect with this aggregation method instead of the settings'")
    c.add_argument("--tuning", help="collect with this tuning profile (shortest_path or search)")
    p = commands.add_parser("pretrain", help="fit a PPO policy to collected samples")
    p.add_argument("--data", type=Path, nargs="+", required=True)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--epochs", type=int, default=8)
    p.add_argument("--init", type=Path, help="continue from this checkpoint")
    p.add_argument(
        "--lr",
        type=float,
        default=1e-3,
        help="Adam learning rate (default 1e-3; lower when warm-starting)",
    )
    p.add_argument(
        "--widen",
        help="start from this narrower checkpoint's weights (e.g. ppo_gt for belief maps)",
    )
    for sub in (c, p):
        sub.add_argument(
            "--config", type=Path, help="PPO settings JSON (default: the built-in settings)"
        )
        sub.add_argument("--threads", type=int, default=1)
        sub.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(args.threads)
    settings = PPOSettings.load(args.config) if args.config else PPOSettings()
    started = time.time()
    if args.command == "collect":
        overrides = {
            k: getattr(args, k) for k in ("perception", "method", "tuning") if getattr(args, k)
        }
        summary = collect(
            settings,
            args.episodes,
            args.out,
            args.max_steps,
            args.student,
            args.beta,
            args.seed,
            not args.no_progress,
            args.teacher,
            overrides,
        )
    else:
        if args.init and args.widen:
            parser.error("--init and --widen exclude each other")
        summary = pretrain(
            settings,
            args.data,
            args.out,
            args.epochs,
            learning_rate=args.lr,
            init=args.init,
            progress=not args.no_progress,
            widen=args.widen,
        )
    print(json.dumps({**summary, "seconds": round(time.time() - started, 1)}))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
