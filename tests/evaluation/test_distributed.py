"""Distributed evaluation on a local Ray gives exactly the plain run's results."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import evaluate
from objnav_env.evaluation import EvalJob, EvaluationRequest, merge_results, plan_jobs
from objnav_env.mapping.methods.configs import MethodConfig

SPECS = [MethodConfig.parse("latest"), MethodConfig.parse("averaging")]


def test_jobs_cover_every_configuration_and_episode_once():
    jobs = plan_jobs(
        EvaluationRequest("ObjNav-v0", "frontier", "noisy", SPECS, "val", 5, batch_size=2)
    )
    assert [(job.specs[0].key, job.episodes) for job in jobs] == [
        ("latest", (0, 1)),
        ("latest", (2, 3)),
        ("latest", (4,)),
        ("averaging", (0, 1)),
        ("averaging", (2, 3)),
        ("averaging", (4,)),
    ]
    shared = plan_jobs(
        EvaluationRequest("ObjNav-v0", "shortest_path", "noisy", SPECS, "val", 3, batch_size=2)
    )
    assert [(len(job.specs), job.shared, job.episodes) for job in shared] == [
        (2, True, (0, 1)),
        (2, True, (2,)),
    ]
    with pytest.raises(ValueError, match="depends on perception"):
        plan_jobs(EvaluationRequest("ObjNav-v0", "frontier", "noisy", SPECS, "val", 3, shared=True))
    with pytest.raises(ValueError, match="batch_size"):
        EvaluationRequest("ObjNav-v0", "frontier", "noisy", SPECS, "val", 3, batch_size=0)


def test_merge_puts_records_in_episode_order_whatever_order_jobs_finish_in():
    spec = (SPECS[0],)
    jobs = [
        EvalJob("ObjNav-v0", "p", "gt", spec, False, "val", (2, 3)),
        EvalJob("ObjNav-v0", "p", "gt", spec, False, "val", (0, 1)),
    ]
    results = [{"latest": [{"i": 2}, {"i": 3}]}, {"latest": [{"i": 0}, {"i": 1}]}]
    assert [r["i"] for r in merge_results(jobs, results)["latest"]] == [0, 1, 2, 3]


def test_without_ray_nothing_imports_it():
    code = (
        "import sys, evaluate; "
        "evaluate.main(['--policy', 'shortest_path', '--episodes', '1', '--max-steps', '20', '--no-progress']); "
        "assert 'ray' not in sys.modules, 'ray was imported'"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]


def test_a_missing_ray_says_how_to_install_it(monkeypatch):
    from objnav_env.evaluation import distributed

    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` fail
    with pytest.raises(ImportError, match=r'pip install -e "\.\[ray\]"'):
        distributed.import_ray()


@pytest.mark.parametrize(
    "policy",
    [
        # a Ray task per episode, each building its env: ~1-2 min of both cores
        pytest.param("frontier", marks=pytest.mark.slow),
        "shortest_path",
    ],
    ids=["separate_rollouts", "shared_rollout"],
)
def test_ray_run_writes_the_same_json_as_the_plain_run(local_ray, tmp_path, policy):
    arguments = ["--policy", policy, "--perception", "noisy", "--methods", "latest,averaging"]
    arguments += ["--episodes", "3"]
    common = [*arguments, "--max-steps", "40", "--no-progress"]
    evaluate.main([*common, "--out", str(tmp_path / "plain.json")])
    evaluate.main([*common, "--ray", "--batch-size", "2", "--out", str(tmp_path / "ray.json")])
    plain, distributed = (
        json.loads((tmp_path / f"{name}.json").read_text()) for name in ("plain", "ray")
    )
    assert "--ray" in distributed.pop("command") and "--ray" not in plain.pop("command")
    assert plain == distributed
    assert len(plain["rows"]) == 2 and all(len(v) == 3 for v in plain["episodes"].values())


@pytest.mark.slow  # learned nets in Ray workers: ~1-2 min of both cores (the CPU budget)
def test_ray_tasks_match_with_learned_perception_and_a_ppo_policy(local_ray):
    # Ray workers run torch with one thread; the nets must still give the same actions and maps.
    from objnav_env.evaluation import EvaluationRequest, evaluate_methods
    from objnav_env.evaluation.distributed import ray_runner

    for policy, perception, method in (
        ("frontier", "seg_rgbd", "weighted_averaging"),
        ("ppo", "seg_rgb", "latest"),
    ):
        common = (
            "ObjNav-v0",
            policy,
            perception,
            [MethodConfig.parse(method)],
            "val",
            2,
            {"task": {"max_steps": 60}},
        )
        plain = evaluate_methods(EvaluationRequest(*common), progress=False)
        distributed = evaluate_methods(
            EvaluationRequest(*common, batch_size=1),
            progress=False,
            runner=ray_runner(progress=False),
        )
        assert json.dumps(plain) == json.dumps(distributed), (policy, perception)
