"""The paper's auxiliary task: predict the direction to the target, shown to the policy in a curriculum.

The released agent (Semantic-Search, ``use_aux_angle: curriculum``) has a head that predicts,
in 12 bearing bins, the way the shortest path to the target leaves the agent, trained by
cross-entropy beside PPO's loss. The policy's input holds one such direction vector: in a
*prediction episode* the head's own prediction from the previous step, otherwise the
ground truth (softened as the released code does: a random logit in [1, 5] on the true bin,
then a softmax). The probability of a prediction episode starts at 0.16 and rises by 0.02
(to at most 0.72) whenever the success rate of the last 32 episodes passes 0.55. At
evaluation every episode is a prediction episode, so the agent never sees ground truth.

Here the env's ``direction`` observation (``ego_maps.direction_bins``, ground truth) is
turned into that input by :class:`DirectionFeedback`, a VecEnv wrapper in the learner
process that also keeps the ground truth as ``direction_target`` (the head's label; the
extractor never reads it). :class:`DirectionPolicy` adds the head, and :class:`DirectionPPO`
adds its loss to PPO's.
"""

from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.policies import MultiInputActorCriticPolicy
from stable_baselines3.common.utils import explained_variance
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from torch import nn
from torch.nn import functional as F

from objnav_env.core.validation import check_int, check_number

#: Observation key of the ground-truth label the wrapper adds.
TARGET_KEY = "direction_target"


@dataclass(frozen=True)
class DirectionCurriculum:
    """How often the policy sees its own prediction instead of the ground truth (the released
    ``env.curriculum`` values).

    Attributes:
        start_probability: initial probability of a prediction episode.
        max_probability: its ceiling.
        step: its increase per change.
        success_history: finished episodes whose success rate is watched.
        success_rate: the rate (fraction) above which the probability rises.
        min_episodes: finished episodes before the first change.
        min_episodes_between: finished episodes between changes.
    """

    start_probability: float = 0.16
    max_probability: float = 0.72
    step: float = 0.02
    success_history: int = 32
    success_rate: float = 0.55
    min_episodes: int = 25
    min_episodes_between: int = 5

    def __post_init__(self) -> None:
        for name in ("start_probability", "max_probability", "step", "success_rate"):
            check_number(f"DirectionCurriculum.{name}", getattr(self, name), 0.0, 1.0)
        for name in ("success_history", "min_episodes", "min_episodes_between"):
            check_int(f"DirectionCurriculum.{name}", getattr(self, name), 1)


def soften(one_hot: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The released code's soft ground truth: a logit drawn in [1, 5] on the true bin, 0
    elsewhere, through a softmax. A uniform vector (no bearing) stays uniform."""
    if one_hot.max() < 1.0:
        return one_hot.astype(np.float32)
    logits = one_hot * rng.uniform(1.0, 5.0)
    weights = np.exp(logits - logits.max())
    return (weights / weights.sum()).astype(np.float32)


class DirectionFeedback(VecEnvWrapper):
    """Fills the ``direction`` input per the curriculum and adds the ``direction_target`` label.

    Args:
        venv: envs made with ``ego_maps.direction_bins`` > 0.
        predictions: returns the policy's latest predicted distributions, (n_envs, bins);
            called when actions are sent, right after the policy's forward pass for them.
        curriculum: the schedule.
        seed: seed of the episode draws and the softening.
    """

    def __init__(
        self, venv: VecEnv, predictions: Any, curriculum: DirectionCurriculum, seed: int = 0
    ) -> None:
        space = venv.observation_space
        if not isinstance(space, spaces.Dict) or "direction" not in space.spaces:
            raise ValueError(
                "DirectionFeedback needs envs with a 'direction' observation (ego_maps.direction_bins > 0)"
            )
        direction = space["direction"]
        observation_space = spaces.Dict({**space.spaces, TARGET_KEY: direction})
        super().__init__(venv, observation_space=observation_space)
        self.bins = int(direction.shape[0])
        self.curriculum = curriculum
        self.predictions = predictions
        self.rng = np.random.default_rng(seed)
        self.probability = curriculum.start_probability
        self.successes: deque[float] = deque(maxlen=curriculum.success_history)
        self.episodes = 0
        self.since_change = 0
        self.uses_prediction = np.zeros(self.num_envs, dtype=bool)
        self.previous = np.full((self.num_envs, self.bins), 1.0 / self.bins, dtype=np.float32)
        self._sent = self.previous.copy()

    def _start_episode(self, index: int) -> None:
        self.uses_prediction[index] = self.rng.uniform() < self.probability
        self.previous[index] = 1.0 / self.bins

    def _finish_episode(self, info: dict[str, Any]) -> None:
        metrics = info.get("metrics", {})
        self.successes.append(float(metrics.get("success", info.get("is_success", 0.0))))
        self.episodes += 1
        self.since_change += 1
        c = self.curriculum
        if (
            self.since_change > c.min_episodes_between
            and self.episodes > c.min_episodes
            and float(np.mean(self.successes)) > c.success_rate
        ):
            self.probability = min(c.max_probability, self.probability + c.step)
            self.since_change = 0

    def _fill(self, direction: np.ndarray, index: int) -> np.ndarray:
        """(bins,) the policy's input for env ``index`` given the ground truth ``direction``."""
        if self.uses_prediction[index]:
            return self.previous[index].copy()
        return soften(direction, self.rng)

    def _convert(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        converted = dict(observation)
        truth = np.asarray(observation["direction"], dtype=np.float32)
        converted[TARGET_KEY] = truth.copy()
        converted["direction"] = np.stack([self._fill(truth[i], i) for i in range(self.num_envs)])
        return converted

    def reset(self) -> dict[str, np.ndarray]:
        observation = self.venv.reset()
        for index in range(self.num_envs):
            self._start_episode(index)
        return self._convert(observation)

    def step_async(self, actions: np.ndarray) -> None:
        self._sent = (
            np.asarray(self.predictions(), dtype=np.float32)
            .reshape(self.num_envs, self.bins)
            .copy()
        )
        self.venv.step_async(actions)

    def step_wait(self) -> Any:
        observation, rewards, dones, infos = self.venv.step_wait()
        for index in range(self.num_envs):
            if dones[index]:
                terminal = infos[index].get("terminal_observation")
                if terminal is not None:
                    self.previous[index] = self._sent[index]
                    truth = np.asarray(terminal["direction"], dtype=np.float32)
                    infos[index]["terminal_observation"] = {
                        **terminal,
                        "direction": self._fill(truth, index),
                        TARGET_KEY: truth.copy(),
                    }
                self._finish_episode(infos[index])
                self._start_episode(index)
            else:
                self.previous[index] = self._sent[index]
            infos[index]["direction_prediction_episode"] = bool(self.uses_prediction[index])
        return self._convert(observation), rewards, dones, infos

    def state_dict(self) -> dict[str, Any]:
        """The curriculum's state (JSON-ready), for checkpoints."""
        return {
            "curriculum": asdict(self.curriculum),
            "probability": self.probability,
            "successes": list(self.successes),
            "episodes": self.episodes,
            "since_change": self.since_change,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict`'s output (the per-env episodes restart)."""
        self.probability = float(state["probability"])
        self.successes = deque(state["successes"], maxlen=self.curriculum.success_history)
        self.episodes, self.since_change = int(state["episodes"]), int(state["since_change"])
        self.rng.bit_generator.state = state["rng"]


class DirectionPolicy(MultiInputActorCriticPolicy):
    """SB3's ``MultiInputActorCriticPolicy`` with the direction head.

    The head (one hidden layer of ``direction_hidden`` units) reads the extractor's features
    without the ``direction`` input's encoding (the extractor's ``direction_free_dim`` first
    features), as the released head reads the task vector with its direction part cut out, so
    that it cannot learn to copy the ground truth it is sometimes shown.

    Args:
        direction_hidden: hidden units of the head.
        other arguments: ``MultiInputActorCriticPolicy``'s.
    """

    def __init__(self, *args: Any, direction_hidden: int = 64, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        bins = int(self.observation_space["direction"].shape[0])
        free = int(self.features_extractor.direction_free_dim)
        self.direction_head = nn.Sequential(
            nn.Linear(free, direction_hidden), nn.ReLU(), nn.Linear(direction_hidden, bins)
        )
        self.last_direction = np.full((1, bins), 1.0 / bins, dtype=np.float32)
        # The optimiser was built before the head existed: rebuild it over every parameter.
        self.optimizer = self.optimizer_class(
            self.parameters(), lr=self.optimizer.param_groups[0]["lr"], **self.optimizer_kwargs
        )

    def direction_logits(self, features: torch.Tensor) -> torch.Tensor:
        return self.direction_head(features[:, : self.features_extractor.direction_free_dim])

    def forward(
        self, obs: Any, deterministic: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """PPO's rollout pass; also keeps the predicted direction distributions in
        :attr:`last_direction` (read by :class:`DirectionFeedback`)."""
        features = self.extract_features(obs)
        latent_pi, latent_vf = self.mlp_extractor(features)
        distribution = self._get_action_dist_from_latent(latent_pi)
        actions = distribution.get_actions(deterministic=deterministic)
        log_prob = distribution.log_prob(actions)
        values = self.value_net(latent_vf)
        self.last_direction = (
            torch.softmax(self.direction_logits(features), dim=1).detach().cpu().numpy()
        )
        return actions, values, log_prob

    def evaluate_with_direction(
        self, obs: Any, actions: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """``evaluate_actions``' values, log-probabilities and entropy, plus the direction logits."""
        features = self.extract_features(obs)
        latent_pi, latent_vf = self.mlp_extractor(features)
        distribution = self._get_action_dist_from_latent(latent_pi)
        return (
            self.value_net(latent_vf),
            distribution.log_prob(actions),
            distribution.entropy(),
            self.direction_logits(features),
        )


class DirectionPPO(PPO):
    """PPO whose loss adds ``aux_coef`` times the direction head's cross-entropy against
    ``direction_target`` (the released ``aux_coef`` is 0.1). The update is PPO's clipped
    surrogate, value MSE and entropy bonus as in SB3, over the same minibatches."""

    def __init__(self, *args: Any, aux_coef: float = 0.1, **kwargs: Any) -> None:
        self.aux_coef = aux_coef
        super().__init__(*args, **kwargs)

    def train(self) -> None:
        policy: DirectionPolicy = self.policy  # type: ignore[assignment]
        policy.set_training_mode(True)
        self._update_learning_rate(policy.optimizer)
        clip = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        logs: dict[str, list[float]] = {
            k: [] for k in ("pg", "value", "entropy", "aux", "aux_accuracy", "clip", "kl")
        }
        for _ in range(self.n_epochs):
            for batch in self.rollout_buffer.get(self.batch_size):
                values, log_prob, entropy, logits = policy.evaluate_with_direction(
                    batch.observations, batch.actions
                )
                advantages = batch.advantages
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
                ratio = torch.exp(log_prob - batch.old_log_prob)
                pg_loss = -torch.min(
                    advantages * ratio, advantages * torch.clamp(ratio, 1 - clip, 1 + clip)
                ).mean()
                value_loss = F.mse_loss(batch.returns, values.flatten())
                entropy_loss = -entropy.mean()
                target = batch.observations[TARGET_KEY]
                aux_loss = -(target * F.log_softmax(logits, dim=1)).sum(dim=1).mean()
                loss = (
                    pg_loss
                    + self.ent_coef * entropy_loss
                    + self.vf_coef * value_loss
                    + self.aux_coef * aux_loss
                )
                policy.optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(policy.parameters(), self.max_grad_norm)
                policy.optimizer.step()
                with torch.no_grad():
                    log_ratio = log_prob - batch.old_log_prob
                    logs["kl"].append(float(((torch.exp(log_ratio) - 1) - log_ratio).mean()))
                    logs["clip"].append(float((torch.abs(ratio - 1) > clip).float().mean()))
                    labelled = target.max(dim=1).values >= 1.0  # bins with a bearing (not uniform)
                    if labelled.any():
                        hits = logits[labelled].argmax(1) == target[labelled].argmax(1)
                        logs["aux_accuracy"].append(float(hits.float().mean()))
                for key, value in (
                    ("pg", pg_loss),
                    ("value", value_loss),
                    ("entropy", entropy_loss),
                    ("aux", aux_loss),
                ):
                    logs[key].append(value.item())
            self._n_updates += 1
        names = {
            "pg": "policy_gradient_loss",
            "value": "value_loss",
            "entropy": "entropy_loss",
            "aux": "aux_loss",
            "aux_accuracy": "aux_accuracy",
            "clip": "clip_fraction",
            "kl": "approx_kl",
        }
        for key, name in names.items():
            if logs[key]:
                self.logger.record(f"train/{name}", float(np.mean(logs[key])))
        self.logger.record(
            "train/explained_variance",
            float(
                explained_variance(
                    self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten()
                )
            ),
        )
        self.logger.record("train/clip_range", clip)
        self.logger.record("train/n_updates", self._n_updates)
