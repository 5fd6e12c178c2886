"""Gymnasium conventions: render without a render mode, use after close, and the 8-bit depth
observation that SB3's image extractors accept."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ClosedEnvironmentError

import objnav_env  # noqa: F401
from objnav_env.envs.objnav_env import EnvClosedError, ObjNavEnv
from objnav_env.envs.observations import DEPTH_UINT8_MAX, depth_to_uint8

FAST = {"split": "val", "width": 64, "height": 48}
STILL = np.array([-1.0, 0.0], np.float32)  # stand still, no turn


# --------------------------------------------------------------------------- render
def test_render_without_a_render_mode_warns_through_gymnasium_and_returns_none(monkeypatch):
    messages: list[str] = []
    original = gym.logger.warn

    def recording(msg: str, *args: object, **kwargs: object) -> None:
        messages.append(msg)
        original(msg, *args, **kwargs)

    monkeypatch.setattr(gym.logger, "warn", recording)  # the env warns through Gymnasium's logger
    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    try:
        env.reset(seed=0)  # gymnasium.make's OrderEnforcing refuses a render before the first reset
        with pytest.warns(UserWarning, match="without specifying any render mode"):
            assert env.render() is None
        assert any('render_mode="rgb_array"' in m and "objnav_env:ObjNav-v0" in m for m in messages)
        with pytest.warns(UserWarning, match="render mode"):
            assert env.unwrapped.render() is None
    finally:
        env.close()


def test_render_without_a_spec_names_the_default_id():
    env = ObjNavEnv(**FAST)  # made directly: no spec
    try:
        hint = r'gymnasium\.make\("objnav_env:ObjNav-v0", render_mode="rgb_array"\)'
        with pytest.warns(UserWarning, match=hint):
            assert env.render() is None
    finally:
        env.close()


def test_render_with_rgb_array_does_not_warn():
    env = gym.make("objnav_env:ObjNav-v0", **FAST, render_mode="rgb_array")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert env.unwrapped.render() is None  # before the first reset: nothing to draw yet
            env.reset(seed=0)
            assert env.render().dtype == np.uint8
    finally:
        env.close()


# --------------------------------------------------------------------------- close
def test_step_and_render_after_close_say_the_env_is_closed():
    env = gym.make("objnav_env:ObjNav-v0", **FAST, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(STILL)
    env.close()
    with pytest.raises(EnvClosedError, match="closed") as caught:
        env.step(STILL)
    assert isinstance(caught.value, (ClosedEnvironmentError, RuntimeError))
    assert issubclass(EnvClosedError, ClosedEnvironmentError)
    assert issubclass(EnvClosedError, RuntimeError)
    with pytest.raises(ClosedEnvironmentError, match="closed"):
        env.unwrapped.step(STILL)
    with pytest.raises(EnvClosedError, match="closed"):
        env.render()
    env.close()  # still idempotent


def test_close_before_any_reset_then_step_says_closed():
    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    env.close()
    with pytest.raises(EnvClosedError, match="closed"):
        env.unwrapped.step(STILL)


def test_reset_after_close_reopens_the_env():
    """As Gymnasium's own environments allow, a reset after close starts afresh: the same
    observation as a fresh env's for the same seed, and steps work again."""
    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    first, _ = env.reset(seed=3)
    env.close()
    again, _ = env.reset(seed=3)
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
    _, _, terminated, truncated, _ = env.step(STILL)
    assert not (terminated or truncated)
    env.close()


# --------------------------------------------------------------------------- 8-bit depth
def test_depth_to_uint8_codes():
    depth = np.array([0.0, 5.0, 2.5, 1e-3, 0.5, 7.0, 4.99], np.float32)
    codes = depth_to_uint8(depth, 5.0)
    assert codes.dtype == np.uint8
    # 0 stays invalid; a tiny valid depth is 1, never 0; the top clips to 255
    assert codes.tolist() == [0, 255, 128, 1, 26, 255, 254]
    valid = np.linspace(0.5, 5.0, 1000, dtype=np.float32)  # the camera's valid range
    decoded = depth_to_uint8(valid, 5.0) * 5.0 / DEPTH_UINT8_MAX
    assert np.abs(decoded - valid).max() <= 5.0 / DEPTH_UINT8_MAX / 2 + 1e-6  # half a code step


@pytest.fixture(scope="module")
def uint8_env():
    env = gym.make("objnav_env:ObjNav-v0", **FAST, observation="camera_uint8_depth")
    yield env
    env.close()


def test_uint8_depth_space_and_values_match_the_metric_depth(uint8_env):
    space = uint8_env.observation_space["depth"]
    assert space == gym.spaces.Box(0, 255, (48, 64, 1), np.uint8)
    metric = gym.make("objnav_env:ObjNav-v0", **FAST)
    try:
        assert metric.observation_space["depth"].dtype == np.float32  # the default is unchanged
        assert metric.observation_space["depth"].high.max() == pytest.approx(5.0)
        a, _ = uint8_env.reset(seed=1)
        b, _ = metric.reset(seed=1)
        a2, *_ = uint8_env.step(np.array([0.5, 0.3], np.float32))
        b2, *_ = metric.step(np.array([0.5, 0.3], np.float32))
    finally:
        metric.close()
    for ours, theirs in ((a, b), (a2, b2)):
        assert set(ours) == set(theirs)
        assert ours["depth"].dtype == np.uint8 and ours["depth"].shape == (48, 64, 1)
        np.testing.assert_array_equal(ours["depth"], depth_to_uint8(theirs["depth"], 5.0))
        assert np.array_equal(ours["depth"] == 0, theirs["depth"] == 0)  # the same invalid pixels
        assert 0 < (ours["depth"] > 0).mean()
        for key in ("rgb", "gps", "compass", "objectgoal"):
            np.testing.assert_array_equal(ours[key], theirs[key])
        assert space.contains(ours["depth"])


def test_uint8_depth_passes_gymnasiums_checker(uint8_env):
    from gymnasium.utils.env_checker import check_env

    check_env(uint8_env.unwrapped, skip_render_check=True)


def test_uint8_depth_passes_sb3s_checker_without_the_image_warning(uint8_env):
    from stable_baselines3.common.env_checker import check_env
    from stable_baselines3.common.preprocessing import is_image_space

    assert is_image_space(uint8_env.observation_space["depth"], check_channels=True)
    assert is_image_space(uint8_env.observation_space["rgb"], check_channels=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(uint8_env.unwrapped, warn=True)
    assert not [w for w in caught if "image" in str(w.message)], [str(w.message) for w in caught]


def test_the_float_depth_is_not_an_image_to_sb3():
    """Why the option exists: SB3 sends the default float32 metres to an MLP."""
    from stable_baselines3.common.preprocessing import is_image_space

    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    try:
        assert not is_image_space(env.observation_space["depth"])
    finally:
        env.close()


def test_multi_input_ppo_routes_the_uint8_depth_to_a_cnn(uint8_env):
    from stable_baselines3 import PPO
    from stable_baselines3.common.torch_layers import CombinedExtractor, NatureCNN

    model = PPO("MultiInputPolicy", uint8_env, n_steps=8, batch_size=8, device="cpu", seed=0)
    extractor = model.policy.features_extractor
    assert isinstance(extractor, CombinedExtractor)
    assert isinstance(extractor.extractors["depth"], NatureCNN)
    assert isinstance(extractor.extractors["rgb"], NatureCNN)
    observation, _ = uint8_env.reset(seed=0)
    action, _ = model.predict(observation, deterministic=True)
    assert uint8_env.action_space.contains(action)
