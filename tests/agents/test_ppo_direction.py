"""The paper's agent: the direction observation, the auxiliary head and its curriculum, and
training that survives SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from helpers import DIRECTION_OPTIONS, TINY_DIRECTION
from objnav_env.agents.ppo.direction import (
    TARGET_KEY,
    DirectionCurriculum,
    DirectionFeedback,
    soften,
)
from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.envs.observations import direction_bin
from objnav_env.scene.dataset.fields import downhill_cell
from objnav_env.task.robot import wrap_angle

ROOT = Path(__file__).resolve().parents[2]


def test_downhill_cell_walks_down_and_stops_at_the_goal():
    field = np.full((5, 5), np.inf, dtype=np.float32)
    field[2, :] = [4, 3, 2, 1, 0]
    assert downhill_cell(field, (2, 0), 2) == (2, 2)
    assert downhill_cell(field, (2, 0), 10) == (2, 4)
    assert downhill_cell(field, (2, 4), 3) == (2, 4)
    assert downhill_cell(field, (9, 9), 3) is None
    assert downhill_cell(np.full((3, 3), np.inf), (1, 1), 3) is None


def test_direction_bins_are_centred_ahead_and_count_counter_clockwise():
    assert direction_bin(0.0, 12) == 0
    assert direction_bin(np.deg2rad(14.9), 12) == 0 and direction_bin(np.deg2rad(15.1), 12) == 1
    assert direction_bin(np.deg2rad(-20), 12) == 11
    assert direction_bin(np.pi, 12) == 6


def test_driving_along_the_ground_truth_bearing_reaches_the_target():
    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        observation="ego_maps",
        ego_maps={"pixels": 16, "direction_bins": 12},
        width=64,
        height=48,
        task={"max_steps": 400},
    )
    successes = 0
    for index in range(4):
        observation, _ = env.reset(options={"episode_index": index})
        task, env_ = env.unwrapped.task, env.unwrapped
        assert observation["direction"].shape == (12,) and np.isclose(
            observation["direction"].sum(), 1.0
        )
        for _ in range(400):
            world = task.bearing_to_goal((env_.pose.x, env_.pose.y))
            if world is None:
                action = np.array([-1.0, 1.0], np.float32)
            else:
                bearing = wrap_angle(world - env_.pose.yaw)
                action = np.array(
                    [1.0 if abs(bearing) < 0.3 else -1.0, np.clip(np.rad2deg(bearing) / 30, -1, 1)],
                    np.float32,
                )
                assert observation["direction"][direction_bin(bearing, 12)] == 1.0
            observation, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        successes += int(info["success"])
    assert successes >= 3
    env.close()


def test_scene_repeat_keeps_drawn_episodes_in_one_apartment():
    env = gym.make("objnav_env:ObjNav-v0", split="train", width=64, height=48, scene_repeat=3)
    env.reset(seed=5)
    scenes = [env.unwrapped.task.episode.scene]
    for _ in range(5):
        env.reset()
        scenes.append(env.unwrapped.task.episode.scene)
    assert scenes[0] == scenes[1] == scenes[2] and scenes[3] == scenes[4] == scenes[5]
    with pytest.raises(ValueError, match="scene_repeat"):
        gym.make("objnav_env:ObjNav-v0", scene_repeat=0)
    env.close()


def test_soften_keeps_the_true_bin_on_top_and_uniform_stays_uniform():
    rng = np.random.default_rng(0)
    one_hot = np.eye(12, dtype=np.float32)[3]
    soft = soften(one_hot, rng)
    assert soft.argmax() == 3 and np.isclose(soft.sum(), 1.0) and soft[3] < 1.0
    uniform = np.full(12, 1 / 12, np.float32)
    assert np.array_equal(soften(uniform, rng), uniform)


def make_feedback(predictions, curriculum=DirectionCurriculum(), seed=0):
    def make():
        return gym.make(
            "objnav_env:ObjNav-v0", split="val", observation="ego_maps", **DIRECTION_OPTIONS
        )

    venv = DummyVecEnv([make, make])
    venv.seed(0)
    return DirectionFeedback(venv, predictions, curriculum, seed)


def test_feedback_shows_prediction_or_soft_truth_and_keeps_the_label():
    sent = np.tile(np.eye(12, dtype=np.float32)[7], (2, 1))
    feedback = make_feedback(lambda: sent, DirectionCurriculum(start_probability=0.5))
    feedback.uses_prediction[:] = [True, False]
    observation = feedback.reset()
    feedback.uses_prediction[:] = [True, False]
    assert TARGET_KEY in feedback.observation_space.spaces
    for _ in range(5):
        feedback.step_async(np.zeros((2, 2), np.float32))
        observation, _, dones, _ = feedback.step_wait()
        if dones.any():
            break
        truth = observation[TARGET_KEY]
        assert np.array_equal(observation["direction"][0], sent[0])  # its own last prediction
        assert (
            observation["direction"][1].argmax() == truth[1].argmax()
            and observation["direction"][1].max() < 1.0
        )
    feedback.close()


def test_curriculum_raises_the_prediction_probability_on_success_and_restores_its_state():
    curriculum = DirectionCurriculum(
        min_episodes=2, min_episodes_between=1, success_history=4, success_rate=0.5
    )
    feedback = make_feedback(lambda: np.full((2, 12), 1 / 12), curriculum)
    for _ in range(6):
        feedback._finish_episode({"metrics": {"success": 1.0}})
    assert feedback.probability > curriculum.start_probability
    state = json.loads(json.dumps(feedback.state_dict()))
    other = make_feedback(lambda: np.full((2, 12), 1 / 12), curriculum, seed=9)
    other.load_state_dict(state)
    assert other.probability == feedback.probability and other.episodes == 6
    assert other.rng.uniform() == feedback.rng.uniform()
    for _ in range(4):
        feedback._finish_episode({"metrics": {"success": 0.0}})
    settled = feedback.probability
    for _ in range(6):
        feedback._finish_episode({"metrics": {"success": 0.0}})
    assert feedback.probability == settled  # a failing history neither raises nor lowers it
    feedback.close()
    other.close()


@pytest.fixture(scope="module")
def direction_run(tmp_path_factory):
    from objnav_env.training.ppo import train

    out = tmp_path_factory.mktemp("direction")
    model = train(PPOSettings.from_dict(TINY_DIRECTION), out, progress=False)
    return out, model


def test_direction_head_trains_with_its_loss_and_is_never_fed_the_truth(direction_run):
    from objnav_env.agents.ppo.policy import PPOPolicy

    out, model = direction_run
    assert type(model).__name__ == "DirectionPPO" and model.aux_coef == 0.1
    env = gym.make("objnav_env:ObjNav-v0", split="val", observation="ego_maps", **DIRECTION_OPTIONS)
    policy = PPOPolicy(env, out / "latest.zip")
    assert policy.direction_bins == 12
    observation, _ = env.reset(options={"episode_index": 0})
    first = policy.act(observation)
    policy.reset()
    scrambled = {**observation, "direction": np.roll(observation["direction"], 5)}
    assert np.array_equal(policy.act(scrambled), first)  # the env's ground truth is ignored
    before = policy._direction.copy()
    policy.act(observation)
    assert not np.array_equal(policy._direction, np.full(12, 1 / 12, np.float32)) and np.isclose(
        before.sum(), 1.0, atol=12 * 0.0005
    )  # a distribution, each of its 12 bins rounded to 3 decimals
    env.close()


def test_direction_free_features_do_not_depend_on_the_direction_input(direction_run):
    import torch

    _, model = direction_run
    extractor = model.policy.features_extractor
    space = model.observation_space
    sample = {
        k: torch.as_tensor(np.stack([v.sample(), v.sample()])).float()
        for k, v in space.spaces.items()
    }
    features = extractor(sample)
    sample["direction"] = torch.rand_like(sample["direction"])
    changed = extractor(sample)
    free = extractor.direction_free_dim
    assert torch.equal(features[:, :free], changed[:, :free]) and not torch.equal(
        features[:, free:], changed[:, free:]
    )


def _state(out: Path) -> dict | None:
    try:
        return json.loads((out / "latest.state.json").read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


@pytest.mark.slow  # two training processes (~20 s; the CPU budget); tests/pipelines/test_train.py
# stops and resumes runs by default
def test_a_run_killed_with_sigkill_resumes_from_its_last_checkpoint(tmp_path):
    settings = {**TINY_DIRECTION, "total_steps": 384, "checkpoint_every": 64, "eval_every": 192}
    config = tmp_path / "settings.json"
    config.write_text(json.dumps(settings))
    out = tmp_path / "run"
    command = [sys.executable, str(ROOT / "train.py"), "--out", str(out), "--no-progress"]
    process = subprocess.Popen(
        [*command, "--config", str(config)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    deadline = time.time() + 240
    while time.time() < deadline and (
        (_state(out) or {}).get("steps", 0) < 192 or not (out / "curve.json").is_file()
    ):
        assert process.poll() is None, process.stderr.read().decode()[-2000:]
        time.sleep(0.2)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    killed_at = _state(out)
    assert killed_at is not None and 192 <= killed_at["steps"] < 384
    assert not list(out.glob(".*partial*")) or all(
        p.name.startswith(".") for p in out.glob(".*partial*")
    )

    resumed = subprocess.run(
        [*command, "--resume"], cwd=ROOT, capture_output=True, text=True, timeout=240
    )
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    final = _state(out)
    assert final["steps"] == 384 and final["wall_s"] >= killed_at["wall_s"]
    assert final["direction"]["episodes"] >= killed_at["direction"]["episodes"]
    curve = json.loads((out / "curve.json").read_text())
    steps = [point["steps"] for point in curve]
    assert steps == sorted(set(steps)) and steps[-1] == 384 and steps[0] <= killed_at["steps"]
    assert (out / "curve.png").is_file()
    runs = [p for p in (out / "tensorboard").iterdir() if p.is_dir()]
    assert (
        len(runs) == 1 and len(list(runs[0].glob("events.out.tfevents*"))) == 2
    )  # one TensorBoard run, continued

    from objnav_env.agents.ppo.policy import load_ppo

    model = load_ppo(out / "latest.zip", device="cpu")
    assert (
        model.num_timesteps == 384 and model.policy.optimizer.state_dict()["state"]
    )  # Adam's moments came along
