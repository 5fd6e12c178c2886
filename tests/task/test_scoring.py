"""One scorer of found decisions: the first decision counts, later ones change nothing."""

from __future__ import annotations

import gymnasium as gym
import pytest

from objnav_env.task.scoring import FoundDecisionScorer


@pytest.fixture
def task():
    env = gym.make("objnav_env:ObjNav-v0", split="val", width=64, height=48)
    env.reset(seed=0, options={"episode_index": 0})
    yield env.unwrapped.task
    env.close()


def test_no_decision_is_a_false_negative(task):
    scorer = FoundDecisionScorer(task)
    start = tuple(task.episode.start_position[:2])
    metrics = scorer.metrics(start, 3.0, {"false_detections": 2.0, "missed_detections": 1.0})
    assert not scorer.decided and not scorer.success and scorer.step is None
    assert metrics["found_false_negative"] == 1.0 and metrics["success"] == 0.0
    assert metrics["path_length"] == 3.0 and metrics["false_detections"] == 2.0
    assert metrics["distance_to_goal"] == pytest.approx(task.distance_to_goal(start))


def test_a_wrong_decision_is_frozen(task):
    scorer = FoundDecisionScorer(task)
    start = tuple(task.episode.start_position[:2])
    assert not task.is_success(start)
    assert scorer.decide(5, start, 1.0, {"false_detections": 1.0, "missed_detections": 0.0}) is False
    assert scorer.decided and scorer.step == 5
    later = scorer.metrics(start, 9.0, {"false_detections": 7.0, "missed_detections": 3.0})
    assert later["found_false_positive"] == 1.0 and later["path_length"] == 1.0 and later["false_detections"] == 1.0
    goal = tuple(task.goals[0].view_points[0])
    assert scorer.decide(9, goal, 2.0, {}) is False  # only the first decision counts
    assert scorer.step == 5


def test_a_right_decision_succeeds_with_spl(task):
    goal = next(tuple(p) for g in task.goals for p in g.view_points if task.is_success(tuple(p)))
    scorer = FoundDecisionScorer(task)
    length = task.episode.geodesic_distance * 2
    assert scorer.decide(3, goal, length, {"false_detections": 0.0, "missed_detections": 0.0}) is True
    metrics = scorer.metrics(goal, length, {})
    assert scorer.success and metrics["success"] == 1.0 and metrics["spl"] == pytest.approx(0.5)
