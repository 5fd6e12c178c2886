"""A trained PPO checkpoint as a policy for ``evaluate.py`` (``--policy ppo``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from objnav_env.agents.base import POLICIES, Policy, unwrap
from objnav_env.agents.found_decision import WithLearnedFound, env_found_model
from objnav_env.agents.ppo.checkpoint import read_checkpoint, safe_objects, verify_checkpoint
from objnav_env.agents.ppo.extractor import EgoMapExtractor
from objnav_env.core.limits import UnsafeInputError, checkpoints_trusted
from objnav_env.core.validation import check_int, did_you_mean

#: Shipped checkpoints: ``<name>.zip`` (SB3), ``<name>.json`` (its PPOSettings), ``<name>.md`` (card).
CHECKPOINT_DIR = Path(__file__).parent / "checkpoints"

#: The checkpoint ``--policy ppo`` loads unless told otherwise.
DEFAULT_CHECKPOINT = "ppo_gt"


def shipped_checkpoints() -> tuple[str, ...]:
    """The names of the shipped checkpoints (``CHECKPOINT_DIR/<name>.zip``)."""
    return tuple(sorted(path.stem for path in CHECKPOINT_DIR.glob("*.zip")))


def checkpoint_files(name: str | Path) -> tuple[Path, Path]:
    """(zip, settings JSON) of a shipped checkpoint name or a path to a ``.zip``.

    Raises:
        FileNotFoundError: the checkpoint does not exist (a name: with the closest shipped
            one and the list of them; a path: naming it).
    """
    path = Path(name)
    if path.suffix != ".zip":
        path = CHECKPOINT_DIR / f"{name}.zip"
        if not path.is_file():
            shipped = shipped_checkpoints()
            raise FileNotFoundError(
                f"unknown PPO checkpoint {str(name)!r}{did_you_mean(str(name), shipped)}; shipped: "
                f"{', '.join(shipped)} (or give the path to a .zip, e.g. runs/ppo/x/latest.zip)"
            )
    elif not path.is_file():
        raise FileNotFoundError(
            f"PPO checkpoint {path} not found; train one with `python train.py --out DIR`"
        )
    settings = path.with_suffix(".json")
    if not settings.is_file() and (path.parent / "settings.json").is_file():
        settings = path.parent / "settings.json"  # a train.py run folder
    return path, settings


def _existing_zip(checkpoint: str) -> Path | None:
    try:
        return checkpoint_files(checkpoint)[0]
    except FileNotFoundError:
        return None


def load_ppo(path: str | Path, **kwargs: Any) -> Any:
    """``PPO.load`` that runs no code from the file, and also reads checkpoints saved before
    the policies moved into ``objnav_env.agents``.

    The archive is read once within :data:`~objnav_env.core.limits.CHECKPOINT_MB`; each of
    its pickles is decoded by :func:`~objnav_env.agents.ppo.checkpoint.safe_objects` (data-only
    types) and handed to SB3 as ``custom_objects``, so SB3 unpickles nothing itself; the torch
    members load with ``weights_only=True`` as SB3 loads them. The policy settings are rebuilt
    from the zip's readable JSON with today's
    :class:`~objnav_env.agents.ppo.extractor.EgoMapExtractor` (older checkpoints pickled it as
    ``agents.ppo.extractor.EgoMapExtractor``, a module that no longer exists).

    Args:
        path: the ``.zip`` checkpoint.
        kwargs: further ``PPO.load`` arguments (``custom_objects`` entries take precedence).

    With ``--trust-checkpoint`` (``OBJNAV_TRUST_CHECKPOINTS=1``) SB3 unpickles the entries
    itself, running whatever they hold: for checkpoints from authors you trust.

    Raises:
        UnsafeInputError: the file is over the size cap or its pickles hold more than data.
        zipfile.BadZipFile, KeyError, ValueError: not a readable SB3 checkpoint.
    """
    from stable_baselines3 import PPO

    checkpoint = read_checkpoint(path)
    custom = dict(kwargs.pop("custom_objects", None) or {})
    custom.setdefault("policy_kwargs", _policy_kwargs(checkpoint.data))
    if not checkpoints_trusted():  # trusted: SB3 unpickles the rest itself
        custom = {**safe_objects(checkpoint, skip=tuple(custom)), **custom}
    model_class = PPO
    if _uses_direction_head(checkpoint.data):
        from objnav_env.agents.ppo.direction import DirectionPPO

        model_class = DirectionPPO
    return model_class.load(checkpoint.stream(), custom_objects=custom, **kwargs)


def checkpoint_steps(path: str | Path) -> int:
    """The environment steps a checkpoint was saved at (read from its zip, without loading it).

    Raises:
        zipfile.BadZipFile, KeyError, ValueError: the file is not a readable SB3 checkpoint
            (:class:`~objnav_env.core.limits.UnsafeInputError`, a ``ValueError``: over the cap).
    """
    return int(read_checkpoint(path).data["num_timesteps"])


def _uses_direction_head(data: dict[str, Any]) -> bool:
    return "DirectionPolicy" in json.dumps(data.get("policy_class", ""))


def _policy_kwargs(data: dict[str, Any]) -> dict[str, Any]:
    stored = data["policy_kwargs"]
    kwargs = {key: value for key, value in stored.items() if not key.startswith(":")}
    if "EgoMapExtractor" in str(kwargs.get("features_extractor_class", "")):
        kwargs["features_extractor_class"] = EgoMapExtractor
    return kwargs


_SETTINGS_FIX = "train one with `python train.py --out DIR` (see docs/training.md)"


def _checkpoint_settings(checkpoint: str | Path) -> dict[str, Any] | None:
    """The settings JSON of a checkpoint as a dict, or None when it has none.

    Raises:
        ValueError: the file is not a JSON object with an ``env_options`` object.
    """
    _, settings_path = checkpoint_files(checkpoint)
    if not settings_path.is_file():
        return None
    try:
        settings = json.loads(settings_path.read_text())
        if not isinstance(settings.get("env_options", {}), dict):
            raise TypeError("env_options must be an object")
    except (ValueError, TypeError, AttributeError) as error:  # JSONDecodeError is a ValueError
        raise ValueError(
            f"PPO settings {settings_path} are corrupt ({error}); {_SETTINGS_FIX}"
        ) from None
    return settings


def required_env_options(checkpoint: str | Path = DEFAULT_CHECKPOINT) -> dict[str, Any]:
    """The ``gymnasium.make`` options a checkpoint's observations need."""
    settings = _checkpoint_settings(checkpoint)
    if settings is None:
        zip_path, settings_path = checkpoint_files(checkpoint)
        raise FileNotFoundError(
            f"PPO settings {settings_path} for checkpoint {zip_path} not found; {_SETTINGS_FIX}"
        )
    env_options = settings.get("env_options", {})
    options = {"observation": "ego_maps"}
    if "ego_maps" in env_options:
        options["ego_maps"] = env_options["ego_maps"]
    return options


def _env_space(model: Any) -> gym.spaces.Space:
    """The env observation space a model was trained on (without the label its training
    wrapper added)."""
    space = model.observation_space
    if isinstance(space, gym.spaces.Dict) and "direction_target" in space.spaces:
        return gym.spaces.Dict({k: v for k, v in space.spaces.items() if k != "direction_target"})
    return space


@POLICIES.register("ppo")
class PPOPolicy(Policy):
    """Acts with a trained SB3 PPO model.

    A model with the paper's direction head (:mod:`objnav_env.agents.ppo.direction`) is shown
    its own previous prediction as its ``direction`` input, uniform at the start of an
    episode, never the env's ground truth.

    Args:
        env: an env made with the checkpoint's observation options (``required_env_options``).
        checkpoint: shipped name or path to a ``.zip``.
        deterministic: act with the mean action (True) or sample it (False); by default what
            the checkpoint's settings say (``sample_actions``; the mean when they say nothing).
            Samples come from a generator seeded with each episode's reset seed
            (:meth:`seed`), so a sampled episode is as reproducible as a deterministic one.
        action_decimals: round actions and the direction feedback to this many decimals (0:
            not at all), so that CPUs whose float32 kernels differ in the last bits take the
            same actions; by default the checkpoint settings' ``action_decimals`` (0 when they
            do not have it, as the checkpoints shipped before it).
    """

    checkpoint_kind = "PPO checkpoint (shipped name or .zip)"
    default_checkpoint = DEFAULT_CHECKPOINT

    def __init__(
        self,
        env: gym.Env,
        checkpoint: str | Path = DEFAULT_CHECKPOINT,
        deterministic: bool | None = None,
        action_decimals: int | None = None,
    ) -> None:
        zip_path, _ = checkpoint_files(checkpoint)
        if not zip_path.is_file():
            raise FileNotFoundError(
                f"PPO checkpoint {zip_path} not found; train one with `python train.py --out DIR`"
            )
        try:
            self.model = load_ppo(zip_path, device="cpu")
        except UnsafeInputError:  # names the file and what was refused
            raise
        except Exception as error:  # noqa: BLE001 - SB3 raises many kinds on a corrupt zip
            raise _unreadable(zip_path, error) from None
        space = unwrap(env).observation_space
        if space != _env_space(self.model):
            raise ValueError(
                f"env observation space {space} does not match checkpoint {zip_path.name}'s "
                f"{self.model.observation_space}; make the env with {required_env_options(checkpoint)}"
            )
        self.deterministic = (
            not samples_actions(checkpoint) if deterministic is None else bool(deterministic)
        )
        self.action_decimals = _action_decimals(checkpoint, action_decimals)
        self.rng = np.random.default_rng(0)
        self.reset()

    @classmethod
    def from_model(cls, model: Any, deterministic: bool = True) -> PPOPolicy:
        """A policy acting with an already loaded (or training) SB3 model."""
        policy = cls.__new__(cls)
        policy.model, policy.deterministic = model, deterministic
        policy.action_decimals = 0
        policy.rng = np.random.default_rng(0)
        policy.reset()
        return policy

    @property
    def direction_bins(self) -> int:
        """Bins of the model's direction head (0: it has none)."""
        head = getattr(self.model.policy, "direction_head", None)
        return int(head[-1].out_features) if head is not None else 0

    @classmethod
    def env_options(cls, checkpoint: str | Path = DEFAULT_CHECKPOINT, **_: Any) -> dict[str, Any]:
        return required_env_options(checkpoint)

    @classmethod
    def checkpoint_file(cls, checkpoint: str) -> Path | None:
        return _existing_zip(checkpoint)

    @classmethod
    def check_checkpoint(cls, path: Path) -> None:
        try:
            verify_checkpoint(path)
        except UnsafeInputError:
            raise
        except Exception as error:  # noqa: BLE001 - a corrupt zip raises many kinds
            raise _unreadable(path, error) from None

    def seed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        bins = self.direction_bins
        self._direction = np.full(bins, 1.0 / bins, dtype=np.float32) if bins else None

    def act(self, observation: dict[str, Any]) -> np.ndarray:
        import torch

        policy = self.model.policy
        shown = observation
        if self._direction is not None:
            from objnav_env.agents.ppo.direction import TARGET_KEY

            shown = {
                **observation,
                "direction": self._direction,
                TARGET_KEY: np.zeros_like(self._direction),
            }
        tensor, _ = policy.obs_to_tensor(shown)
        policy.set_training_mode(False)
        with torch.no_grad():
            if self._direction is None:  # any SB3 actor-critic policy
                distribution = policy.get_distribution(tensor).distribution
            else:  # DirectionPolicy: one pass gives the actions and the direction
                features = policy.extract_features(tensor)
                latent_pi, _ = policy.mlp_extractor(features)
                distribution = policy._get_action_dist_from_latent(latent_pi).distribution
                logits = policy.direction_logits(features)
                self._direction = self._rounded(torch.softmax(logits, dim=1)[0].numpy())
        return self._action(distribution)

    def _rounded(self, values: np.ndarray) -> np.ndarray:
        """``values`` as float32, rounded to :attr:`action_decimals` decimals (if any)."""
        values = values.astype(np.float32)
        if self.action_decimals:
            values = np.round(values, self.action_decimals).astype(np.float32)
        return values

    def _action(self, distribution: Any) -> Any:
        """The mean (or mode), or a draw from :attr:`rng`, of the action distribution."""
        import torch

        space = self.model.action_space
        if isinstance(distribution, torch.distributions.Categorical):
            probs = distribution.probs[0].numpy().astype(np.float64)
            return (
                int(np.argmax(probs))
                if self.deterministic
                else int(self.rng.choice(len(probs), p=probs / probs.sum()))
            )
        mean = distribution.mean[0].numpy()
        action = (
            mean
            if self.deterministic
            else mean + distribution.stddev[0].numpy() * self.rng.standard_normal(mean.shape)
        )
        action = self._rounded(action).reshape(space.shape)
        return np.clip(action, space.low, space.high)


def _unreadable(path: Path, error: Exception) -> ValueError:
    """The error for a checkpoint that is no readable SB3 zip, with the command that remakes it."""
    return ValueError(
        f"cannot load PPO checkpoint {path} ({error}); retrain it with `python train.py`"
    )


def _action_decimals(checkpoint: str | Path, given: int | None) -> int:
    """``given``, else the checkpoint settings' ``action_decimals`` (0 for settings without it)."""
    if given is None:
        settings = _checkpoint_settings(checkpoint)
        given = int(settings.get("action_decimals", 0)) if settings is not None else 0
    check_int("action_decimals", given, 0, 9)
    return given


def samples_actions(checkpoint: str | Path) -> bool:
    """Whether a checkpoint's settings ask for sampled actions at evaluation (``sample_actions``;
    False without settings)."""
    settings = _checkpoint_settings(checkpoint)
    return bool(settings.get("sample_actions", False)) if settings is not None else False


@POLICIES.register("ppo_found")
class PPOWithLearnedFound(WithLearnedFound):
    """A PPO checkpoint's motion with a learned found decision
    (:class:`~objnav_env.agents.found_decision.WithLearnedFound`); ``found_model``: a found
    model's name or JSON path (default: the one fitted for the env's perception, method and tuning)."""

    checkpoint_kind = PPOPolicy.checkpoint_kind
    default_checkpoint = DEFAULT_CHECKPOINT

    def __init__(
        self,
        env: gym.Env,
        checkpoint: str | Path = DEFAULT_CHECKPOINT,
        found_model: str | None = None,
        deterministic: bool | None = None,
        action_decimals: int | None = None,
    ) -> None:
        super().__init__(
            env,
            PPOPolicy(env, checkpoint, deterministic, action_decimals),
            env_found_model(env, found_model),
        )

    @classmethod
    def env_options(cls, checkpoint: str | Path = DEFAULT_CHECKPOINT, **_: Any) -> dict[str, Any]:
        return {**required_env_options(checkpoint), "found_decision": "policy"}

    @classmethod
    def checkpoint_file(cls, checkpoint: str) -> Path | None:
        return _existing_zip(checkpoint)

    @classmethod
    def check_checkpoint(cls, path: Path) -> None:
        PPOPolicy.check_checkpoint(path)
