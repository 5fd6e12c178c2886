"""The ego-map extractor's stems: the patch stem reads every pixel of a 128-px crop with a
quarter of the grid after it, and a model trained with it saves and loads as any other."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from helpers import TINY_PPO
from objnav_env.agents.ppo.extractor import EgoMapExtractor, compact_cnn
from objnav_env.agents.ppo.settings import PPOSettings


def _space(pixels: int) -> gym.spaces.Dict:
    crop = gym.spaces.Box(0, 255, (3, pixels, pixels), np.uint8)
    return gym.spaces.Dict(
        {"local": crop, "global": crop, "task": gym.spaces.Box(-1, 1, (10,), np.float32)}
    )


def test_the_patch_stem_keeps_the_features_and_reads_every_pixel_once():
    plain, patch = (EgoMapExtractor(_space(128), stem_stride=s) for s in (2, 4))
    assert plain.features_dim == patch.features_dim
    stem = patch.local[0]
    assert stem.kernel_size == (4, 4) and stem.stride == (4, 4) and stem.padding == (0, 0)
    sizes = [p.numel() for p in patch.parameters()], [p.numel() for p in plain.parameters()]
    assert sum(sizes[0]) < sum(sizes[1]) / 3  # the linear layer reads a 4x smaller grid
    # Each output cell of the stem depends on its own 4x4 patch, and on all of it.
    torch.manual_seed(0)
    net = compact_cnn(3, 128, (16,), 8, stem_stride=4)[:2]
    image = torch.rand(1, 3, 128, 128, requires_grad=True)
    net(image)[0, :, 5, 7].sum().backward()
    rows, columns = image.grad[0].abs().sum(0).nonzero().T.tolist()
    assert set(rows) == set(range(20, 24)) and set(columns) == set(range(28, 32))


def test_a_patch_stem_run_trains_and_its_checkpoint_acts(tmp_path):
    from objnav_env.agents import POLICIES
    from objnav_env.training.ppo import train

    settings = PPOSettings.from_dict({**TINY_PPO, "total_steps": 64, "stem_stride": 4})
    train(settings, tmp_path, progress=False, evaluate=False)
    options = POLICIES.get("ppo").env_options(tmp_path / "latest.zip")
    env = gym.make("objnav_env:ObjNav-v0", split="val", width=64, height=48, **options)
    policy = POLICIES.build("ppo", env=env, checkpoint=tmp_path / "latest.zip")
    assert policy.model.policy.features_extractor.local[0].stride == (4, 4)
    observation, _ = env.reset(seed=0)
    assert env.action_space.contains(policy.act(observation))
    env.close()
    with pytest.raises(ValueError, match="stem_stride"):
        PPOSettings(stem_stride=1)
