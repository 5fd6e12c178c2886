"""The env with Gymnasium's own tooling: vector envs, standard wrappers, ``utils.play``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import objnav_env  # noqa: F401

SMALL = {"split": "val", "width": 32, "height": 24}


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec_steps_like_separate_envs(mode):
    vec = gym.make_vec("objnav_env:ObjNav-v0", num_envs=2, vectorization_mode=mode, **SMALL)
    singles = [gym.make("objnav_env:ObjNav-v0", **SMALL) for _ in range(2)]
    batch, _ = vec.reset(seed=7)  # env i is seeded 7 + i
    alone = [env.reset(seed=7 + i)[0] for i, env in enumerate(singles)]
    actions = np.array([[0.8, 0.2], [0.1, -0.6]], dtype=np.float32)
    for _ in range(3):
        for i, observation in enumerate(alone):
            for key in observation:
                np.testing.assert_array_equal(batch[key][i], observation[key], err_msg=key)
        batch, rewards, *_ = vec.step(actions)
        steps = [env.step(a) for env, a in zip(singles, actions)]
        alone = [s[0] for s in steps]
        np.testing.assert_allclose(rewards, [s[1] for s in steps], rtol=1e-6)
    vec.close()
    for env in singles:
        env.close()


def test_time_limit_and_episode_statistics_wrappers():
    env = gym.wrappers.RecordEpisodeStatistics(
        gym.make("objnav_env:ObjNav-v0", max_episode_steps=4, **SMALL)
    )
    env.reset(seed=2)
    total = 0.0
    for step in range(1, 5):  # noqa: B007 - the last step is checked below
        _, reward, terminated, truncated, info = env.step(
            np.array([-1.0, 0.5], np.float32)
        )  # turn on the spot
        total += reward
    assert truncated and not terminated and step == 4
    assert info["episode"]["l"] == 4 and info["episode"]["r"] == pytest.approx(total, abs=1e-5)
    env.close()


def test_record_video_writes_one_file_per_episode(tmp_path):
    pytest.importorskip("moviepy")
    env = gym.make("objnav_env:ObjNav-v0", render_mode="rgb_array", max_episode_steps=3, **SMALL)
    env = gym.wrappers.RecordVideo(
        env, str(tmp_path / "videos"), episode_trigger=lambda episode: True, disable_logger=True
    )
    for seed in (0, 1):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            done = terminated or truncated
    env.close()
    videos = sorted(p.name for p in (tmp_path / "videos").glob("*.mp4"))
    assert videos == ["rl-video-episode-0.mp4", "rl-video-episode-1.mp4"]
    assert all((tmp_path / "videos" / name).stat().st_size > 1000 for name in videos)


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_keys_to_action_are_valid_actions(action_type):
    env = gym.make("objnav_env:ObjNav-v0", action_type=action_type, **SMALL)
    mapping = env.get_wrapper_attr("get_keys_to_action")()
    assert set(mapping) >= {"w", "a", "d"}
    assert all(action in env.action_space for action in mapping.values())
    env.close()


def test_gymnasium_play_drives_the_env(monkeypatch):
    pygame = pytest.importorskip("pygame")
    from gymnasium.utils.play import play

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # no screen here
    env = gym.make("objnav_env:ObjNav-v0", render_mode="rgb_array", **SMALL)
    seen = []

    def callback(previous, observation, action, reward, terminated, truncated, info):
        seen.append((np.asarray(action).copy(), info["steps"]))
        if len(seen) == 3:
            pygame.event.post(pygame.event.Event(pygame.QUIT))

    play(env, fps=60, seed=4, noop=env.unwrapped.actions.noop, callback=callback)
    assert [steps for _, steps in seen] == [1, 2, 3]
    assert all(
        np.array_equal(action, [-1.0, 0.0]) for action, _ in seen
    )  # no key pressed: stand still
    env.close()
