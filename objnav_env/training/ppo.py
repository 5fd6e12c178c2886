"""PPO training on ground truth: vectorised envs, the model, and the callbacks ``train.py`` uses."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from objnav_env.agents.ppo.direction import (
    DirectionCurriculum,
    DirectionFeedback,
    DirectionPolicy,
    DirectionPPO,
)
from objnav_env.agents.ppo.extractor import EgoMapExtractor
from objnav_env.agents.ppo.policy import (
    PPOPolicy,
    checkpoint_files,
    load_ppo,
    required_env_options,
)
from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.core.metrics import summarize
from objnav_env.evaluation.rollout import run_episodes
from objnav_env.integrations.sb3_vec_env import InlineSubprocVecEnv
from objnav_env.mapping.egomaps import EgoMapConfig


def make_vec_env(settings: PPOSettings, n_envs: int | None = None, split: str = "train") -> VecEnv:
    """The training envs: Ray actors (``vec_env="ray"``); for more than one env, env 0 in this
    process and the rest in spawned workers (``"inline"``, the default,
    :class:`~objnav_env.integrations.sb3_vec_env.InlineSubprocVecEnv`) or every env in a worker
    (``"subproc"``, SB3's ``SubprocVecEnv``); one env alone runs in this process."""

    count = settings.n_envs if n_envs is None else n_envs
    if settings.vec_env == "ray":
        from objnav_env.training.ray_vec_env import RayVecEnv

        return RayVecEnv(
            f"objnav_env:{settings.env_id}",
            count,
            {"split": split, **settings.env_kwargs()},
            seed=settings.seed,
            address=settings.ray_address or None,
        )
    return sb3_make_vec_env(
        f"objnav_env:{settings.env_id}",
        n_envs=count,
        seed=settings.seed,
        env_kwargs={"split": split, **settings.env_kwargs()},
        vec_env_cls=(InlineSubprocVecEnv if settings.vec_env == "inline" else SubprocVecEnv)
        if count > 1
        else DummyVecEnv,
        vec_env_kwargs={"start_method": "spawn"} if count > 1 else None,
    )


def with_direction_feedback(settings: PPOSettings, env: VecEnv) -> VecEnv:
    """``env`` wrapped in :class:`~objnav_env.agents.ppo.direction.DirectionFeedback` when the
    settings turn on the auxiliary direction task (else ``env`` itself); the wrapper reads the
    model's predictions once :func:`connect_direction_feedback` has linked them."""
    if not settings.direction_bins:
        return env
    curriculum = DirectionCurriculum(**settings.direction_curriculum)
    return DirectionFeedback(env, predictions=None, curriculum=curriculum, seed=settings.seed)


def connect_direction_feedback(env: VecEnv, model: PPO) -> None:
    if isinstance(env, DirectionFeedback):
        env.predictions = lambda: model.policy.last_direction


def make_model(settings: PPOSettings, env: VecEnv, tensorboard: Path | None = None) -> PPO:
    """A fresh PPO model with the ego-map extractor (and the direction head and loss when
    ``settings.direction_bins`` > 0)."""
    direction = settings.direction_bins > 0
    model_class, extra, policy_extra = (PPO, {}, {})
    if direction:
        model_class, extra, policy_extra = (
            DirectionPPO,
            {"aux_coef": settings.aux_coef},
            {"direction_hidden": settings.direction_hidden},
        )
    model = model_class(
        DirectionPolicy if direction else "MultiInputPolicy",
        env,
        **extra,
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
                **({"stem_stride": settings.stem_stride} if settings.stem_stride != 2 else {}),
            },
            "net_arch": {"pi": list(settings.net_arch), "vf": list(settings.net_arch)},
            "log_std_init": settings.log_std_init,
            **policy_extra,
        },
        tensorboard_log=str(tensorboard) if tensorboard else None,
        seed=settings.seed,
        device="cpu",
        verbose=0,
    )
    connect_direction_feedback(env, model)
    return model


def save_atomically(model: PPO, path: Path) -> None:
    """``model.save(path)`` through a temporary file and a rename, so that a kill at any moment
    leaves either the previous file or the new one, never half of one."""
    temporary = path.with_name(f".{path.stem}.partial.zip")
    model.save(temporary)
    os.replace(temporary, path)


def state_path(checkpoint: Path) -> Path:
    """The run state beside a checkpoint: ``<stem>.state.json`` (steps, wall time, curriculum)."""
    return checkpoint.with_name(f"{checkpoint.stem}.state.json")


def write_json_atomically(path: Path, value: Any) -> None:
    """Write ``value`` as JSON through a temporary file and a rename."""
    temporary = path.with_name(f".{path.name}.partial")
    temporary.write_text(json.dumps(value, indent=1))
    os.replace(temporary, path)


def evaluate_policy_on_val(
    model: PPO, env: gym.Env, episodes: int, deterministic: bool = True
) -> dict[str, float]:
    """SR / SPL (%) of ``model`` on the first ``episodes`` val episodes of ``env`` (with the
    mean action, or ``deterministic=False``: actions sampled with each episode's seed)."""
    policy = PPOPolicy.from_model(model, deterministic)
    return summarize(run_episodes(env, policy, range(episodes), "val", progress=False))


#: Largest ego-map crop (px) whose rollout forward passes run without oneDNN (see
#: :class:`UpdateThreads`).
ONEDNN_ROLLOUT_PIXELS = 32


class UpdateThreads(BaseCallback):
    """Torch settings by phase: ``settings.threads`` while the envs step (the policy's forward
    passes share the cores with the env workers), ``settings.update_threads`` for the PPO
    update between rollouts (the workers wait then). Rollouts with crops of at most
    :data:`ONEDNN_ROLLOUT_PIXELS` px also run the policy without oneDNN (mkldnn), whose per-call
    overhead made a forward pass on 2 observations of 32-px crops 0.51 ms instead of 0.38 ms;
    at 128 px oneDNN is the faster (0.68 against 0.94 ms), as in the updates' large batches.
    The choice follows the settings alone, so a run's numerics never depend on a timing."""

    def __init__(self, settings: PPOSettings) -> None:
        super().__init__()
        self.rollout_threads, self.update_threads = settings.threads, settings.update_threads
        pixels = EgoMapConfig(**settings.env_options.get("ego_maps", {})).pixels
        self.rollout_onednn = pixels > ONEDNN_ROLLOUT_PIXELS

    def _on_rollout_start(self) -> None:
        import torch

        torch.set_num_threads(self.rollout_threads)
        torch.backends.mkldnn.enabled = self.rollout_onednn

    def _on_rollout_end(self) -> None:
        import torch

        torch.set_num_threads(self.update_threads)
        torch.backends.mkldnn.enabled = True

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self._on_rollout_start()


class RunProgress(BaseCallback):
    """A progress bar over the whole run (a resumed run's bar starts where its checkpoint is,
    not at 0 of the remaining steps) with the env steps per second, SPS, of this session."""

    def __init__(self, total_steps: int, label: str) -> None:
        super().__init__()
        self.total_steps, self.label = total_steps, label
        self._bar: Any = None
        self._started = (0.0, 0)

    def _on_training_start(self) -> None:
        from tqdm import tqdm

        self._bar = tqdm(
            total=self.total_steps,
            initial=min(self.num_timesteps, self.total_steps),
            desc=self.label,
            unit="step",
            dynamic_ncols=True,
        )
        self._started = (time.perf_counter(), self.num_timesteps)

    def _on_step(self) -> bool:
        bar = self._bar
        bar.update(min(self.num_timesteps, self.total_steps) - bar.n)
        if self.n_calls % 64 == 0:
            seconds = time.perf_counter() - self._started[0]
            steps = self.num_timesteps - self._started[1]
            bar.set_postfix(SPS=f"{steps / max(seconds, 1e-9):.0f}", refresh=False)
        return True

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.close()


class TrainingCallback(BaseCallback):
    """Success rate of finished training episodes, periodic checkpoints and val evaluations.

    Writes ``<out>/checkpoints/step_<N>.zip``, ``<out>/latest.zip``, ``<out>/best.zip`` (best
    val SR), ``<out>/curve.json`` (one entry per evaluation; ``wall_s`` counts the training
    time of every session of a resumed run) and ``<out>/curve.png``. Every file is replaced
    atomically, so a run killed at any moment resumes from its last checkpoint.
    """

    def __init__(
        self,
        settings: PPOSettings,
        out: Path,
        eval_env: gym.Env | None,
        resumed: dict[str, Any] | None = None,
    ) -> None:
        """``resumed``: the run state of the checkpoint a resumed run starts from (its curve
        points past that checkpoint's step are dropped: the run repeats those steps)."""
        super().__init__()
        self.settings, self.out, self.eval_env = settings, out, eval_env
        curve_file = out / "curve.json"
        self.curve: list[dict[str, Any]] = (
            json.loads(curve_file.read_text()) if resumed and curve_file.is_file() else []
        )
        if resumed:
            self.curve = [point for point in self.curve if point["steps"] <= resumed["steps"]]
        self.best = max((p["SR"] for p in self.curve), default=-1.0)
        self._successes: list[float] = []
        self._last_checkpoint = self._last_eval = self._start = 0
        self._started = time.time()
        self._wall_before = float(resumed["wall_s"]) if resumed else 0.0

    @property
    def wall_s(self) -> float:
        """Training wall time so far, seconds, over every session of the run."""
        return self._wall_before + time.time() - self._started

    @property
    def started_at(self) -> int:
        """The step this session of the run started from."""
        return self._start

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
        feedback = self.training_env
        if isinstance(feedback, DirectionFeedback):
            self.logger.record("rollout/direction_prediction_probability", feedback.probability)
        if self.num_timesteps - self._last_checkpoint >= self.settings.checkpoint_every:
            self._last_checkpoint = self.num_timesteps
            self.checkpoint()
        if (
            self.eval_env is not None
            and self.num_timesteps - self._last_eval >= self.settings.eval_every
        ):
            self._last_eval = self.num_timesteps
            self.evaluate()
        return True

    def checkpoint(self) -> None:
        """``checkpoints/step_<N>.zip`` and ``latest.zip`` (the one ``--resume`` reads, written
        last), each with its run state (the curriculum and the wall time), so that a run
        resumed from any of them goes on as it would have."""
        (self.out / "checkpoints").mkdir(parents=True, exist_ok=True)
        self._save_with_state(self.out / "checkpoints" / f"step_{self.num_timesteps}.zip")
        self.save_latest()

    def save_latest(self) -> None:
        """``latest.zip`` and, just before it, its run state (``latest.state.json``)."""
        self._save_with_state(self.out / "latest.zip")

    def _save_with_state(self, path: Path) -> None:
        feedback = self.training_env
        state = {
            "steps": int(self.num_timesteps),
            "wall_s": round(self.wall_s, 1),
            "direction": feedback.state_dict() if isinstance(feedback, DirectionFeedback) else None,
        }
        write_json_atomically(state_path(path), state)
        save_atomically(self.model, path)

    def evaluate(self) -> dict[str, float]:
        assert self.eval_env is not None
        row = evaluate_policy_on_val(
            self.model,
            self.eval_env,
            self.settings.eval_episodes,
            deterministic=not self.settings.sample_actions,
        )
        point = {
            "steps": int(self.num_timesteps),
            "SR": row["SR"],
            "SPL": row["SPL"],
            "wall_s": round(self.wall_s, 1),
            "actions": "sampled" if self.settings.sample_actions else "mean",
        }
        self.curve.append(point)
        self.logger.record("eval/SR", row["SR"])
        self.logger.record("eval/SPL", row["SPL"])
        write_json_atomically(self.out / "curve.json", self.curve)
        self.plot()
        if row["SR"] > self.best:
            self.best = row["SR"]
            save_atomically(self.model, self.out / "best.zip")
        return row

    def plot(self) -> None:
        from objnav_env.training.curves import plot_curve

        temporary = self.out / ".curve.partial.png"
        plot_curve(
            self.curve,
            temporary,
            f"{self.out.name}: val SR / SPL ({self.settings.eval_episodes} episodes)",
        )
        os.replace(temporary, self.out / "curve.png")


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
        resume: continue this checkpoint's run (usually ``out/latest.zip``): weights, optimiser
            state, step count, the direction curriculum, the curve and the TensorBoard run go on
            from it; only the steps since it are repeated.
    """
    import torch

    torch.set_num_threads(settings.threads)
    out.mkdir(parents=True, exist_ok=True)
    if settings.direction_bins:
        DirectionCurriculum(
            **settings.direction_curriculum
        )  # bad overrides fail before any env starts
    env = with_direction_feedback(settings, make_vec_env(settings))
    settings.save(out / "settings.json")
    source = resume or init
    resumed: dict[str, Any] | None = None
    if source is not None:
        overrides = {
            "learning_rate": settings.learning_rate,
            "clip_range": settings.clip_range,
            "ent_coef": settings.ent_coef,
            "n_epochs": settings.n_epochs,
            "n_steps": settings.n_steps,
            "batch_size": settings.batch_size,
        }
        if init is not None and _map_shape(init) != env.observation_space["local"].shape:
            model = make_model(settings, env, out / "tensorboard")
            widen_from(model, settings, init)
        else:
            model = load_ppo(
                source,
                env=env,
                device="cpu",
                tensorboard_log=str(out / "tensorboard"),
                custom_objects=overrides,
            )
        connect_direction_feedback(env, model)
        if init is not None:
            with torch.no_grad():
                model.policy.log_std.fill_(settings.log_std_init)
        else:
            resumed = read_state(Path(source), model.num_timesteps)
            if isinstance(env, DirectionFeedback) and resumed.get("direction"):
                env.load_state_dict(resumed["direction"])
            if not model.policy.optimizer.state_dict()["state"]:
                print(
                    f"train: warning: {source} holds no optimizer moments (a weights-only copy, "
                    "as a run in progress is committed): Adam's moments start again from zero",
                    file=sys.stderr,
                )
    else:
        model = make_model(settings, env, out / "tensorboard")
    if resume is not None and model.num_timesteps >= settings.total_steps:
        env.close()
        raise ValueError(
            f"{resume} is at {model.num_timesteps:,} of {settings.total_steps:,} steps: the run is finished "
            "(give a larger total_steps to train on)"
        )
    eval_env = None
    if evaluate:
        eval_env = gym.make(f"objnav_env:{settings.env_id}", split="val", **settings.env_kwargs())
    callback = TrainingCallback(settings, out, eval_env, resumed)
    remaining = settings.total_steps - (model.num_timesteps if resume else 0)
    callbacks: list[BaseCallback] = [UpdateThreads(settings), callback]
    if progress:
        callbacks.append(RunProgress(settings.total_steps, out.name))
    if remaining > 0:
        try:
            model.learn(
                remaining,
                callback=callbacks,
                reset_num_timesteps=resume is None,
                tb_log_name="ppo",
            )
        except KeyboardInterrupt:
            # Keep what was learned: the rollout in progress is dropped, and a resume goes on
            # from the step the interrupt came at (every file is replaced atomically).
            if (
                getattr(callback, "model", None) is not None
                and model.num_timesteps > callback.started_at
            ):
                callback.save_latest()
            raise
    callback.save_latest()
    if eval_env is not None:
        if not callback.curve or callback.curve[-1]["steps"] != model.num_timesteps:
            print(
                f"train: evaluating the policy at step {model.num_timesteps:,} on "
                f"{settings.eval_episodes} val episodes",
                file=sys.stderr,
            )
            callback.evaluate()
        eval_env.close()
    env.close()
    return model


def widen_from(model: Any, settings: PPOSettings, checkpoint: str | Path) -> None:
    """Copy a narrower checkpoint's weights into ``model``, whose ego maps carry more channels
    (``pretrain --widen``, or ``train.py --init`` onto wider maps).

    Each first convolution keeps the checkpoint's kernels for the channels it had (``target``
    becomes the belief maps' ``accepted``) and starts at zero weight for the new ones, and the
    task MLP likewise for new task inputs: the widened policy acts exactly like the checkpoint
    until training finds a use for what it now sees.

    Raises:
        ValueError: a parameter differs in more than its inputs (another network).
    """
    import torch

    zip_path, _ = checkpoint_files(checkpoint)
    old = load_ppo(zip_path, device="cpu")
    old_channels, new_channels = _map_channels(checkpoint), _map_channels(settings)
    assert len(new_channels) == model.observation_space["local"].shape[0], new_channels
    rename = {"target": "accepted"}
    channel_map = [
        (new_channels.index(name if name in new_channels else rename[name]), index)
        for index, name in enumerate(old_channels)
    ]
    source = old.policy.state_dict()
    target = model.policy.state_dict()
    copied = 0
    with torch.no_grad():
        for name, weights in target.items():
            if name not in source:
                continue
            old_weights = source[name]
            if old_weights.shape == weights.shape:
                weights.copy_(old_weights)
            elif (
                weights.dim() == 4 and old_weights.shape[0] == weights.shape[0]
            ):  # the first convolution: by channel
                weights.zero_()
                for new_index, old_index in channel_map:
                    weights[:, new_index] = old_weights[:, old_index]
            elif (
                weights.dim() == 2
                and old_weights.shape[0] == weights.shape[0]
                and old_weights.shape[1] < weights.shape[1]
            ):
                weights.zero_()  # the task MLP: the old values keep their positions, new ones start at zero
                weights[:, : old_weights.shape[1]] = old_weights
            else:
                raise ValueError(
                    f"cannot widen {name}: {tuple(old_weights.shape)} -> {tuple(weights.shape)}"
                )
            copied += 1
    model.policy.load_state_dict(target)
    print(
        f"widened {copied} tensors from {zip_path.name}: channels {old_channels} -> {new_channels}"
    )


def _map_shape(checkpoint: Path) -> tuple[int, ...]:
    return load_ppo(checkpoint, device="cpu").observation_space["local"].shape


def _map_channels(source: PPOSettings | str | Path) -> tuple[str, ...]:
    """The ego-map channels of a run's settings or a checkpoint's (a path or a shipped name)."""
    options = (
        source.env_options if isinstance(source, PPOSettings) else required_env_options(source)
    )
    return EgoMapConfig(**options.get("ego_maps", {})).channels


def read_state(checkpoint: Path, steps: int) -> dict[str, Any]:
    """The run state saved with ``checkpoint`` (a model at ``steps``); for checkpoints without
    one (older runs), the steps alone, with a warning on stderr."""
    path = state_path(checkpoint)
    if not path.is_file():
        print(
            f"train: warning: no run state {path} beside {checkpoint}: "
            "the wall time and the direction curriculum start again",
            file=sys.stderr,
        )
        return {"steps": steps, "wall_s": 0.0, "direction": None}
    state = json.loads(path.read_text())
    state["steps"] = (
        steps  # a kill between the state and the zip leaves the state one checkpoint ahead
    )
    return state
