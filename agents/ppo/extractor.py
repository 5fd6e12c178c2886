"""The features extractor of the PPO agent: a compact CNN per map crop, an MLP for the task vector."""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


def compact_cnn(
    channels: int, size: int, widths: tuple[int, ...], features: int, stem_stride: int = 2
) -> nn.Sequential:
    """Convolutions with ``widths`` channels, then a linear layer to ``features``.

    The first convolution is the stem: a 3×3 one of stride 2 (``stem_stride`` 2), or a
    ``stem_stride`` × ``stem_stride`` one of that stride (a patch stem: every pixel is read once,
    and each later layer works on a ``stem_stride / 2``-times smaller grid). The others are 3×3
    of stride 2.
    """
    layers: list[nn.Module] = []
    previous = channels
    for index, width in enumerate(widths):
        if index == 0 and stem_stride != 2:
            layers += [nn.Conv2d(previous, width, stem_stride, stride=stem_stride), nn.ReLU()]
            size = size // stem_stride
        else:
            layers += [nn.Conv2d(previous, width, 3, stride=2, padding=1), nn.ReLU()]
            size = (size + 1) // 2
        previous = width
    layers += [nn.Flatten(), nn.Linear(previous * size * size, features), nn.ReLU()]
    return nn.Sequential(*layers)


#: Output size of the ``direction`` input's encoder.
DIRECTION_FEATURES = 16


class EgoMapExtractor(BaseFeaturesExtractor):
    """Encodes the ``ego_maps`` observation: ``local`` and ``global`` (C, n, n) uint8 crops and
    the ``task`` vector; SB3 scales the uint8 images to [0, 1] before this runs. With a
    ``direction`` input (the paper's auxiliary direction, :mod:`objnav_env.agents.ppo.direction`)
    its encoding comes last, after :attr:`direction_free_dim` features that do not depend on
    it; the ``direction_target`` label is never read.

    Args:
        observation_space: the env's ``Dict`` space.
        widths: convolution channels per stride-2 stage.
        map_features: output size of each map encoder.
        task_features: output size of the task-vector MLP.
        stem_stride: stride of each map encoder's first convolution (see :func:`compact_cnn`;
            2, the shipped checkpoints', or a patch stem of 4 for large crops).
    """

    def __init__(
        self,
        observation_space: gym.spaces.Dict,
        widths: tuple[int, ...] = (16, 32, 32),
        map_features: int = 128,
        task_features: int = 32,
        stem_stride: int = 2,
    ) -> None:
        local, global_, task = (observation_space[k] for k in ("local", "global", "task"))
        direction = observation_space.spaces.get("direction")
        free = 2 * map_features + task_features
        super().__init__(
            observation_space,
            features_dim=free + (DIRECTION_FEATURES if direction is not None else 0),
        )
        self.direction_free_dim = free
        self.local = compact_cnn(
            local.shape[0], local.shape[1], tuple(widths), map_features, stem_stride
        )
        self.global_ = compact_cnn(
            global_.shape[0], global_.shape[1], tuple(widths), map_features, stem_stride
        )
        self.task = nn.Sequential(nn.Linear(task.shape[0], task_features), nn.ReLU())
        self.direction = None
        if direction is not None:
            self.direction = nn.Sequential(
                nn.Linear(direction.shape[0], DIRECTION_FEATURES), nn.ReLU()
            )

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        parts = [
            self.local(observations["local"]),
            self.global_(observations["global"]),
            self.task(observations["task"]),
        ]
        if self.direction is not None:
            parts.append(self.direction(observations["direction"]))
        return torch.cat(parts, dim=1)
