"""PPO settings as data: one frozen dataclass, read from and written to JSON.

The defaults start from the released code's PPO values where they fit this machine
(γ = 0.99, GAE λ = 0.95, clip 0.2, entropy 0.001, value coefficient 0.5, Adam 2.5e-4) with
a compact network and small ego maps (DESIGN: the policy network bounds CPU training).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from objnav_env.core.validation import check_flag, check_int, check_number

#: Ways to run the training envs.
VEC_ENVS = ("inline", "subproc", "ray")


@dataclass(frozen=True)
class PPOSettings:
    """Everything ``train.py`` needs; every field can be overridden by a flag.

    Attributes:
        env_id: registered env ID (the ``ego_maps`` observation is added).
        env_options: further ``gymnasium.make`` options (perception, method, ego_maps, task).
        n_envs: parallel envs.
        vec_env: how the envs run when there are several: "inline" (env 0 in the learner
            process, stepping while spawned workers step the others:
            ``objnav_env.integrations.sb3_vec_env``; the same transitions as "subproc", faster
            when the envs fill the cores), "subproc" (every env in a spawned process, SB3's
            ``SubprocVecEnv``) or "ray" (Ray actors, ``objnav_env.training.ray_vec_env``).
            One env always runs in-process.
        ray_address: with ``vec_env="ray"``: the cluster address ("" starts a local Ray).
        total_steps: environment steps to train for.
        n_steps: rollout length per env and update.
        batch_size: minibatch size of the PPO update.
        n_epochs: passes over each rollout per update.
        learning_rate: Adam's step size.
        gamma: discount factor.
        gae_lambda: GAE's lambda (bias against variance of the advantages).
        clip_range: PPO's clipping of the probability ratio.
        ent_coef: weight of the entropy bonus in the loss.
        vf_coef: weight of the value loss.
        max_grad_norm: the gradient norm clipped to.
        log_std_init: initial log standard deviation of the Gaussian actions (also applied
            to an ``--init`` checkpoint).
        critic_warmup_steps: environment steps at the start during which only the value
            function learns (actor and shared extractor frozen), so a warm-started actor is
            not pushed around by advantages from an untrained critic.
        aux_coef: weight of the direction head's cross-entropy in the loss (the released 0.1);
            used when ``env_options["ego_maps"]["direction_bins"]`` > 0, which turns on the
            paper's auxiliary task (:mod:`objnav_env.agents.ppo.direction`).
        direction_curriculum: overrides of
            :class:`~objnav_env.agents.ppo.direction.DirectionCurriculum` (released values
            by default).
        direction_hidden: hidden units of the direction head.
        widths, map_features, task_features: the extractor (see ``EgoMapExtractor``).
        stem_stride: stride of the extractor's first convolution per map: 2 (3×3, the shipped
            checkpoints') or a patch stem of 4 (4×4 of stride 4; for 128-px crops, see
            docs/performance.md).
        net_arch: policy / value MLP sizes after the extractor.
        checkpoint_every: environment steps between checkpoints.
        eval_every: environment steps between evaluations on val episodes.
        eval_episodes: val episodes per evaluation.
        seed: seed of the env draws and the network initialisation.
        sample_actions: evaluate by sampling the policy's actions (seeded per episode)
            instead of taking the Gaussian's mean. The paper's evaluation samples
            (``eval_objnav.py`` calls ``model.predict(obs)``, whose default is
            ``deterministic=False``); a checkpoint's setting is what ``--policy ppo`` uses.
        action_decimals: decimals the policy rounds its actions (and its direction feedback)
            to at evaluation, 0 for none. Float32 kernels differ between CPUs (AVX-512 against
            AVX2): unrounded, those last-bit differences steer episodes apart on another
            machine; rounded to 3 decimals, the same records come out (docs/reliability.md).
            Checkpoints whose settings predate it do not round.
        threads: torch threads in the learner process while the envs step (rollouts): 1, so
            that the policy's forward passes leave the cores to the env workers.
        update_threads: torch threads of the PPO update between rollouts, when the env workers
            wait (on this 2-core machine 2 make the update about 1.6x faster; see
            docs/performance.md).
    """

    env_id: str = "ObjNav-v0"
    env_options: dict[str, Any] = field(
        default_factory=lambda: {
            "perception": "gt",
            "method": "ground_truth",
            "ego_maps": {"pixels": 32},
        }
    )
    n_envs: int = 2
    vec_env: str = "inline"
    ray_address: str = ""
    total_steps: int = 200_000
    n_steps: int = 256
    batch_size: int = 256
    n_epochs: int = 4
    learning_rate: float = 2.5e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.001
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    log_std_init: float = -1.0
    critic_warmup_steps: int = 0
    aux_coef: float = 0.1
    direction_curriculum: dict[str, Any] = field(default_factory=dict)
    direction_hidden: int = 64
    widths: tuple[int, ...] = (16, 32, 32)
    map_features: int = 128
    stem_stride: int = 2
    task_features: int = 32
    net_arch: tuple[int, ...] = (128,)
    checkpoint_every: int = 10_000
    eval_every: int = 20_000
    eval_episodes: int = 20
    seed: int = 0
    sample_actions: bool = False
    action_decimals: int = 3
    threads: int = 1
    update_threads: int = 2

    def __post_init__(self) -> None:
        for name in (
            "n_envs",
            "total_steps",
            "n_steps",
            "batch_size",
            "n_epochs",
            "checkpoint_every",
            "eval_every",
            "threads",
            "update_threads",
            "eval_episodes",
            "direction_hidden",
        ):
            check_int(f"PPOSettings.{name}", getattr(self, name), 1)
        for name in ("gamma", "gae_lambda", "clip_range"):
            check_number(f"PPOSettings.{name}", getattr(self, name), 0.0, 1.0)
        for name in ("ent_coef", "vf_coef", "max_grad_norm", "aux_coef"):
            check_number(f"PPOSettings.{name}", getattr(self, name), 0.0, 100.0)
        if self.vec_env not in VEC_ENVS:
            raise ValueError(
                f"PPOSettings.vec_env must be one of {', '.join(VEC_ENVS)}, got {self.vec_env!r}"
            )
        check_number("PPOSettings.learning_rate", self.learning_rate, 1e-9, 1.0)
        check_flag("PPOSettings.sample_actions", self.sample_actions)
        check_int("PPOSettings.action_decimals", self.action_decimals, 0, 9)
        check_int("PPOSettings.stem_stride", self.stem_stride, 2, 8)
        object.__setattr__(self, "widths", tuple(self.widths))
        object.__setattr__(self, "net_arch", tuple(self.net_arch))

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> PPOSettings:
        """Settings from a dict of field values.

        Raises:
            ValueError: not a dict, unknown fields, or values that fail validation.
        """
        if not isinstance(values, dict):
            raise ValueError(
                f"PPO settings must be an object of setting names, got {type(values).__name__}"
            )
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown PPO setting(s) {unknown}; known: {', '.join(sorted(known))}")
        return cls(**values)

    @classmethod
    def load(cls, path: str | Path) -> PPOSettings:
        """Settings from a JSON file, or a shipped config by name (:func:`config_names`:
        ``scratch`` is ``ppo_scratch``'s recipe); installed wheels carry them as package data.

        Raises:
            FileNotFoundError: neither a file nor a shipped name (the names are listed).
            ValueError: not valid JSON, or settings that fail validation.
        """
        path = config_path(path)
        try:
            return cls.from_dict(json.loads(path.read_text()))
        except json.JSONDecodeError as error:
            raise ValueError(f"PPO settings {path} are not valid JSON: {error}") from None
        except TypeError as error:  # a value of the wrong type where a check compares it
            raise ValueError(f"PPO settings {path}: {error}") from None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def save(self, path: Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))

    @property
    def direction_bins(self) -> int:
        """Bins of the auxiliary direction task (0: off)."""
        ego_maps = self.env_options.get("ego_maps", {})
        return int(ego_maps.get("direction_bins", 0)) if isinstance(ego_maps, dict) else 0

    def env_kwargs(self) -> dict[str, Any]:
        """``gymnasium.make`` options of the training env."""
        return {**self.env_options, "observation": "ego_maps"}


#: Where the shipped PPO configs live (package data: ``objnav_env/agents/ppo/*.json``).
CONFIG_DIR = Path(__file__).resolve().parent


def config_names() -> tuple[str, ...]:
    """Names of the shipped PPO configs (``train.py --config NAME``)."""
    return tuple(sorted(p.stem for p in CONFIG_DIR.glob("*.json")))


def config_path(name_or_path: str | Path) -> Path:
    """A settings file: ``name_or_path`` itself where it exists, else the shipped config of
    that name.

    Raises:
        FileNotFoundError: neither (naming the shipped configs).
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = CONFIG_DIR / f"{path.stem if path.suffix == '.json' else path.name}.json"
    if path.parent == Path(".") and shipped.is_file():
        return shipped
    raise FileNotFoundError(
        f"PPO settings {name_or_path}: no such file, nor a shipped config "
        f"(shipped: {', '.join(config_names())})"
    )
