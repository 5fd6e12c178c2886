"""The PPO agent on tiny settings: observations, training smoke run, checkpoints, loading."""

from __future__ import annotations

import json
import os
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from helpers import TINY_PPO as TINY
from objnav_env.agents import POLICIES
from objnav_env.agents.ppo.policy import CHECKPOINT_DIR as SHIPPED_CHECKPOINTS
from objnav_env.agents.ppo.settings import PPOSettings


def test_ego_map_observation_passes_both_checkers():
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check
    from stable_baselines3.common.preprocessing import is_image_space

    env = gym.make("objnav_env:ObjNav-v0", split="val", observation="ego_maps", width=64, height=48)
    gym_check(env.unwrapped, skip_render_check=True)
    sb3_check(env, warn=True)
    assert is_image_space(env.observation_space["local"]) and is_image_space(
        env.observation_space["global"]
    )
    env.close()


def test_settings_reject_unknown_and_bad_values(tmp_path):
    with pytest.raises(ValueError, match="unknown PPO setting"):
        PPOSettings.from_dict({"learning_rat": 1e-3})
    with pytest.raises(ValueError, match="n_envs"):
        PPOSettings(n_envs=0)
    path = tmp_path / "s.json"
    PPOSettings(n_envs=3).save(path)
    assert PPOSettings.load(path).n_envs == 3
    path.write_text("{oops")
    with pytest.raises(ValueError, match="not valid JSON"):
        PPOSettings.load(path)


def test_shipped_configs_load_by_name_and_a_wrong_name_lists_them(tmp_path):
    from objnav_env.agents.ppo.settings import CONFIG_DIR, config_names

    assert {"scratch", "belief", "loop"} <= set(config_names())
    assert PPOSettings.load("scratch") == PPOSettings.load(CONFIG_DIR / "scratch.json")
    assert PPOSettings.load("scratch.json").total_steps == 2_000_000
    with pytest.raises(FileNotFoundError, match="shipped: belief, .*scratch"):
        PPOSettings.load("scrach")
    local = tmp_path / "scratch.json"  # a file of that name wins over the shipped config
    local.write_text(json.dumps({"n_envs": 3}))
    assert PPOSettings.load(local).n_envs == 3


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    from objnav_env.training.ppo import train

    out = tmp_path_factory.mktemp("ppo")
    train(PPOSettings.from_dict(TINY), out, progress=False)
    return out


def test_smoke_training_writes_checkpoints_curve_and_settings(trained):
    assert (trained / "latest.zip").is_file() and (trained / "best.zip").is_file()
    assert sorted(p.name for p in (trained / "checkpoints").glob("*.zip")) == [
        "step_128.zip",
        "step_64.zip",
    ]
    curve = json.loads((trained / "curve.json").read_text())
    assert [p["steps"] for p in curve] == [128] and 0 <= curve[0]["SR"] <= 100
    assert PPOSettings.load(trained / "settings.json").total_steps == 128
    assert any((trained / "tensorboard").rglob("events.out.tfevents*"))


def test_resume_continues_the_step_count(trained):
    from objnav_env.training.ppo import train

    settings = PPOSettings.from_dict({**TINY, "total_steps": 192})
    model = train(settings, trained, resume=trained / "latest.zip", progress=False, evaluate=False)
    assert model.num_timesteps == 192


def test_sampled_actions_are_seeded_per_episode_and_follow_the_checkpoint_settings(
    trained, tmp_path
):
    import shutil

    from objnav_env.evaluation.rollout import rollout

    folder = tmp_path / "sampling"
    folder.mkdir()
    shutil.copy(trained / "latest.zip", folder / "latest.zip")
    settings = json.loads((trained / "settings.json").read_text())
    (folder / "settings.json").write_text(json.dumps({**settings, "sample_actions": True}))
    checkpoint = folder / "latest.zip"
    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        width=64,
        height=48,
        **POLICIES.get("ppo").env_options(checkpoint),
    )
    sampling = POLICIES.build("ppo", env=env, checkpoint=checkpoint)
    assert (
        not sampling.deterministic
        and POLICIES.build("ppo", env=env, checkpoint=trained / "latest.zip").deterministic
    )

    def actions(policy, seed):
        steps = rollout(env, policy, 0, seed=seed)
        return [step.action for step, _ in zip(steps, range(12)) if step.action is not None]

    first, again, other = actions(sampling, 5), actions(sampling, 5), actions(sampling, 6)
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not all(np.array_equal(a, b) for a, b in zip(first, other))
    mean = POLICIES.build("ppo", env=env, checkpoint=checkpoint, deterministic=True)
    assert not all(np.array_equal(a, b) for a, b in zip(first, actions(mean, 5)))
    env.close()


def test_checkpoint_loads_as_a_policy_and_acts_deterministically(trained):
    checkpoint = trained / "latest.zip"
    options = POLICIES.get("ppo").env_options(checkpoint)
    assert options["observation"] == "ego_maps" and options["ego_maps"] == {"pixels": 16}
    env = gym.make("objnav_env:ObjNav-v0", split="val", width=64, height=48, **options)
    policy = POLICIES.build("ppo", env=env, checkpoint=checkpoint)
    observation, _ = env.reset(seed=0)
    first = [policy.act(observation) for _ in range(3)]
    assert all(np.array_equal(first[0], a) for a in first)
    assert env.action_space.contains(np.clip(first[0], -1, 1).astype(np.float32))
    env.close()
    camera_env = gym.make("objnav_env:ObjNav-v0", split="val", width=64, height=48)
    with pytest.raises(ValueError, match="does not match"):
        POLICIES.build("ppo", env=camera_env, checkpoint=checkpoint)
    camera_env.close()


def test_a_new_run_rounds_its_actions_and_the_shipped_checkpoints_do_not(trained):
    """``action_decimals`` comes with a run's settings (3 for new runs); checkpoints whose
    settings predate it act unrounded, so their shipped rows stay what they were."""
    assert PPOSettings.load(trained / "settings.json").action_decimals == 3
    options = POLICIES.get("ppo").env_options(trained / "latest.zip")
    env = gym.make("objnav_env:ObjNav-v0", split="val", width=64, height=48, **options)
    observation, _ = env.reset(seed=0)
    rounded = POLICIES.build("ppo", env=env, checkpoint=trained / "latest.zip")
    exact = POLICIES.build("ppo", env=env, checkpoint=trained / "latest.zip", action_decimals=0)
    assert rounded.action_decimals == 3 and exact.action_decimals == 0
    action, unrounded = rounded.act(observation), exact.act(observation)
    assert np.array_equal(action, np.round(unrounded, 3).astype(np.float32))
    assert not np.array_equal(action, unrounded)  # the mean has more than 3 decimals
    env.close()
    shipped = json.loads((SHIPPED_CHECKPOINTS / "ppo_scratch.json").read_text())
    assert "action_decimals" not in shipped  # so ppo_scratch acts unrounded by default
    with pytest.raises(ValueError, match="action_decimals must be an int"):
        POLICIES.build("ppo", env=env, checkpoint=trained / "latest.zip", action_decimals=-1)


@pytest.mark.slow
def test_rounded_actions_give_the_same_episodes_with_another_cpus_kernels(tmp_path):
    """The records of AVX-512 and AVX2 float32 kernels (what two CPUs run) differ unrounded
    and agree with ``--action-decimals 3`` (``ppo_scratch``, ground truth, 5 val episodes)."""
    import subprocess
    import sys

    import torch

    if torch.backends.cpu.get_cpu_capability() != "AVX512":
        pytest.skip("needs a CPU with AVX-512 to compare against its AVX2 kernels")
    avx2 = {"ATEN_CPU_CAPABILITY": "avx2", "ONEDNN_MAX_CPU_ISA": "AVX2", "MKL_CBWR": "AVX2"}

    def records(decimals: int, kernels: dict) -> list:
        out = tmp_path / f"{decimals}_{len(kernels)}.json"
        command = [
            sys.executable,
            str(Path(__file__).resolve().parents[2] / "evaluate.py"),
            "--policy",
            "ppo",
            "--checkpoint",
        ]
        command += ["ppo_scratch", "--episodes", "5", "--max-steps", "300", "--no-progress"]
        command += ["--action-decimals", str(decimals), "--out", str(out)]
        subprocess.run(command, check=True, capture_output=True, env={**os.environ, **kernels})
        return next(iter(json.loads(out.read_text())["episodes"].values()))

    assert records(0, {}) != records(0, avx2)
    assert records(3, {}) == records(3, avx2)


def test_missing_and_corrupt_checkpoints_say_how_to_regenerate(tmp_path):
    env = gym.make("objnav_env:ObjNav-v0", split="val", observation="ego_maps", width=64, height=48)
    with pytest.raises(FileNotFoundError, match="train.py"):
        POLICIES.build("ppo", env=env, checkpoint=tmp_path / "missing.zip")
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="cannot load PPO checkpoint"):
        POLICIES.build("ppo", env=env, checkpoint=bad)
    env.close()


def test_a_misspelt_checkpoint_name_gets_the_closest_one_and_the_shipped_list(capsys):
    from objnav_env.agents.ppo.policy import required_env_options

    with pytest.raises(
        FileNotFoundError, match=r"did you mean 'ppo_gt'\?\); shipped: .*ppo_scratch"
    ):
        required_env_options("ppo_gtt")
    import evaluate

    with pytest.raises(SystemExit):
        evaluate.main(["--policy", "ppo", "--checkpoint", "ppo_gtt", "--episodes", "1"])
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert "error: unknown PPO checkpoint 'ppo_gtt'" in error  # one line, no traceback


def test_imitation_collect_and_pretrain_round_trip(tmp_path):
    from objnav_env.pipelines.ppo_imitation import collect, pretrain

    settings = PPOSettings.from_dict(TINY)
    summary = collect(settings, "0:2", tmp_path / "teacher.npz", max_steps=15, progress=False)
    assert summary["episodes"] == 2 and summary["samples"] > 10
    data = np.load(tmp_path / "teacher.npz")
    assert data["local"].dtype == np.uint8 and data["action"].shape == (summary["samples"], 2)
    result = pretrain(
        settings, [tmp_path / "teacher.npz"], tmp_path / "bc.zip", epochs=2, progress=False
    )
    assert np.isfinite(result["action_mse"]) and (tmp_path / "bc.zip").is_file()
    losses = json.loads((tmp_path / "bc.losses.json").read_text())
    assert [e["epoch"] for e in losses["epochs"]] == [1, 2] and losses["epochs"][-1][
        "action_mse"
    ] == result["action_mse"]


def test_evaluate_runs_every_method_as_its_own_rollout_for_ppo(trained, tmp_path):
    import evaluate

    out = tmp_path / "rl.json"
    evaluate.main(
        [
            "--policy",
            "ppo",
            "--checkpoint",
            str(trained / "latest.zip"),
            "--perception",
            "seg_rgb",
            "--methods",
            "latest,weighted_averaging",
            "--episodes",
            "1",
            "--max-steps",
            "10",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    rows = json.loads(out.read_text())["rows"]
    assert [(r["policy"], r["method"]) for r in rows] == [
        ("ppo", "latest"),
        ("ppo", "weighted_averaging"),
    ]
    assert all("SPL" in r for r in rows)


def test_critic_warmup_keeps_the_warm_started_actor_fixed(trained, tmp_path):
    import torch
    from stable_baselines3 import PPO

    from objnav_env.training.ppo import train

    before = PPO.load(trained / "latest.zip", device="cpu").policy
    settings = PPOSettings.from_dict({**TINY, "critic_warmup_steps": 10_000, "log_std_init": -1.5})
    after = train(
        settings, tmp_path / "warm", init=trained / "latest.zip", progress=False, evaluate=False
    ).policy
    assert torch.equal(before.action_net.weight, after.action_net.weight)
    assert not torch.equal(before.value_net.weight, after.value_net.weight)
    assert torch.allclose(after.log_std, torch.full_like(after.log_std, -1.5))


def test_init_onto_maps_with_an_uncertainty_channel_widens_the_checkpoint(trained, tmp_path):
    """``train.py --init`` of a checkpoint whose maps have fewer channels: the old kernels are
    kept and the uncertainty channel starts at zero weight (the actor is frozen here by the
    critic warm-up, so the check sees the widened weights themselves)."""
    from objnav_env.agents.ppo.policy import load_ppo
    from objnav_env.training.ppo import train

    before = load_ppo(trained / "latest.zip", device="cpu").policy.state_dict()
    options = {**TINY["env_options"], "ego_maps": {"pixels": 16, "uncertainty": True}}
    settings = PPOSettings.from_dict(
        {**TINY, "env_options": options, "total_steps": 64, "critic_warmup_steps": 10_000}
    )
    after = train(
        settings, tmp_path / "wide", init=trained / "latest.zip", progress=False, evaluate=False
    )
    assert after.observation_space["local"].shape[0] == 4
    widened = set()
    for name, weights in after.policy.state_dict().items():
        old = before[name]
        if "value_net" in name or "mlp_extractor.value_net" in name or "log_std" in name:
            continue
        if old.shape == weights.shape:
            assert (weights == old).all(), name
        else:
            assert (weights[:, :3] == old).all() and (weights[:, 3] == 0).all(), name
            widened.add(name.split("features_extractor.")[-1].replace("encoders.", ""))
    assert widened == {"local.0.weight", "global_.0.weight"}  # each map's first convolution


def test_widening_ppo_gt_onto_belief_maps_keeps_its_actions_on_ground_truth(tmp_path):
    """``pretrain --widen``: new inputs start at zero weight, so with ground truth (no
    candidates, rejected cells or uncertainty) the widened policy acts exactly like the old."""
    from objnav_env.agents.ppo.policy import CHECKPOINT_DIR, load_ppo
    from objnav_env.pipelines.ppo_imitation import collect, pretrain

    old_settings = json.loads((CHECKPOINT_DIR / "ppo_gt.json").read_text())
    ego_maps = {**old_settings["env_options"]["ego_maps"], "belief": True}
    settings = PPOSettings.from_dict(
        {
            **old_settings,
            "env_options": {**old_settings["env_options"], "ego_maps": ego_maps},
            "n_envs": 1,
        }
    )
    collect(
        settings, "0:1", tmp_path / "t.npz", max_steps=5, progress=False, teacher="frontier_verify"
    )
    pretrain(
        settings,
        [tmp_path / "t.npz"],
        tmp_path / "wide.zip",
        epochs=0,
        progress=False,
        widen="ppo_gt",
    )
    old, wide = (
        load_ppo(CHECKPOINT_DIR / "ppo_gt.zip", device="cpu"),
        load_ppo(tmp_path / "wide.zip", device="cpu"),
    )

    def make(maps):
        return gym.make(
            "objnav_env:ObjNav-v0",
            split="val",
            observation="ego_maps",
            ego_maps=maps,
            task={"max_steps": 30},
        )

    plain_env, belief_env = make(old_settings["env_options"]["ego_maps"]), make(ego_maps)
    plain, _ = plain_env.reset(seed=0, options={"episode_index": 5})
    belief, _ = belief_env.reset(seed=0, options={"episode_index": 5})
    for _ in range(30):
        action, _ = old.predict(plain, deterministic=True)
        np.testing.assert_allclose(wide.predict(belief, deterministic=True)[0], action, atol=1e-6)
        plain, *_ = plain_env.step(action)
        belief, _, terminated, truncated, _ = belief_env.step(action)
        if terminated or truncated:
            break


@pytest.mark.parametrize("name", sorted(p.stem for p in SHIPPED_CHECKPOINTS.glob("*.zip")))
def test_every_shipped_checkpoint_acts_in_an_env_made_with_its_options(name):
    from objnav_env.agents.ppo.policy import required_env_options

    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        perception="noisy",
        method="weighted_averaging",
        task={"max_steps": 10},
        **required_env_options(name),
    )
    policy = POLICIES.build("ppo", env=env, checkpoint=name)
    observation, _ = env.reset(seed=0, options={"episode_index": 0})
    for _ in range(10):
        observation, _, terminated, truncated, _ = env.step(policy.act(observation))
        if terminated or truncated:
            break
    env.close()


@pytest.mark.parametrize("pixels, rollout_onednn", [(32, False), (128, True)])
def test_update_threads_switch_threads_and_onednn_by_phase(pixels, rollout_onednn):
    """Rollouts: ``threads`` torch threads, oneDNN only for crops above 32 px (its per-call
    overhead loses on small ones); updates: ``update_threads``, oneDNN on."""
    import torch

    from objnav_env.training.ppo import UpdateThreads

    settings = PPOSettings(
        env_options={"ego_maps": {"pixels": pixels}}, threads=1, update_threads=2
    )
    callback = UpdateThreads(settings)
    before = torch.get_num_threads(), torch.backends.mkldnn.enabled
    try:
        callback._on_rollout_start()
        assert (torch.get_num_threads(), torch.backends.mkldnn.enabled) == (1, rollout_onednn)
        callback._on_rollout_end()
        assert (torch.get_num_threads(), torch.backends.mkldnn.enabled) == (2, True)
    finally:
        torch.set_num_threads(before[0])
        torch.backends.mkldnn.enabled = before[1]
