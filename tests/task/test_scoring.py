"""One scorer of found decisions: the first decision counts, later ones change nothing."""

from __future__ import annotations

import gymnasium as gym
import pytest

from objnav_env.task.scoring import PROTOCOLS, ArrivalScorer, FoundDecisionScorer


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
    assert (
        scorer.decide(5, start, 1.0, {"false_detections": 1.0, "missed_detections": 0.0}) is False
    )
    assert scorer.decided and scorer.step == 5
    later = scorer.metrics(start, 9.0, {"false_detections": 7.0, "missed_detections": 3.0})
    assert (
        later["found_false_positive"] == 1.0
        and later["path_length"] == 1.0
        and later["false_detections"] == 1.0
    )
    goal = tuple(task.goals[0].view_points[0])
    assert scorer.decide(9, goal, 2.0, {}) is False  # only the first decision counts
    assert scorer.step == 5


def test_a_right_decision_succeeds_with_spl(task):
    goal = next(tuple(p) for g in task.goals for p in g.view_points if task.is_success(tuple(p)))
    scorer = FoundDecisionScorer(task)
    length = task.episode.geodesic_distance * 2
    assert (
        scorer.decide(3, goal, length, {"false_detections": 0.0, "missed_detections": 0.0}) is True
    )
    metrics = scorer.metrics(goal, length, {})
    assert scorer.success and metrics["success"] == 1.0 and metrics["spl"] == pytest.approx(0.5)


# ---------------------------------------------------------------- the arrival protocol
def _none():
    return {"false_detections": 0.0, "missed_detections": 0.0}


def _counts(fp: float):
    return lambda: {"false_detections": fp, "missed_detections": 0.0}


def _success_point(task):
    return next(tuple(p) for g in task.goals for p in g.view_points if task.is_success(tuple(p)))


def test_arrival_a_decision_only_after_arrival_is_a_false_negative(task):
    scorer = ArrivalScorer(task)
    start, goal = tuple(task.episode.start_position[:2]), _success_point(task)
    for step in range(1, 5):
        scorer.observe(step, start, 0.5 * step, False, _none)
    scorer.observe(5, goal, 3.0, False, _counts(1.0), arrived=True)
    assert scorer.done and scorer.step == 5
    scorer.observe(6, goal, 3.0, True, _none)  # after arrival: changes nothing
    metrics = scorer.metrics(goal, 9.0, _none())
    assert (
        metrics["found_false_negative"] == 1.0
        and metrics["success"] == 0.0
        and metrics["found_false_positive"] == 0.0
    )
    assert metrics["path_length"] == 3.0 and metrics["false_detections"] == 1.0


def test_arrival_a_false_decision_fails_the_episode_even_if_a_correct_one_follows(task):
    scorer = ArrivalScorer(task)
    start, goal = tuple(task.episode.start_position[:2]), _success_point(task)
    assert not task.is_success(start)
    scorer.observe(
        1, start, 0.2, True, _none
    )  # wrong here: a false positive, but the episode goes on
    assert not scorer.done and scorer.false_decision_step == 1
    scorer.observe(2, goal, 2.0, True, _none, arrived=True)
    metrics = scorer.metrics(goal, 2.0, _none())
    assert (
        metrics["found_false_positive"] == 1.0
        and metrics["success"] == 0.0
        and metrics["spl"] == 0.0
    )


def test_arrival_a_decision_holding_at_arrival_succeeds_with_the_path_up_to_arrival(task):
    scorer = ArrivalScorer(task)
    start, goal = tuple(task.episode.start_position[:2]), _success_point(task)
    scorer.observe(1, start, 0.2, False, _counts(0.0))
    length = task.episode.geodesic_distance * 1.25
    scorer.observe(7, goal, length, True, _counts(2.0), arrived=True)
    metrics = scorer.metrics(goal, 99.0, _none())  # later path and counts do not count
    assert metrics["success"] == 1.0 and metrics["spl"] == pytest.approx(0.8)
    assert metrics["path_length"] == length and metrics["false_detections"] == 2.0
    assert metrics["distance_to_goal"] == pytest.approx(task.distance_to_goal(goal))


def test_arrival_never_arriving_is_a_false_negative_unless_a_false_decision_came_first(task):
    start = tuple(task.episode.start_position[:2])
    quiet, wrong = ArrivalScorer(task), ArrivalScorer(task)
    quiet.observe(1, start, 0.1, False, _none)
    wrong.observe(1, start, 0.1, True, _none)
    assert not quiet.done and not wrong.done
    assert quiet.metrics(start, 0.1, _none())["found_false_negative"] == 1.0
    assert wrong.metrics(start, 0.1, _none())["found_false_positive"] == 1.0


def test_protocols_are_registered():
    assert set(PROTOCOLS.names()) == {"arrival", "until_found"}
