"""PPO training on ground truth: vectorised envs, the model, and the callbacks ``train.py`` uses."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from objnav_env.agents.ppo.extractor import EgoMapExtractor
from objnav_env.agents.ppo.policy import PPOPolicy, load_ppo
from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.core.metrics import summarize
from objnav_env.integrations.sb3_vec_env import InlineSubprocVecEnv
from objnav_env.evaluation.rollout import run_episodes


def make_vec_env(settings: PPOSettings, n_envs: int | None = None, split: str = "train") -> VecEnv:
    """The training envs: Ray actors (``vec_env="ray"``); for more than one env, env 0 in this
    process and the rest in spawned workers (``"inline"``, the default,
    :class:`~objnav_env.integrations.sb3_vec_env.InlineSubprocVecEnv`) or every env in a worker
    (``"subproc"``, SB3's ``SubprocVecEnv``); one env alone runs in this process."""

    count = settings.n_envs if n_envs is None else n_envs
    if settings.vec_env == "ray":
        from objnav_env.pipelines.ray_vec_env import RayVecEnv

        return RayVecEnv(f"objnav_env:{settings.env_id}", count, {"split": split, **settings.env_kwargs()},
                         seed=settings.seed, address=settings.ray_address or None)
    return sb3_make_vec_env(
        f"objnav_env:{settings.env_id}",
        n_envs=count,
        seed=settings.seed,
        env_kwargs={"split": split, **settings.env_kwargs()},
        vec_env_cls=(InlineSubprocVecEnv if settings.vec_env == "inline" else SubprocVecEnv) if count > 1 else DummyVecEnv,
        vec_env_kwargs={"start_method": "spawn"} if count > 1 else None,
    )


def make_model(settings: PPOSettings, env: VecEnv, tensorboard: Path | None = None) -> PPO:
    """A fresh PPO model with the ego-map extractor."""
    return PPO(
        "MultiInputPolicy",
        env,
        n_steps=settings.n_steps,
        batch_size=settings.batch_size,
        n_epochs=settings.n_epochs,
        learning_rate=settings.learning_rate,
        gamma=settings.gamma,
        gae_lambda=settings.gae_lambda,
        clip_range=settings.clip_range,
        ent_coef=settings.ent_coef,
        vf_coef=settings.vf_coef,
        max_grad_norm=settings.max_grad_norm,
        policy_kwargs={
            "features_extractor_class": EgoMapExtractor,
            "features_extractor_kwargs": {
                "widths": settings.widths,
                "map_features": settings.map_features,
                "task_features": settings.task_features,
            },
            "net_arch": {"pi": list(settings.net_arch), "vf": list(settings.net_arch)},
            "log_std_init": settings.log_std_init,
        },
        tensorboard_log=str(tensorboard) if tensorboard else None,
        seed=settings.seed,
        device="cpu",
        verbose=0,
    )


def evaluate_policy_on_val(model: PPO, env: gym.Env, episodes: int, deterministic: bool = True) -> dict[str, float]:
    """SR / SPL (%) of ``model`` on the first ``episodes`` val episodes of ``env``."""
    policy = PPOPolicy.from_model(model, deterministic)
    return summarize(run_episodes(env, policy, range(episodes), "val", progress=False))


class UpdateThreads(BaseCallback):
    """Torch settings by phase: ``settings.threads`` while the envs step (the policy's forward
    passes share the cores with the env workers), ``settings.update_threads`` for the PPO
    update between rollouts (the workers wait then). Rollouts also run the policy without
    oneDNN (mkldnn), whose per-call overhead made a forward pass of the small ego-map CNN
    on 2 observations 1.3 ms instead of 1.0 ms; the updates' large batches keep it."""

    def __init__(self, settings: PPOSettings) -> None:
        super().__init__()
        self.rollout_threads, self.update_threads = settings.threads, settings.update_threads

    def _on_rollout_start(self) -> None:
        import torch

        torch.set_num_threads(self.rollout_threads)
        torch.backends.mkldnn.enabled = False

    def _on_rollout_end(self) -> None:
        import torch

        torch.set_num_threads(self.update_threads)
        torch.backends.mkldnn.enabled = True

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self._on_rollout_start()


class TrainingCallback(BaseCallback):
    """Success rate of finished training episodes, periodic checkpoints and val evaluations.

    Writes ``<out>/checkpoints/step_<N>.zip``, ``<out>/latest.zip``, ``<out>/best.zip`` (best
    val SR) and ``<out>/curve.json`` (one entry per evaluation).
    """

    def __init__(self, settings: PPOSettings, out: Path, eval_env: gym.Env | None) -> None:
        super().__init__()
        self.settings, self.out, self.eval_env = settings, out, eval_env
        self.curve: list[dict[str, Any]] = json.loads((out / "curve.json").read_text()) if (out / "curve.json").is_file() else []
        self.best = max((p["SR"] for p in self.curve), default=-1.0)
        self._successes: list[float] = []
        self._last_checkpoint = self._last_eval = 0
        self._started = time.time()

    def _on_training_start(self) -> None:
        self._last_checkpoint = self._last_eval = self.num_timesteps
        self._start = self.num_timesteps
        self._frozen = self.settings.critic_warmup_steps > 0
        if self._frozen:
            self._set_actor_trainable(False)

    def _set_actor_trainable(self, trainable: bool) -> None:
        policy = self.model.policy
        parts = [policy.features_extractor, policy.mlp_extractor.policy_net, policy.action_net]
        for part in parts:
            for parameter in part.parameters():
                parameter.requires_grad_(trainable)
        policy.log_std.requires_grad_(trainable)

    def _on_step(self) -> bool:
        if self._frozen and self.num_timesteps - self._start >= self.settings.critic_warmup_steps:
            self._frozen = False
            self._set_actor_trainable(True)
        for info in self.locals.get("infos", []):
            if "metrics" in info:
                self._successes.append(info["metrics"]["success"])
                self.logger.record("rollout/success_rate", float(np.mean(self._successes[-50:])))
                for term, value in info.get("reward_terms", {}).items():
                    self.logger.record_mean(f"reward/{term}", value)
        if self.num_timesteps - self._last_checkpoint >= self.settings.checkpoint_every:
            self._last_checkpoint = self.num_timesteps
            (self.out / "checkpoints").mkdir(parents=True, exist_ok=True)
            self.model.save(self.out / "checkpoints" / f"step_{self.num_timesteps}.zip")
            self.model.save(self.out / "latest.zip")
        if self.eval_env is not None and self.num_timesteps - self._last_eval >= self.settings.eval_every:
            self._last_eval = self.num_timesteps
            self.evaluate()
        return True

    def evaluate(self) -> dict[str, float]:
        assert self.eval_env is not None
        row = evaluate_policy_on_val(self.model, self.eval_env, self.settings.eval_episodes)
        point = {"steps": int(self.num_timesteps), "SR": row["SR"], "SPL": row["SPL"], "wall_s": round(time.time() - self._started, 1)}
        self.curve.append(point)
        self.logger.record("eval/SR", row["SR"])
        self.logger.record("eval/SPL", row["SPL"])
        (self.out / "curve.json").write_text(json.dumps(self.curve, indent=1))
        if row["SR"] > self.best:
            self.best = row["SR"]
            self.model.save(self.out / "best.zip")
        return row


def train(
    settings: PPOSettings,
    out: Path,
    init: Path | None = None,
    resume: Path | None = None,
    progress: bool = True,
    evaluate: bool = True,
) -> PPO:
    """Train PPO with ``settings``; writes checkpoints, TensorBoard logs and the curve to ``out``.

    Args:
        init: start from this checkpoint's weights (e.g. the imitation warm start), new step count.
        resume: continue this checkpoint's run (step count and curve kept).
    """
    import torch

    torch.set_num_threads(settings.threads)
    out.mkdir(parents=True, exist_ok=True)
    settings.save(out / "settings.json")
    env = make_vec_env(settings)
    source = resume or init
    if source is not None:
        overrides = {"learning_rate": settings.learning_rate, "clip_range": settings.clip_range, "ent_coef": settings.ent_coef,
                     "n_epochs": settings.n_epochs, "n_steps": settings.n_steps, "batch_size": settings.batch_size}
        model = load_ppo(source, env=env, device="cpu", tensorboard_log=str(out / "tensorboard"), custom_objects=overrides)
        if init is not None:
            import torch

            with torch.no_grad():
                model.policy.log_std.fill_(settings.log_std_init)
    else:
        model = make_model(settings, env, out / "tensorboard")
    eval_env = None
    if evaluate:
        eval_env = gym.make(f"objnav_env:{settings.env_id}", split="val", **settings.env_kwargs())
    callback = TrainingCallback(settings, out, eval_env)
    remaining = settings.total_steps - (model.num_timesteps if resume else 0)
    if remaining > 0:
        model.learn(
            remaining,
            callback=[UpdateThreads(settings), callback],
            progress_bar=progress,
            reset_num_timesteps=resume is None,
            tb_log_name="ppo",
        )
    model.save(out / "latest.zip")
    if eval_env is not None:
        if not callback.curve or callback.curve[-1]["steps"] != model.num_timesteps:
            callback.evaluate()
        eval_env.close()
    env.close()
    return model
