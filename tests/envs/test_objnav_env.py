"""The env against Gymnasium's and SB3's checkers, for every registered ID."""

import multiprocessing
import pickle

import gymnasium as gym
import numpy as np
import pytest

import objnav_env
from objnav_env.perception import PERCEPTIONS

# Small cameras keep the checks fast; the IDs' own defaults are exercised in test_registered_defaults.
FAST = {"split": "val", "width": 64, "height": 48}


@pytest.fixture(params=objnav_env.ENV_IDS)
def env(request):
    environment = gym.make(f"objnav_env:{request.param}", **FAST)
    yield environment
    environment.close()


def test_gymnasium_check_env(env):
    from gymnasium.utils.env_checker import check_env

    check_env(env.unwrapped, skip_render_check=True)


def test_sb3_check_env(env):
    from stable_baselines3.common.env_checker import check_env

    check_env(env.unwrapped, warn=False)


@pytest.mark.parametrize("env_id", objnav_env.ENV_IDS)
def test_registered_defaults(env_id):
    env = gym.make(f"objnav_env:{env_id}", split="val")
    camera = env.unwrapped.config.camera
    observation, info = env.reset(seed=0)
    assert observation["rgb"].shape == (camera.height, camera.width, 3)
    assert observation in env.observation_space
    env.close()


def _rollout(env_id, seed, steps=25, **kwargs):
    env = gym.make(f"objnav_env:{env_id}", **{**FAST, **kwargs})
    trace = [item for part in _trace(env, seed, steps) for item in part]
    env.close()
    return trace


def _trace(env, seed, steps):
    """Yield the trace of a seeded random rollout, one list of items per step."""
    observation, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    yield [observation]
    for _ in range(steps):
        observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
        part = [observation, {"reward": np.float64(reward), "pose": np.asarray(info["pose"])}]
        if terminated or truncated:
            observation, _ = env.reset()
            part.append(observation)
        yield part


def _assert_same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.keys() == y.keys()
        for key in x:
            np.testing.assert_array_equal(np.asarray(x[key]), np.asarray(y[key]), err_msg=key)


@pytest.mark.parametrize("env_id", objnav_env.ENV_IDS)
def test_same_seed_same_rollout(env_id):
    _assert_same(_rollout(env_id, 3), _rollout(env_id, 3))


def test_noisy_perception_is_seeded_and_keeps_episode_choice():
    noisy_a, noisy_b = (_rollout("ObjNav-v0", 4, steps=8, perception="noisy") for _ in range(2))
    _assert_same(noisy_a, noisy_b)
    gt = _rollout("ObjNav-v0", 4, steps=8)
    # Perception draws from a child generator: the same episode starts with either model.
    np.testing.assert_array_equal(gt[0]["rgb"], noisy_a[0]["rgb"])


def test_different_seeds_differ():
    a, b = _rollout("ObjNav-v0", 1, steps=2), _rollout("ObjNav-v0", 2, steps=2)
    assert (
        not np.array_equal(a[0]["gps"], b[0]["gps"])
        or a[0]["objectgoal"] != b[0]["objectgoal"]
        or not np.array_equal(a[0]["rgb"], b[0]["rgb"])
    )


def _make_in_subprocess(queue):
    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    observation, _ = env.reset(seed=5)
    queue.put(observation["rgb"].sum())
    env.close()


def test_make_inside_spawned_process():
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    process = context.Process(target=_make_in_subprocess, args=(queue,))
    process.start()
    value = queue.get(timeout=120)
    process.join(timeout=60)
    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    observation, _ = env.reset(seed=5)
    assert value == observation["rgb"].sum()
    env.close()


def test_pickle_rebuilds_independent_env():
    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    env.reset(seed=11)
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    a, _ = env.reset(seed=4)
    b, _ = clone.reset(seed=4)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert clone.sim.client._client != env.unwrapped.sim.client._client
    clone.close()
    # Closing the clone must not affect the original's simulator.
    env.step(env.action_space.sample())
    env.close()


def test_deepcopy_rebuilds_like_pickle():
    """``copy.deepcopy`` rebuilds from the constructor arguments (as pickle does): a fresh env
    with its own simulator that needs a reset and then behaves identically."""
    import copy

    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    env.reset(seed=3)
    clone = copy.deepcopy(env.unwrapped)
    with pytest.raises(RuntimeError, match="reset"):
        clone.step(np.zeros(2, dtype=np.float32))
    a, _ = env.reset(seed=9)
    b, _ = clone.reset(seed=9)
    action = np.array([0.5, 0.2], dtype=np.float32)
    a, b = env.step(action)[0], clone.step(action)[0]
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert clone.sim.client._client != env.unwrapped.sim.client._client
    clone.close()
    env.close()


def test_interleaved_envs_match_each_alone():
    """Two envs stepped in turn in one process give the rollouts each gives alone."""
    alone = [_rollout("ObjNav-v0", seed, steps=6) for seed in (1, 2)]
    envs = [gym.make("objnav_env:ObjNav-v0", **FAST) for _ in range(2)]
    together = [[], []]
    for parts in zip(*(_trace(env, seed, 6) for env, seed in zip(envs, (1, 2)))):
        for trace, part in zip(together, parts):
            trace.extend(part)
    for env in envs:
        env.close()
    for a, b in zip(alone, together):
        _assert_same(a, b)


def test_subproc_vec_env_spawn():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = make_vec_env(
        "objnav_env:ObjNav-v0",
        n_envs=2,
        seed=0,
        vec_env_cls=SubprocVecEnv,
        vec_env_kwargs={"start_method": "spawn"},
        env_kwargs=FAST,
    )
    observations = vec.reset()
    assert observations["rgb"].shape == (2, 48, 64, 3)
    for _ in range(3):
        observations, rewards, dones, infos = vec.step(
            np.array([vec.action_space.sample() for _ in range(2)])
        )
    assert rewards.shape == (2,)
    vec.close()


def test_step_before_reset_and_after_end():
    env = gym.make("objnav_env:ObjNav-v0", **FAST, task={"max_steps": 2})
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    env.step(np.array([-1.0, 1.0], np.float32))
    _, _, terminated, truncated, info = env.step(np.array([-1.0, 1.0], np.float32))
    assert terminated or truncated
    for key in (
        "success",
        "spl",
        "soft_spl",
        "distance_to_goal",
        "found_false_positive",
        "found_false_negative",
    ):
        assert key in info
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step(np.zeros(2, np.float32))
    env.close()
    env.close()  # idempotent


def test_render_composite_and_render_does_not_change_trajectory():
    actions = [np.array([0.8, a], np.float32) for a in (0.0, 0.5, -0.5, 0.2, 0.0)]
    finals = []
    for render_mode in (None, "rgb_array"):
        env = gym.make("objnav_env:ObjNav-v0", **FAST, render_mode=render_mode)
        observation, _ = env.reset(seed=9)
        for action in actions:
            if render_mode:
                image = env.render()
                assert image.shape == (48, 64 * 2 + 48, 3) and image.dtype == np.uint8
                env.render()
            observation, *_ = env.step(action)
        finals.append((observation, env.unwrapped.pose))
        env.close()
    (a, pose_a), (b, pose_b) = finals
    assert pose_a == pose_b
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_robot_never_ends_a_step_inside_an_obstacle():
    """Random driving, checked against pybullet's own contact query (an independent oracle)."""
    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    rng = np.random.default_rng(0)
    collisions = 0
    for episode in range(3):
        env.reset(seed=episode)
        sim, robot = env.unwrapped.sim, env.unwrapped.config.robot
        for _ in range(60):
            action = np.array([rng.uniform(0.5, 1.0), rng.uniform(-0.3, 0.3)], np.float32)
            _, _, terminated, truncated, info = env.step(action)
            collisions += info["collided"]
            pose = env.unwrapped.pose
            assert not sim.robot_contacts(pose.x, pose.y, robot.radius, robot.height), (
                episode,
                pose,
            )
            if terminated or truncated:
                break
    assert collisions > 0  # the drive really pushed into obstacles
    env.close()


@pytest.mark.parametrize("perception", sorted(PERCEPTIONS.names()))
def test_every_shipped_perception_runs_deterministically(perception):
    a = _rollout("ObjNav-v0", 6, steps=4, perception=perception)
    b = _rollout("ObjNav-v0", 6, steps=4, perception=perception)
    _assert_same(a, b)


def test_calibrated_flag_switches_the_temperature():
    env = gym.make("objnav_env:ObjNav-v0", **FAST, perception="seg_rgb", method="averaging")
    mapper = env.unwrapped.mapper
    assert mapper.main.stream == "calibrated"
    assert mapper.temperature(mapper.main.stream) != 1.0  # the shipped fitted temperature
    env.close()
    env = gym.make(
        "objnav_env:ObjNav-v0",
        **FAST,
        perception="seg_rgb",
        method="averaging",
        calibrated=False,
    )
    mapper = env.unwrapped.mapper
    assert mapper.main.stream == "uncalibrated" and mapper.temperature(mapper.main.stream) == 1.0
    env.close()
    with pytest.raises(ValueError, match="calibrated"):
        gym.make("objnav_env:ObjNav-v0", calibrated="yes")


def test_observations_do_not_alias_env_buffers():
    env = gym.make("objnav_env:ObjNav-v0", **FAST)
    observation, _ = env.reset(seed=1)
    frame = env.unwrapped.last_frame
    assert not np.shares_memory(observation["rgb"], frame.rgb)
    assert not np.shares_memory(observation["depth"], frame.depth)
    env.close()


def test_method_switches_and_parameters_are_validated_at_make():
    with pytest.raises(ValueError, match="no uncertainty found rule"):
        gym.make("objnav_env:ObjNav-v0", method="hits_views", uncertainty_found=True)
    with pytest.raises(ValueError, match="unknown parameter"):
        gym.make(
            "objnav_env:ObjNav-v0",
            perception="seg_rgb",
            method="averaging",
            method_params={"xi": 0.3},
        )
    with pytest.raises(ValueError, match="needs class probabilities"):
        gym.make("objnav_env:ObjNav-v0", perception="detector", method="weighted_averaging")
    env = gym.make(
        "objnav_env:ObjNav-v0",
        **FAST,
        perception="seg_rgb",
        method="weighted_averaging",
        uncertainty_found=False,
        method_params={"weighting": "complement", "max_uncertainty": 0.3},
    )
    params = env.unwrapped.method_map.params
    assert (params.weighting, params.max_uncertainty, params.uncertainty_found) == (
        "complement",
        0.3,
        False,
    )
    env.close()
    detector = gym.make(
        "objnav_env:ObjNav-v0", **FAST, perception="detector", method="skill_fusion"
    )
    detector.reset(seed=0)
    detector.step(detector.action_space.sample())
    detector.close()


@pytest.mark.parametrize("method", ["latest", "hits_views", "averaging"])
def test_episode_metrics_include_detection_counts(method):
    env = gym.make(
        "objnav_env:ObjNav-v0",
        **FAST,
        perception="noisy",
        method=method,
        task={"max_steps": 5},
    )
    env.reset(seed=3)
    for _ in range(5):
        *_, terminated, truncated, info = env.step(np.array([0.0, 1.0], np.float32))
        if terminated or truncated:
            break
    assert terminated or truncated
    metrics = info["metrics"]
    assert metrics["false_detections"] >= 0 and metrics["missed_detections"] >= 0
    assert float(metrics["false_detections"]).is_integer()
    env.close()


def test_without_end_on_found_the_first_decision_is_scored_and_the_episode_runs_on():
    from objnav_env.agents import POLICIES

    ended = gym.make("objnav_env:ObjNav-v0", split="val", task={"max_steps": 60})
    running = gym.make(
        "objnav_env:ObjNav-v0", split="val", task={"max_steps": 60, "end_on_found": False}
    )
    results = []
    for env in (ended, running):
        policy = POLICIES.build("shortest_path", env=env)
        observation, _ = env.reset(seed=0, options={"episode_index": 0})
        policy.reset()
        steps = 0
        while True:
            observation, _, terminated, truncated, info = env.step(policy.act(observation))
            steps += 1
            if terminated or truncated:
                break
        results.append((steps, info["metrics"]))
        env.close()
    (steps_ended, first), (steps_running, second) = results
    assert steps_ended < 60 and steps_running == 60
    assert first == second  # scored at the first found decision in both


@pytest.mark.parametrize("env_id", objnav_env.ENV_IDS)
def test_registered_horizon_is_the_task_step_limit(env_id):
    env = gym.make(f"objnav_env:{env_id}", **FAST)
    assert (
        env.spec.max_episode_steps
        == objnav_env.MAX_EPISODE_STEPS
        == env.unwrapped.config.task.max_steps
    )
    env.close()
    # Both limits moved together: the truncating step carries the metrics.
    env = gym.make(
        f"objnav_env:{env_id}",
        **FAST,
        max_episode_steps=3,
        task={"end_on_found": False, "max_steps": 3},
    )
    env.reset(seed=0, options={"episode_index": 0})
    ends = [env.step(env.action_space.sample())[3:] for _ in range(3)]
    assert [truncated for truncated, _ in ends] == [False, False, True]
    assert ends[-1][1]["metrics"]["found_false_negative"] in (0.0, 1.0) and "spl" in ends[-1][1]
    env.close()
