"""The methods' belief (accepted / candidate / rejected cells) on hand-built observations,
and the belief ego-map crops made of it."""

from __future__ import annotations

import numpy as np
import pytest

from objnav_env.mapping.egomaps import BELIEF_CHANNELS, EgoMapConfig, EgoMaps
from objnav_env.mapping.methods import METHODS
from objnav_env.mapping.methods.base import Belief
from tests.mapping.test_methods import CHAIR, FLOOR, GRID, build, cell, distribution, observe

HERE = cell(20, 24)


def layers(method_map) -> tuple[bool, bool, bool]:
    belief = method_map.belief()
    return (
        bool(belief.accepted[20, 24]),
        bool(belief.candidate[20, 24]),
        bool(belief.rejected[20, 24]),
    )


@pytest.mark.parametrize("name", METHODS.names())
def test_every_method_has_a_belief_of_map_shape_that_starts_empty(name):
    belief = build(name).belief()
    assert isinstance(belief, Belief)
    for layer in (belief.accepted, belief.candidate, belief.rejected):
        assert layer.shape == GRID.shape and layer.dtype == bool and not layer.any()
    assert belief.uncertainty is None or belief.uncertainty.shape == GRID.shape


@pytest.mark.parametrize("name", METHODS.names())
def test_accepted_cells_are_the_found_mask_and_the_layers_are_disjoint(name):
    method_map = build(name)
    for confidence in (0.95, 0.3, 0.95, 0.95):
        method_map.update(
            observe([HERE, cell(5, 5)], [distribution(CHAIR, confidence), distribution(CHAIR, 0.3)])
        )
    belief = method_map.belief()
    np.testing.assert_array_equal(belief.accepted, method_map.found_mask())
    assert not (belief.accepted & belief.candidate).any()
    assert not (belief.rejected & (belief.accepted | belief.candidate)).any()


@pytest.mark.parametrize("name", ["latest", "ground_truth"])
def test_methods_that_accept_every_target_cell_have_no_candidates(name):
    method_map = build(name)
    method_map.update(observe([HERE], [distribution(CHAIR, 0.3)]))
    assert layers(method_map) == (True, False, False)


@pytest.mark.parametrize(
    "name, params", [("averaging", {}), ("weighted_averaging", {}), ("log_odds", {})]
)
def test_uncertain_target_cells_are_candidates_until_certain(name, params):
    method_map = build(name, max_uncertainty=0.4, **params)
    method_map.update(
        observe([HERE], [distribution(CHAIR, 0.3)])
    )  # shown as the target, too uncertain
    assert layers(method_map) == (False, True, False)
    assert method_map.belief().uncertainty[20, 24] > 0.4
    for _ in range(6):
        method_map.update(observe([HERE], [distribution(CHAIR, 0.97)]))
    assert layers(method_map) == (True, False, False)


def test_latest_filtered_keeps_an_uncertain_target_prediction_as_a_candidate():
    method_map = build("latest_filtered", max_uncertainty=0.5)
    method_map.update(observe([HERE], [distribution(CHAIR, 0.3)]))
    assert not method_map.target_mask()[20, 24]  # mapped as a plain obstacle ...
    assert layers(method_map) == (False, True, False)  # ... but still worth a closer look
    method_map.update(observe([HERE], [distribution(CHAIR, 0.97)]))
    assert layers(method_map) == (True, False, False)
    method_map.update(observe([HERE], [distribution(FLOOR, 0.97)]))
    assert layers(method_map) == (False, False, False)


def test_hits_views_candidates_wait_for_views_and_low_ratios_are_rejected():
    method_map = build("hits_views", view_distance=2.0, min_views=3, min_ratio=0.5)
    method_map.update(observe([HERE], [distribution(CHAIR, 0.9)]))
    assert layers(method_map) == (False, True, False)  # one view: not judged yet
    for _ in range(3):
        method_map.update(observe([HERE], [distribution(FLOOR, 0.9)]))
    method_map.update(observe([HERE], [distribution(CHAIR, 0.9)]))  # 2 hits / 5 views: blacklisted
    assert layers(method_map) == (False, False, True)
    other = cell(30, 30)
    for _ in range(3):
        method_map.update(observe([other], [distribution(CHAIR, 0.9)]))
    assert method_map.belief().accepted[30, 30]


def test_skill_fusion_shows_evidence_below_its_threshold_as_a_candidate():
    method_map = build("skill_fusion", erosion_radius=0, decay=0.5, threshold=2.5)
    method_map.update(observe([HERE], [distribution(CHAIR, 0.9)]))  # G = 1: evidence, not shown
    assert not method_map.target_mask()[20, 24]
    assert layers(method_map) == (False, True, False)
    for _ in range(2):
        method_map.update(observe([HERE], [distribution(CHAIR, 0.9)]))  # G = 3 > T
    assert layers(method_map) == (True, False, False)
    for _ in range(3):
        method_map.update(observe([HERE], [distribution(FLOOR, 0.9)]))  # G = 3 · 0.5³ < 0.5
    assert layers(method_map) == (False, False, False)


def test_stubborn_without_a_classifier_shows_target_cells_as_candidates():
    method_map = build("stubborn")
    method_map.update(observe([HERE], [distribution(CHAIR, 0.95)]))
    assert layers(method_map) == (False, True, False)


def test_belief_is_a_copy_of_the_map_state():
    method_map = build("weighted_averaging")
    method_map.update(observe([HERE], [distribution(CHAIR, 0.97)]))
    belief = method_map.belief()
    method_map.update(observe([HERE], [distribution(FLOOR, 0.97)]))
    method_map.update(observe([HERE], [distribution(FLOOR, 0.97)]))
    assert belief.accepted[20, 24] and not method_map.belief().accepted[20, 24]


def test_belief_crops_have_one_channel_per_layer():
    config = EgoMapConfig(pixels=32, belief=True)
    assert config.channels == BELIEF_CHANNELS and config.has_uncertainty
    big = EgoMaps(config, GRID)  # 2 m x 2 m grid, the agent at its centre facing +x
    explored = np.ones(GRID.shape, bool)
    occupied = np.zeros(GRID.shape, bool)
    belief = Belief(
        accepted=np.zeros(GRID.shape, bool),
        candidate=np.zeros(GRID.shape, bool),
        rejected=np.zeros(GRID.shape, bool),
        uncertainty=np.full(GRID.shape, 0.5, np.float32),
    )
    belief.accepted[20, 28] = belief.candidate[20, 32] = belief.rejected[20, 36] = (
        True  # 0.4, 0.6, 0.8 m ahead
    )
    crops = big((1.0, 1.0, 0.0), explored, occupied, None, belief=belief)
    local = crops["local"]
    assert local.shape == (6, 32, 32)
    ahead = {
        name: np.nonzero(local[index, :, 16] | local[index, :, 15])[0]
        for index, name in enumerate(BELIEF_CHANNELS)
    }
    # Row 0 is ahead: farther cells are at smaller rows.
    assert ahead["accepted"].mean() > ahead["candidate"].mean() > ahead["rejected"].mean()
    assert set(np.unique(local[5])) <= {
        0,
        128,
    }  # uncertainty 0.5 where explored (inside the grid), 0 outside
    with pytest.raises(ValueError, match="belief"):
        big((1.0, 1.0, 0.0), explored, occupied, None)
    with pytest.raises(ValueError, match="uncertainty"):
        EgoMapConfig(belief=True, uncertainty=True)
