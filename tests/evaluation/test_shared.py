"""Shared-trajectory evaluation scores every method exactly as its own rollout would."""

from __future__ import annotations

import pytest

from objnav_env.evaluation import EvaluationRequest, evaluate_methods
from objnav_env.evaluation.shared import evaluate_shared, shared_env
from objnav_env.mapping.methods.configs import MethodConfig
from objnav_env.mapping.pipeline import TrackedMethod

METHODS = [
    MethodConfig.parse(k)
    for k in (
        "ground_truth",
        "latest",
        "hits_views",
        "skill_fusion",
        "averaging",
        "weighted_averaging/complement",
    )
]
OPTIONS = {"task": {"max_steps": 80}}


@pytest.mark.parametrize("protocol", ["until_found", "arrival"])
def test_shared_rollout_equals_separate_rollouts(protocol):
    perception = "noisy"
    shared_rows, shared = evaluate_methods(
        EvaluationRequest(
            "ObjNav-v0", "shortest_path", perception, METHODS, "val", 3, OPTIONS, protocol=protocol
        ),
        progress=False,
    )
    separate_rows, separate = evaluate_methods(
        EvaluationRequest(
            "ObjNav-v0",
            "shortest_path",
            perception,
            METHODS,
            "val",
            3,
            OPTIONS,
            shared=False,
            protocol=protocol,
        ),
        progress=False,
    )
    assert {row["protocol"] for row in shared_rows} == {protocol}
    assert [r["method"] for r in shared_rows] == [s.key for s in METHODS]
    for spec in METHODS:
        for mine, theirs in zip(shared[spec.key], separate[spec.key]):
            assert mine == pytest.approx(theirs), spec.key
    assert shared_rows == separate_rows
    decided_early = [r for records in shared.values() for r in records if r["steps"] < 80]
    assert decided_early, "the test needs some found decisions before the step limit"


def test_shared_rollout_needs_an_env_that_does_not_end_on_found():
    import gymnasium as gym

    from objnav_env.agents import POLICIES

    env = gym.make("objnav_env:ObjNav-v0", split="val")
    with pytest.raises(ValueError, match="end_on_found"):
        evaluate_shared(
            env,
            POLICIES.build("shortest_path", env=env),
            [TrackedMethod.build(MethodConfig("latest"), "gt")],
            [0],
        )
    env.close()


def test_row_keys_must_be_unique():
    env = shared_env(split="val", task={"max_steps": 5})
    from objnav_env.agents import POLICIES

    rows = [
        TrackedMethod.build(MethodConfig("latest"), "gt"),
        TrackedMethod.build(MethodConfig("latest"), "gt"),
    ]
    with pytest.raises(ValueError, match="unique"):
        evaluate_shared(env, POLICIES.build("shortest_path", env=env), rows, [0], progress=False)
    env.close()


def test_a_policy_that_depends_on_perception_cannot_share_a_rollout():
    from objnav_env.agents import POLICIES
    from objnav_env.agents.base import Policy

    @POLICIES.register("_test_random")
    class RandomWalk(Policy):
        def __init__(self, env):
            self.env = env

        def reset(self):
            pass

        def act(self, observation):
            return self.env.action_space.sample()

    try:
        with pytest.raises(ValueError, match="depends on perception"):
            evaluate_methods(
                EvaluationRequest(
                    "ObjNav-v0", "_test_random", "gt", METHODS[:2], "val", 1, shared=True
                ),
                progress=False,
            )
    finally:
        POLICIES._factories.pop("_test_random")


def test_the_arrival_protocol_needs_a_policy_that_arrives():
    with pytest.raises(ValueError, match="arrived"):
        evaluate_methods(
            EvaluationRequest(
                "ObjNav-v0", "frontier", "gt", METHODS[:1], "val", 1, protocol="arrival"
            ),
            progress=False,
        )
    with pytest.raises(ValueError, match="unknown scoring protocol"):
        evaluate_methods(
            EvaluationRequest(
                "ObjNav-v0", "shortest_path", "gt", METHODS[:1], "val", 1, protocol="whenever"
            ),
            progress=False,
        )


def test_the_arrival_protocol_ends_at_arrival_and_keeps_false_decisions_on_the_record():
    """The released protocol: every method's episode ends at the expert's arrival (the same
    step for all), a false decision on the way fails it, and ``latest`` on noisy labels raises
    false decisions where ``ground_truth`` raises none."""
    specs = [MethodConfig("ground_truth"), MethodConfig("latest")]
    rows, records = evaluate_methods(
        EvaluationRequest("ObjNav-v0", "shortest_path", "noisy", specs, "val", 4, OPTIONS),
        progress=False,
    )
    for truth, latest in zip(records["ground_truth"], records["latest"]):
        assert truth["steps"] == latest["steps"] or truth["steps"] == OPTIONS["task"]["max_steps"]
    by_method = {row["method"]: row for row in rows}
    assert by_method["ground_truth"]["FPR"] == 0.0 and by_method["ground_truth"]["SR"] >= 75.0
    assert by_method["latest"]["FPR"] > 0.0


@pytest.mark.parametrize("protocol", ["until_found", "arrival"])
def test_every_record_tells_a_consistent_story(protocol):
    """The telemetry of real episodes agrees with their outcome: a decision exactly where the
    record has one, a false decision only after a false cell passed the rule, a success on
    the target (with ground truth, on one of the episode's goal instances)."""
    from objnav_env.evaluation.failures import failure_class
    from objnav_env.scene.dataset.library import load_split

    episodes = load_split("val").episodes
    _, records = evaluate_methods(
        EvaluationRequest(
            "ObjNav-v0", "shortest_path", "noisy", METHODS, "val", 4, OPTIONS, protocol=protocol
        ),
        progress=False,
    )
    false_decisions = 0
    for key, rows in records.items():
        for index, record in enumerate(rows):
            decided = record["decided_step"]
            assert (decided < 0) == bool(record["found_false_negative"]), key
            assert record["seen_steps"] <= record["steps"] + 1
            for event in (
                "first_seen",
                "first_mapped",
                "first_true",
                "first_false",
                "decided_step",
            ):
                assert -1 <= record[event] <= record["steps"], (key, event)
            if record["found_false_positive"]:
                false_decisions += 1
                assert 0 <= record["first_false"] <= decided, key
                assert failure_class(record).startswith("false_")
            if record["success"]:
                assert record["first_true"] >= 0 and record["accepted_category"], key
                assert failure_class(record) == "success"
            if key == "ground_truth" and record["success"]:
                assert record["accepted_category"] == record["target"]
                assert record["accepted_instance"] in episodes[index].goal_ids
                assert record["views_of_accepted"] >= 1 and record["first_seen"] >= 0
    assert false_decisions, "the test needs false decisions"
