"""The learned found decision: cluster features on hand-built beliefs, the logistic fit, the
model file, the relabelled belief, and the ``frontier_found`` policy end to end."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import objnav_env  # noqa: F401
from objnav_env.agents import POLICIES
from objnav_env.agents.found_decision import (
    FEATURES,
    FoundModel,
    LearnedFoundPlanner,
    cluster_features,
    fit_logistic,
    target_clusters,
)
from objnav_env.evaluation import evaluate
from objnav_env.mapping.methods.base import Belief
from objnav_env.mapping.verifying_planner import VerifyingPlanner

CELL = 0.05


def _belief(shape=(40, 40), uncertainty=True) -> Belief:
    accepted = np.zeros(shape, bool)
    candidate = np.zeros(shape, bool)
    accepted[5:10, 5:10] = True  # cluster A: 25 accepted cells
    candidate[5:10, 10:12] = True  # touching A: 10 candidate cells of the same cluster
    candidate[30:32, 30:32] = True  # cluster B: 4 candidate cells, far away
    u = np.ones(shape, np.float32)
    u[5:10, 5:12] = 0.2
    u[30:32, 30:32] = 0.8
    return Belief(accepted, candidate, np.zeros(shape, bool), u if uncertainty else None)


def _model(weights, bias, method="ground_truth", perception="gt", threshold=0.5) -> FoundModel:
    n = len(FEATURES)
    return FoundModel(
        method, perception, "shortest_path", (0.0,) * n, (1.0,) * n, tuple(weights), bias, threshold
    )


def test_target_clusters_join_accepted_and_candidate_evidence_and_keep_far_evidence_apart():
    count, labels = target_clusters(_belief(), CELL)
    assert count == 3
    assert len(set(labels[5:10, 5:12].ravel())) == 1 and labels[5, 5] > 0
    assert labels[30, 30] > 0 and labels[30, 30] != labels[5, 5]
    assert (labels[~(_belief().accepted | _belief().candidate)] == 0).all()


def test_evidence_closer_than_the_merge_distance_is_one_cluster():
    belief = _belief()
    belief.candidate[5:10, 15:17] = True  # 3 cells (0.15 m) from cluster A
    assert target_clusters(belief, CELL, merge_distance=0.3)[0] == 3
    assert target_clusters(belief, CELL, merge_distance=0.05)[0] == 4


def test_cluster_features_count_cells_acceptance_and_uncertainty():
    belief = _belief()
    count, labels = target_clusters(belief, CELL)
    features = cluster_features(belief, count, labels)
    a, b = (labels[5, 5] - 1), (labels[30, 30] - 1)
    column = {name: i for i, name in enumerate(FEATURES)}
    assert features[a, column["log_cells"]] == pytest.approx(np.log1p(35))
    assert features[a, column["accepted_fraction"]] == pytest.approx(25 / 35)
    assert features[a, column["mean_uncertainty"]] == pytest.approx(0.2)
    assert features[b, column["accepted_fraction"]] == 0.0
    assert features[b, column["min_uncertainty"]] == pytest.approx(0.8)
    assert features[b, column["confident_fraction"]] == 0.0
    no_u = cluster_features(_belief(uncertainty=False), count, labels)
    assert (no_u[:, column["mean_uncertainty"]] == 0).all() and (
        no_u[:, column["confident_fraction"]] == 1
    ).all()


def test_fit_logistic_separates_a_separable_feature_and_refuses_one_class():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(400, len(FEATURES)))
    y = x[:, 2] > 0.3
    mean, scale, weights, bias = fit_logistic(x, y)
    model = FoundModel("m", "p", "search", tuple(mean), tuple(scale), tuple(weights), bias)
    accuracy = np.mean((model.probabilities(x) >= 0.5) == y)
    assert accuracy > 0.95
    assert np.argmax(np.abs(weights)) == 2
    with pytest.raises(ValueError, match="one class"):
        fit_logistic(x, np.ones(400, bool))


def test_found_model_round_trips_and_refuses_bad_files(tmp_path):
    model = _model([1, 2, 3, 4, 5], -1.0, threshold=0.7)
    model.save(tmp_path / "m.json")
    assert FoundModel.load(tmp_path / "m.json") == model
    with pytest.raises(ValueError, match="no found model 'nope'; shipped"):
        FoundModel.load("nope")
    (tmp_path / "bad.json").write_text('{"method": "m"')
    with pytest.raises(ValueError, match="bad.json is corrupt.*train_found"):
        FoundModel.load(tmp_path / "bad.json")
    (tmp_path / "old.json").write_text(
        json.dumps({**json.loads((tmp_path / "m.json").read_text()), "features": ["size"]})
    )
    with pytest.raises(ValueError, match="other features"):
        FoundModel.load(tmp_path / "old.json")
    with pytest.raises(ValueError, match="needs 5 values"):
        FoundModel("m", "p", "search", (0.0,), (1.0,), (1.0,), 0.0)
    with pytest.raises(ValueError, match="threshold"):
        _model([0] * 5, 0.0, threshold=1.0)


def test_relabel_accepts_the_clusters_the_model_accepts_whatever_the_rule_said():
    belief = _belief()
    # Accept big clusters only: log_cells weighs in, everything else ignored.
    planner = LearnedFoundPlanner(VerifyingPlanner(), _model([4, 0, 0, 0, 0], -4 * np.log1p(10)))
    relabelled = planner.relabel(belief, CELL)
    assert relabelled.accepted[5:10, 5:12].all(), (
        "cluster A (35 cells) is accepted, its candidate cells too"
    )
    assert not relabelled.accepted[30:32, 30:32].any() and relabelled.candidate[30:32, 30:32].all()
    assert not (relabelled.accepted & relabelled.candidate).any()
    rejecting = LearnedFoundPlanner(VerifyingPlanner(), _model([0] * 5, -10.0)).relabel(
        belief, CELL
    )
    assert not rejecting.accepted.any() and rejecting.candidate[5:10, 5:10].all()


def test_frontier_found_needs_the_found_action_and_a_model_for_the_env_method(tmp_path):
    path = tmp_path / "gt.json"
    _model([0] * 5, 10.0).save(path)
    rule_env = gym.make("objnav_env:ObjNav-v0", split="val", width=32, height=24)
    with pytest.raises(ValueError, match="found_decision='policy'"):
        POLICIES.build("frontier_found", env=rule_env, checkpoint=str(path))
    other = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        width=32,
        height=24,
        found_decision="policy",
        perception="noisy",
        method="latest",
    )
    with pytest.raises(ValueError, match="reads gt / ground_truth maps"):
        POLICIES.build("frontier_found", env=other, checkpoint=str(path))


def test_frontier_found_with_an_accept_all_model_decides_as_the_ground_truth_rule(tmp_path):
    """With ground truth every target cell is accepted by the rule, and a model accepting
    every cluster accepts the same cells: raising found itself, the policy must run the
    rule-decided verifying explorer's episodes, one step longer each (the found action is a
    step of its own, sent where the rule fired after the previous one, as Habitat's STOP)."""
    path = tmp_path / "gt.json"
    _model([0] * 5, 10.0).save(path)
    options = {"split": "val", "max_episode_steps": 300, "task": {"max_steps": 300}}
    env = gym.make("objnav_env:ObjNav-v0", found_decision="policy", **options)
    row, learned = evaluate(
        env,
        POLICIES.build("frontier_found", env=env, checkpoint=str(path)),
        6,
        {"policy": "frontier_found"},
        progress=False,
    )
    env.close()
    env = gym.make("objnav_env:ObjNav-v0", **options)
    _, rule = evaluate(
        env,
        POLICIES.build("frontier_verify", env=env),
        6,
        {"policy": "frontier_verify"},
        progress=False,
    )
    env.close()
    assert row["SR"] >= 50.0, row
    keys = (
        "episode_id",
        "success",
        "found_false_positive",
        "found_false_negative",
        "spl",
        "path_length",
    )
    assert [{k: r[k] for k in keys} for r in learned] == [{k: r[k] for k in keys} for r in rule]
    assert [r["steps"] for r in learned] == [
        r["steps"] + (r["found_false_negative"] == 0.0) for r in rule
    ]


def test_the_shipped_model_is_the_default_of_its_env_and_records_how_it_was_fitted():
    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        width=32,
        height=24,
        perception="seg_rgbd",
        method="weighted_averaging",
        tuning="search",
        found_decision="policy",
    )
    policy = POLICIES.build("frontier_found", env=env)
    model = policy.planner.model
    assert (model.perception, model.method, model.tuning) == (
        "seg_rgbd",
        "weighted_averaging",
        "search",
    )
    assert model.fitted_on["split"] == "train" and model.fitted_on["command"].startswith(
        "python -m objnav_env.pipelines.train_found"
    )
    env.close()


def test_ppo_found_with_an_accept_all_model_decides_as_the_ground_truth_rule(tmp_path):
    """The same check for a PPO checkpoint's motion (``WithLearnedFound``)."""
    from objnav_env.agents.ppo.policy import required_env_options

    path = tmp_path / "gt.json"
    _model([0] * 5, 10.0).save(path)
    options = {
        "split": "val",
        "max_episode_steps": 200,
        "task": {"max_steps": 200},
        **required_env_options("ppo_gt"),
    }
    env = gym.make("objnav_env:ObjNav-v0", found_decision="policy", **options)
    policy = POLICIES.build("ppo_found", env=env, checkpoint="ppo_gt", found_model=str(path))
    _, learned = evaluate(env, policy, 3, {"policy": "ppo_found"}, progress=False)
    env.close()
    env = gym.make("objnav_env:ObjNav-v0", **options)
    _, rule = evaluate(
        env,
        POLICIES.build("ppo", env=env, checkpoint="ppo_gt"),
        3,
        {"policy": "ppo"},
        progress=False,
    )
    env.close()
    keys = (
        "episode_id",
        "success",
        "found_false_positive",
        "found_false_negative",
        "spl",
        "path_length",
    )
    assert [{k: r[k] for k in keys} for r in learned] == [{k: r[k] for k in keys} for r in rule]
    assert any(r["success"] for r in rule)
