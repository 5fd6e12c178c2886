"""Each aggregation method on hand-built observation sequences."""

from __future__ import annotations

import json

import numpy as np
import pytest

from objnav_env.core.categories import CATEGORIES, CATEGORY_INDEX
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods import METHODS
from objnav_env.mapping.methods.configs import (
    PAPER_ROWS,
    MethodConfig,
    build_method_map,
    tuned_profile,
)
from objnav_env.mapping.methods.skill_fusion import erode_cells
from objnav_env.mapping.methods.stubborn import GaussianNaiveBayes
from objnav_env.mapping.projection import CellObservation
from objnav_env.perception.calibration import normalized_entropy

GRID = MapGrid((0.0, 0.0), 0.05, (40, 40))  # 2 m x 2 m
CLASSES = len(CATEGORIES)
CHAIR, FLOOR, SOFA = CATEGORY_INDEX["chair"], CATEGORY_INDEX["floor"], CATEGORY_INDEX["sofa"]
#: The uncertainty-aware methods with their variants: (name, params).
UNCERTAINTY_AWARE = [
    ("latest_filtered", {}),
    ("log_odds", {}),
    ("averaging", {}),
    ("weighted_averaging", {"weighting": "inverse"}),
    ("weighted_averaging", {"weighting": "complement"}),
]
AGENT = (1.0, 1.0)


def cell(row: int, col: int) -> int:
    return row * GRID.shape[1] + col


def distribution(category: int, confidence: float) -> np.ndarray:
    """``confidence`` on ``category``, the rest spread evenly over the other classes."""
    p = np.full(CLASSES, (1.0 - confidence) / (CLASSES - 1), dtype=np.float32)
    p[category] = confidence
    return p


def observe(
    cells: list[int], probabilities: list[np.ndarray], distance: float = 1.0
) -> CellObservation:
    p = np.stack(probabilities).astype(np.float32)
    index = np.asarray(cells, dtype=np.int64)
    return CellObservation(
        cells=index,
        height=np.full(len(index), 0.5, np.float32),
        distance=np.full(len(index), distance, np.float32),
        pixel=np.arange(len(index)),
        labels=np.argmax(p, axis=1).astype(np.uint8),
        probabilities=p,
        uncertainty=normalized_entropy(p, axis=1).astype(np.float32),
        class_to_category=np.arange(CLASSES),
    )


def build(name: str, **params):
    method_map = METHODS.build(name, **params)
    method_map.reset(GRID, CHAIR)
    return method_map


@pytest.mark.parametrize("name", METHODS.names())
def test_every_method_starts_empty_and_reads_out_map_shapes(name):
    method_map = build(name)
    assert not method_map.found(AGENT, 1.0)
    method_map.update(observe([cell(20, 20)], [distribution(FLOOR, 0.9)]))
    assert method_map.labels().shape == GRID.shape and method_map.labels().dtype == np.uint8
    assert method_map.target_mask().shape == GRID.shape and not method_map.target_mask().any()
    u = method_map.uncertainty()
    assert u is None or (u.shape == GRID.shape and 0 <= u.min() and u.max() <= 1)
    assert not method_map.found(AGENT, 1.0)


@pytest.mark.parametrize("name", METHODS.names())
def test_unknown_parameters_are_rejected_with_the_known_ones(name):
    with pytest.raises(ValueError, match="unknown parameter"):
        METHODS.build(name, nonsense=1)


@pytest.mark.parametrize(
    "name, params",
    [
        ("hits_views", {"min_ratio": 1.5}),
        ("skill_fusion", {"decay": -0.1}),
        ("averaging", {"max_uncertainty": float("nan")}),
        ("weighted_averaging", {"weighting": "median"}),
        ("latest_filtered", {"max_uncertainty": 2.0}),
    ],
)
def test_out_of_range_parameters_are_rejected(name, params):
    with pytest.raises(ValueError, match=name):
        METHODS.build(name, **params)


def test_probability_methods_refuse_label_only_cells():
    method_map = build("averaging")
    cells = observe([cell(1, 1)], [distribution(FLOOR, 0.9)])
    label_only = CellObservation(
        cells.cells, cells.height, cells.distance, cells.pixel, cells.labels
    )
    with pytest.raises(ValueError, match="needs class probabilities"):
        method_map.update(label_only)
    assert build("latest").needs_probabilities is False
    for name in ("hits_views", "skill_fusion"):
        build(name).update(label_only)  # label methods accept detector-style cells


@pytest.mark.parametrize("name, params", UNCERTAINTY_AWARE)
def test_one_spurious_uncertain_detection_does_not_raise_found(name, params):
    method_map = build(name, **params)
    target_cell = cell(20, 24)  # 0.2 m from the agent
    for _ in range(3):  # the cell is first seen as floor, confidently
        method_map.update(observe([target_cell], [distribution(FLOOR, 0.9)]))
    spurious = distribution(CHAIR, 0.2)  # argmax chair, but nearly uniform: u ≈ 0.93
    method_map.update(observe([target_cell], [spurious]))
    assert not method_map.found(AGENT, 1.0)
    # A fresh cell whose only observation is the spurious one: still no found decision.
    method_map.update(observe([cell(21, 24)], [spurious]))
    assert not method_map.found(AGENT, 1.0)


@pytest.mark.parametrize("name, params", UNCERTAINTY_AWARE)
def test_consistent_confident_detections_raise_found(name, params):
    method_map = build(name, **params)
    for _ in range(4):
        method_map.update(observe([cell(20, 24)], [distribution(CHAIR, 0.95)]))
    assert method_map.target_mask()[20, 24]
    assert method_map.found(AGENT, 1.0)
    assert not method_map.found((0.1, 0.1), 0.5)  # too far from the cell


def test_uncertainty_found_off_accepts_any_target_cell():
    strict, loose = build("averaging"), build("averaging", uncertainty_found=False)
    for method_map in (strict, loose):
        method_map.update(observe([cell(20, 24)], [distribution(CHAIR, 0.2)]))
    assert not strict.found(AGENT, 1.0) and loose.found(AGENT, 1.0)


def test_hits_views_blacklists_a_cell_whose_ratio_is_too_low():
    method_map = build("hits_views", view_distance=2.0, min_views=4, min_ratio=0.5)
    c = cell(20, 24)
    method_map.update(observe([c], [distribution(CHAIR, 0.9)]))
    assert method_map.target_mask()[20, 24] and not method_map.found(
        AGENT, 1.0
    )  # 1 view: not judged yet
    for _ in range(3):
        method_map.update(observe([c], [distribution(FLOOR, 0.9)]))
    method_map.update(observe([c], [distribution(CHAIR, 0.9)]))  # 2 hits / 5 views < 0.5
    assert not method_map.target_mask()[20, 24] and not method_map.found(AGENT, 1.0)
    for _ in range(10):  # blacklisted for good, however often it is seen as the target later
        method_map.update(observe([c], [distribution(CHAIR, 0.9)]))
    assert not method_map.target_mask()[20, 24] and method_map.labels()[20, 24] == 0


def test_hits_views_confirms_a_consistent_cell_and_ignores_far_views():
    method_map = build("hits_views", view_distance=2.0, min_views=3, min_ratio=0.6)
    c = cell(20, 24)
    for _ in range(5):
        method_map.update(
            observe([c], [distribution(CHAIR, 0.9)], distance=3.0)
        )  # too far to count
    assert method_map.target_mask()[20, 24] and not method_map.found(AGENT, 1.0)
    for _ in range(3):
        method_map.update(observe([c], [distribution(CHAIR, 0.9)], distance=1.0))
    assert method_map.found(AGENT, 1.0)


def test_hits_views_released_counts_far_views_compares_strictly_and_judges_near_the_robot():
    method_map = build("hits_views_released", view_distance=2.0, min_views=3, min_ratio=0.5)
    c = cell(20, 24)
    method_map.update(observe([c], [distribution(CHAIR, 0.9)], distance=1.0))  # 1 hit / 1 view
    for _ in range(2):  # far views count views (not hits), and the cell stays shown
        method_map.update(observe([c], [distribution(FLOOR, 0.9)], distance=3.0))
    assert method_map.target_mask()[20, 24] and method_map.labels()[20, 24] == CHAIR
    method_map.update(observe([c], [distribution(CHAIR, 0.9)], distance=1.0))  # 2 / 4
    # views 4 > 3, but the ratio 0.5 is not > 0.5: no found cell; judged only near the robot.
    assert not method_map.found_mask()[20, 24]
    far_away = (0.3, 0.3)
    assert not method_map.found(far_away, 0.5) and method_map.target_mask()[20, 24]
    assert not method_map.found(AGENT, 1.0)  # near: judged and blacklisted for the episode
    assert not method_map.target_mask()[20, 24] and method_map.belief().rejected[20, 24]
    for _ in range(10):
        method_map.update(observe([c], [distribution(CHAIR, 0.9)], distance=1.0))
    assert not method_map.target_mask()[20, 24] and not method_map.found(AGENT, 1.0)


def test_hits_views_released_accepts_a_cell_above_the_ratio_and_takes_the_tuned_values():
    method_map = build("hits_views_released", view_distance=2.0, min_views=2, min_ratio=0.5)
    c = cell(20, 24)
    for label in (CHAIR, CHAIR, FLOOR):  # 2 hits / 3 views > 0.5 with 3 > 2 views
        method_map.update(observe([c], [distribution(label, 0.9)]))
    assert method_map.target_mask()[20, 24]  # shown although its newest label is floor
    assert method_map.found(AGENT, 1.0)
    spec, tuned = (
        MethodConfig("hits_views_released"),
        tuned_profile("seg_rgbd", MethodConfig("hits_views")),
    )
    assert (
        build_method_map(spec, "seg_rgbd").params.min_views
        == build_method_map(MethodConfig("hits_views"), "seg_rgbd").params.min_views
    )
    assert tuned_profile("seg_rgbd", spec) == tuned == "shortest_path"


def test_skill_fusion_value_grows_on_hits_and_decays_on_observed_non_target_cells():
    method_map = build("skill_fusion", erosion_radius=0, decay=0.5, threshold=1.5)
    c = cell(20, 24)
    method_map.update(observe([c], [distribution(CHAIR, 0.9)]))
    assert not method_map.target_mask()[20, 24]  # G = 1
    method_map.update(observe([c], [distribution(CHAIR, 0.9)]))
    assert method_map.found(AGENT, 1.0)  # G = 2 > 1.5
    method_map.update(observe([c], [distribution(FLOOR, 0.9)]))  # G = 1
    assert not method_map.target_mask()[20, 24] and not method_map.found(AGENT, 1.0)
    assert method_map.rule.value[c] == pytest.approx(1.0)
    method_map.update(observe([cell(5, 5)], [distribution(FLOOR, 0.9)]))  # unobserved cells keep G
    assert method_map.rule.value[c] == pytest.approx(1.0)


def test_skill_fusion_released_opens_each_frame_and_leaves_removed_cells_out():
    method_map = build("skill_fusion_released", decay=0.5, threshold=0.5)
    block = [cell(r, c) for r in range(10, 15) for c in range(10, 15)]
    lonely = cell(30, 30)
    target = [distribution(CHAIR, 0.9)]
    method_map.update(observe(block + [lonely], target * 26))
    assert method_map.found_mask()[10:15, 10:15].all()  # the opening restores a solid block
    assert not method_map.target_mask()[30, 30] and method_map.rule.value[lonely] == 0.0
    method_map.update(observe([lonely], [distribution(FLOOR, 0.9)]))  # seen as floor: decays
    method_map.update(observe(block, target * 25))
    assert method_map.rule.value[block[0]] == pytest.approx(2.0)
    # A lone detection is left out of the update: the cell keeps its value, however often.
    before = method_map.rule.value[lonely]
    for _ in range(3):
        method_map.update(observe([lonely], target))
    assert method_map.rule.value[lonely] == before


def test_skill_fusion_erosion_drops_isolated_detections_but_keeps_solid_ones():
    block = [cell(r, c) for r in range(10, 15) for c in range(10, 15)]
    lonely = cell(30, 30)
    survives = erode_cells(np.array(block + [lonely]), GRID.shape, 1)
    assert not survives[-1]
    assert survives[block.index(cell(12, 12))] and not survives[block.index(cell(10, 10))]
    assert erode_cells(np.array([lonely]), GRID.shape, 0).all()


def test_log_odds_and_averaging_match_hand_computed_posteriors():
    p1, p2 = distribution(CHAIR, 0.6), distribution(SOFA, 0.5)
    c = cell(20, 24)
    log_odds, mean, weighted = build("log_odds"), build("averaging"), build("weighted_averaging")
    for method_map in (log_odds, mean, weighted):
        for p in (p1, p2):
            method_map.update(observe([c], [p]))
    product = p1 * p2 / (p1 * p2).sum()
    u1, u2 = normalized_entropy(np.stack([p1, p2]), axis=1)
    expected = {
        "log_odds": product,
        "averaging": (p1 + p2) / 2,
        "weighted_averaging": (p1 / u1 + p2 / u2) / (1 / u1 + 1 / u2),
    }
    for method_map in (log_odds, mean, weighted):
        posterior = expected[method_map.name]
        assert method_map.labels()[20, 24] == np.argmax(posterior)
        assert method_map.uncertainty()[20, 24] == pytest.approx(
            normalized_entropy(posterior[None], axis=1)[0], abs=1e-5
        )
    complement = build("weighted_averaging", weighting="complement")
    for p in (p1, p2):
        complement.update(observe([c], [p]))
    posterior = (p1 * (1 - u1) + p2 * (1 - u2)) / ((1 - u1) + (1 - u2))
    assert complement.uncertainty()[20, 24] == pytest.approx(
        normalized_entropy(posterior[None], axis=1)[0], abs=1e-5
    )


def test_latest_overwrites_and_ground_truth_keeps_the_highest_point():
    latest, truth = build("latest"), build("ground_truth")
    c = cell(20, 24)
    high = observe([c], [distribution(CHAIR, 0.9)])
    low = CellObservation(
        **{
            **high.__dict__,
            "height": np.array([0.0], np.float32),
            "labels": np.array([FLOOR], np.uint8),
        }
    )
    for method_map in (latest, truth):
        method_map.update(high)
        method_map.update(low)
    assert latest.labels()[20, 24] == FLOOR and not latest.found(AGENT, 1.0)
    assert truth.labels()[20, 24] == CHAIR and truth.found(AGENT, 1.0)


def test_gaussian_naive_bayes_separates_two_clusters_and_round_trips():
    rng = np.random.default_rng(0)
    real = rng.normal([20, 15, 0.9, 0.3], 1.0, size=(200, 4))
    false = rng.normal([3, 1, 0.5, 0.9], 1.0, size=(200, 4))
    model = GaussianNaiveBayes.fit(
        np.vstack([real, false]), np.r_[np.ones(200, bool), np.zeros(200, bool)]
    )
    assert (
        model.probability_real(real).mean() > 0.95 and model.probability_real(false).mean() < 0.05
    )
    again = GaussianNaiveBayes.from_dict(json.loads(json.dumps(model.to_dict())))
    np.testing.assert_allclose(again.probability_real(real), model.probability_real(real))
    with pytest.raises(ValueError, match="both"):
        GaussianNaiveBayes.fit(real, np.ones(200, bool))


def _classifier_file(tmp_path):
    """A classifier that calls a cell real after many confident views."""
    rng = np.random.default_rng(1)
    real = rng.normal([8, 7, 0.95, 0.05], [1, 1, 0.02, 0.02], size=(100, 4))
    false = rng.normal([1, 0.3, 0.3, 0.7], [0.5, 0.1, 0.05, 0.05], size=(100, 4))
    model = GaussianNaiveBayes.fit(
        np.vstack([real, false]), np.r_[np.ones(100, bool), np.zeros(100, bool)]
    )
    path = tmp_path / "stubborn_test.json"
    path.write_text(json.dumps({"categories": {"chair": model.to_dict()}}))
    return path


@pytest.mark.parametrize("name", ["stubborn", "stubborn_released"])
def test_stubborn_found_needs_the_classifier_to_call_the_cell_real(tmp_path, name):
    method_map = build(name, classifier=str(_classifier_file(tmp_path)))
    c = cell(20, 24)
    method_map.update(observe([c], [distribution(CHAIR, 0.3)]))
    assert method_map.target_mask()[20, 24] and not method_map.found(AGENT, 1.0)
    for _ in range(8):
        method_map.update(observe([c], [distribution(CHAIR, 0.95)]))
    assert method_map.found(AGENT, 1.0)


def test_stubborn_reports_missing_and_corrupt_classifiers(tmp_path):
    with pytest.raises(FileNotFoundError, match="fit_stubborn"):
        build("stubborn", classifier=str(tmp_path / "missing.json"))
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="corrupt"):
        build("stubborn", classifier=str(bad))
    with pytest.raises(ValueError, match="no model for target 'sofa'"):
        METHODS.build("stubborn", classifier=str(_classifier_file(tmp_path))).reset(GRID, SOFA)


def test_stubborn_released_takes_the_more_probable_class_and_its_own_classifier_file():
    from objnav_env.mapping.methods.base import perception_data, search_space_of

    params_type = METHODS.get("stubborn_released").params_type
    assert params_type().min_probability_real == 0.5 and search_space_of(params_type) == {}
    with pytest.raises(ValueError, match="stubborn_observed_noisy.json.*--negatives observed"):
        perception_data("stubborn_released", "noisy", {})
    assert perception_data("stubborn_released", "x", {"classifier": "own.json"}) == {}


def test_method_spec_keys_round_trip_and_reject_impossible_switches():
    assert len({spec.key for spec in PAPER_ROWS}) == len(PAPER_ROWS)
    for spec in PAPER_ROWS:
        assert MethodConfig.parse(spec.key) == spec
    assert (
        MethodConfig("latest", calibrated=True).calibrated is False
    )  # labels only: no temperature
    with pytest.raises(ValueError, match="no uncertainty found rule"):
        MethodConfig("hits_views", uncertainty_found=True)
    with pytest.raises(ValueError, match="weighting"):
        MethodConfig("averaging", weighting="complement")
    with pytest.raises(ValueError, match="unknown method"):
        MethodConfig("median")
    with pytest.raises(ValueError, match="unknown flag"):
        MethodConfig.parse("averaging/loud")


def test_build_method_layers_defaults_tuned_values_spec_and_overrides(tmp_path):
    spec = MethodConfig("averaging", uncertainty_found=True)
    (tmp_path / "mymodel.json").write_text(
        json.dumps({"rows": {"averaging": {"params": {"max_uncertainty": 0.25}}}})
    )
    assert build_method_map(spec, "mymodel", folder=tmp_path).params.max_uncertainty == 0.25
    assert (
        build_method_map(
            spec, "mymodel", {"max_uncertainty": 0.6}, folder=tmp_path
        ).params.max_uncertainty
        == 0.6
    )
    assert (
        build_method_map(spec, "other", folder=tmp_path).params.max_uncertainty == 0.4
    )  # the default
    off = build_method_map(
        MethodConfig("averaging", uncertainty_found=False), "mymodel", folder=tmp_path
    )
    assert off.params.uncertainty_found is False
    (tmp_path / "broken.json").write_text(json.dumps({"rows": {"averaging": {"nope": 1}}}))
    with pytest.raises(ValueError, match="corrupt"):
        build_method_map(spec, "broken", folder=tmp_path)
    with pytest.raises(ValueError, match="no Stubborn classifier"):
        build_method_map(MethodConfig("stubborn"), "no_such_model", folder=tmp_path)


def test_search_tuning_profile_reads_its_own_file_and_falls_back_to_the_shortest_path_one(tmp_path):
    rows = {
        "averaging": {"params": {"max_uncertainty": 0.6}},
        "log_odds": {"params": {"max_uncertainty": 0.5}},
    }
    (tmp_path / "mymodel.json").write_text(json.dumps({"rows": rows}))
    (tmp_path / "mymodel.search.json").write_text(
        json.dumps({"rows": {"averaging": {"params": {"max_uncertainty": 0.2}}}})
    )
    averaging, log_odds = MethodConfig("averaging"), MethodConfig("log_odds")
    assert build_method_map(averaging, "mymodel", folder=tmp_path).params.max_uncertainty == 0.6
    assert (
        build_method_map(
            averaging, "mymodel", folder=tmp_path, tuning="search"
        ).params.max_uncertainty
        == 0.2
    )
    assert (
        build_method_map(
            log_odds, "mymodel", folder=tmp_path, tuning="search"
        ).params.max_uncertainty
        == 0.5
    )
    assert tuned_profile("mymodel", averaging, tmp_path, "search") == "search"
    assert tuned_profile("mymodel", log_odds, tmp_path, "search") == "shortest_path"
    assert tuned_profile("mymodel", MethodConfig("latest"), tmp_path, "search") == ""
    (tmp_path / "mymodel.search.json").write_text(
        json.dumps({"rows": {"averaging": {"params": {"max_uncertainty": 7}}}})
    )
    with pytest.raises(
        ValueError, match=r"mymodel\.search\.json.*--tuning search --update-shipped"
    ):
        build_method_map(averaging, "mymodel", folder=tmp_path, tuning="search")
    with pytest.raises(ValueError, match="unknown tuning"):
        build_method_map(averaging, "mymodel", folder=tmp_path, tuning="greedy")


def test_data_files_come_from_the_rules_hook_and_features_from_the_method_map():
    from objnav_env.mapping.methods.base import perception_data

    assert perception_data("stubborn", "seg_rgbd", {}) == {"classifier": "stubborn_seg_rgbd.json"}
    assert perception_data("stubborn", "seg_rgbd", {"classifier": "mine.json"}) == {}
    assert perception_data("averaging", "seg_rgbd", {}) == {}
    stubborn = build_method_map(MethodConfig("stubborn"), "seg_rgbd")
    assert stubborn.params.classifier == "stubborn_seg_rgbd.json"
    stubborn.reset(GRID, target=CATEGORY_INDEX["bed"])
    assert stubborn.features.shape == (40 * 40, 4)
    with pytest.raises(ValueError, match="keeps no per-cell features"):
        _ = METHODS.build("averaging").features


def test_a_label_only_method_registered_after_import_is_seen_as_one():
    """Plug-ins register after this package is imported (``--plugin``): which methods read
    labels only is asked at call time. In a fresh interpreter, so the registry stays clean."""
    import subprocess
    import sys

    program = """
from dataclasses import dataclass
from objnav_env.mapping.methods.configs import MethodConfig, label_only_methods
from objnav_env.mapping.methods.base import register_method
from objnav_env.mapping.methods.latest import LatestRule

@dataclass(frozen=True)
class VotesParams:
    pass

register_method("votes_plugin", VotesParams, lambda params: LatestRule(params))
assert not MethodConfig("votes_plugin").uses_probabilities
assert "votes_plugin" in label_only_methods()
print("ok")
"""
    done = subprocess.run(
        [sys.executable, "-c", program], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.stdout.strip() == "ok", done.stderr


def test_the_old_package_path_is_gone():
    """``objnav_env.mapping.aggregators`` became ``objnav_env.mapping.methods`` in 0.1 and its
    shim went in 0.2 (CHANGELOG.md)."""
    import importlib

    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("objnav_env.mapping.aggregators")
