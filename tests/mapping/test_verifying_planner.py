"""The uncertainty-aware planner on hand-built maps: seek accepted, verify candidates, give up."""

from __future__ import annotations

import numpy as np
import pytest

from objnav_env.mapping.frontier_planner import PlannerView
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods.base import Belief
from objnav_env.mapping.verifying_planner import VerifyConfig, VerifyingPlanner
from objnav_env.task.robot import Pose2D, RobotConfig

GRID = MapGrid((0.0, 0.0), 0.05, (160, 160))  # 8 m x 8 m, all explored, walls around
ROBOT = RobotConfig()
LOOK_AROUND = 12  # 360° / 30° per step


def room() -> tuple[np.ndarray, np.ndarray]:
    occupied = np.zeros(GRID.shape, bool)
    occupied[:3], occupied[-3:], occupied[:, :3], occupied[:, -3:] = True, True, True, True
    return occupied, np.ones(GRID.shape, bool)


def blob(x: float, y: float, half: float = 0.1) -> np.ndarray:
    mask = np.zeros(GRID.shape, bool)
    rows, cols = GRID.window((x, y), half)
    mask[rows, cols] = True
    return mask


def view(pose: Pose2D, accepted=None, candidate=None, rejected=None) -> PlannerView:
    occupied, explored = room()
    empty = np.zeros(GRID.shape, bool)
    accepted = empty if accepted is None else accepted
    candidate = empty if candidate is None else candidate
    belief = Belief(accepted, candidate, empty if rejected is None else rejected, None)
    occupied = occupied | accepted | candidate
    return PlannerView(
        GRID, occupied, explored, accepted | candidate, pose, False, ROBOT, 0.9, belief
    )


def planner_after_look_around(**verify) -> VerifyingPlanner:
    planner = VerifyingPlanner(verify=VerifyConfig(**verify))
    for _ in range(LOOK_AROUND):
        assert planner.step(view(Pose2D(2.0, 4.0, 0.0))).look_around
    return planner


def test_a_candidate_is_verified_then_given_up_after_its_budget():
    planner = planner_after_look_around(budget_steps=5)
    candidate = blob(6.0, 4.0)
    for _ in range(5):
        plan = planner.step(view(Pose2D(2.0, 4.0, 0.0), candidate=candidate))
        assert plan.verifying and plan.seeking_target and plan.waypoint is not None
        assert plan.waypoint[0] > 2.0  # towards the candidate
    plan = planner.step(view(Pose2D(2.0, 4.0, 0.0), candidate=candidate))
    assert not plan.verifying and not plan.seeking_target  # given up: explore on
    assert [record.outcome for record in planner.log] == ["budget"]
    assert planner.dismissed[candidate].all()
    plan = planner.step(view(Pose2D(2.0, 4.0, 0.0), candidate=candidate))
    assert not plan.verifying and len(planner.log) == 1  # a given-up candidate stays given up


def test_accepted_targets_come_first_and_end_the_verification():
    planner = planner_after_look_around()
    candidate, accepted = blob(6.0, 4.0), blob(2.0, 6.5)
    assert planner.step(view(Pose2D(2.0, 4.0, 0.0), candidate=candidate)).verifying
    plan = planner.step(view(Pose2D(2.0, 4.0, 0.0), accepted=accepted, candidate=candidate))
    assert plan.seeking_target and not plan.verifying
    assert plan.waypoint[1] > 4.0  # towards the accepted target (+y), not the candidate (+x)
    assert planner.log[0].outcome == "accepted"


def test_at_a_view_point_it_faces_the_candidate_then_moves_to_a_new_one():
    planner = planner_after_look_around(dwell_steps=2, viewpoints=3, viewpoint_spacing=0.6)
    candidate = blob(4.0, 4.0)
    at = Pose2D(3.5, 4.0, np.pi / 2)  # 0.5 m from the candidate, looking away from it
    plan = planner.step(view(at, candidate=candidate))
    assert plan.waypoint is None and plan.verifying
    np.testing.assert_allclose(plan.look_at, (4.0, 4.0), atol=0.06)
    facing = Pose2D(3.5, 4.0, 0.0)
    for _ in range(2):
        plan = planner.step(view(facing, candidate=candidate))
        assert plan.waypoint is None
    assert planner.log[0].viewpoints == 1
    plan = planner.step(view(facing, candidate=candidate))
    assert plan.verifying and plan.waypoint is not None  # off to a view point >= 0.6 m away
    assert np.hypot(*(plan.waypoint - (3.5, 4.0))) > 0.05


def test_tiny_candidates_and_rejected_cells_are_not_verified():
    planner = planner_after_look_around(min_cells=5)
    speck = np.zeros(GRID.shape, bool)
    speck[80, 120] = True  # one cell
    plan = planner.step(view(Pose2D(2.0, 4.0, 0.0), candidate=speck, rejected=blob(5.0, 5.0)))
    assert not plan.verifying and not plan.seeking_target
    assert planner.log == []


def test_the_verifying_planner_needs_the_belief_and_valid_settings():
    planner = VerifyingPlanner()
    occupied, explored = room()
    plain = PlannerView(
        GRID,
        occupied,
        explored,
        np.zeros(GRID.shape, bool),
        Pose2D(2.0, 4.0, 0.0),
        False,
        ROBOT,
        0.9,
    )
    with pytest.raises(ValueError, match="with_belief=True"):
        planner.step(plain)
    with pytest.raises(ValueError, match="budget_steps"):
        VerifyConfig(budget_steps=0)


def test_the_summary_counts_how_each_verification_ended():
    planner = planner_after_look_around(budget_steps=2)
    candidate = blob(6.0, 4.0)
    for _ in range(4):
        planner.step(view(Pose2D(2.0, 4.0, 0.0), candidate=candidate))
    summary = planner.summary()
    assert (
        summary["candidates"] == 1
        and summary["gave_up_budget"] == 1
        and summary["verify_steps"] == 3
    )
    assert summary["verified_accepted"] == summary["verifying_at_end"] == 0


def test_an_unreachable_accepted_target_does_not_block_verification():
    planner = planner_after_look_around(budget_steps=30)
    occupied, explored = room()
    boxed = blob(6.0, 6.0)
    walls = _dilate_box(6.0, 6.0)  # a closed ring of furniture around it
    candidate = blob(2.0, 6.0)
    empty = np.zeros(GRID.shape, bool)

    def boxed_view():
        belief = Belief(boxed, candidate, empty, None)
        return PlannerView(
            GRID,
            occupied | walls | boxed | candidate,
            explored,
            boxed | candidate,
            Pose2D(2.0, 4.0, 0.0),
            False,
            ROBOT,
            0.9,
            belief,
        )

    first = planner.step(boxed_view())
    assert not first.seeking_target  # cannot reach it: the plan explores this step
    second = planner.step(boxed_view())
    assert second.verifying and second.waypoint[1] > 4.0  # on to the candidate (+y) instead


def _dilate_box(x: float, y: float) -> np.ndarray:
    ring = np.zeros(GRID.shape, bool)
    rows, cols = GRID.window((x, y), 1.3)
    ring[rows, cols] = True
    inner_rows, inner_cols = GRID.window((x, y), 1.0)
    ring[inner_rows, inner_cols] = False
    return ring
