"""The stand-in perception family: coherent errors, labels its logits agree with, recoverable
overconfidence, and the shipped fits."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from objnav_env.core.categories import category_index
from objnav_env.perception import PERCEPTIONS
from objnav_env.perception.calibration import ece, fit_temperature
from objnav_env.perception.standin import (
    NETWORKS,
    StandinConfig,
    StandinPerception,
    fit_path,
    load_fit,
    search_space,
    smooth_field,
)
from tests.perception.test_noisy import CHAIR, SOFA, make_frame

QUIET = StandinConfig(
    confusion=0.0,
    systematic=0.0,
    false_positive_blobs=0.0,
    miss_rate_far=0.0,
    boundary_px=0,
    region_errors=0.0,
)


def outputs(config: StandinConfig, seed: int, frames: int = 1):
    model = StandinPerception(config)
    model.reset(np.random.default_rng(seed))
    frame = make_frame()
    return frame, [model(frame) for _ in range(frames)]


def test_the_same_seed_gives_the_same_output_and_another_seed_another():
    _, first = outputs(StandinConfig(confusion=0.5), 3, frames=3)
    _, again = outputs(StandinConfig(confusion=0.5), 3, frames=3)
    _, other = outputs(StandinConfig(confusion=0.5), 4, frames=3)
    for a, b in zip(first, again):
        np.testing.assert_array_equal(a.labels, b.labels)
        np.testing.assert_array_equal(a.logits, b.logits)
    assert any(not np.array_equal(a.logits, c.logits) for a, c in zip(first, other))


def test_without_errors_labels_are_ground_truth():
    frame, (output,) = outputs(QUIET, 0)
    np.testing.assert_array_equal(output.labels, frame.semantic)
    assert output.logits.dtype == np.float32


@pytest.mark.parametrize(
    "config",
    [
        StandinConfig(),
        StandinConfig(confusion=0.6, region_errors=0.4, false_positive_blobs=3.0),
        StandinConfig(confidence_spread=3.0, runner_up=0.9, region_errors=0.6),
    ],
)
def test_the_label_is_the_argmax_of_the_logits(config):
    _, frames = outputs(config, 1, frames=4)
    for output in frames:
        np.testing.assert_array_equal(output.logits.argmax(axis=0), output.labels)


def test_a_confused_object_is_wrong_as_a_whole_or_half_not_as_speckle():
    frame, frames = outputs(replace(QUIET, confusion=1.0), 2, frames=6)
    chair = frame.semantic == CHAIR
    for output in frames:
        wrong = chair & (output.labels != CHAIR)
        assert wrong.sum() >= 0.3 * chair.sum()  # at least about half of it


def test_errors_are_less_confident_than_hits():
    frame, frames = outputs(replace(StandinConfig(), confusion=0.5, region_errors=0.3), 5, frames=6)
    right, wrong = [], []
    for output in frames:
        top = output.logits.max(axis=0)
        right.append(top[output.labels == frame.semantic])
        wrong.append(top[output.labels != frame.semantic])
    assert np.concatenate(wrong).mean() < np.concatenate(right).mean()


def test_region_errors_relabel_about_their_share_of_structure():
    frame = make_frame()
    structure = np.isin(frame.semantic, [category_index(n) for n in ("wall", "floor")])
    shares = []
    model = StandinPerception(replace(QUIET, region_errors=0.3))
    model.reset(np.random.default_rng(0))
    for _ in range(40):
        output = model(frame)
        shares.append(np.mean(output.labels[structure] != frame.semantic[structure]))
    assert 0.2 < np.mean(shares) < 0.4


def test_the_smooth_field_is_standard_normal_on_average_and_smooth():
    rng = np.random.default_rng(0)
    fields = np.stack([smooth_field(rng, 120, 160) for _ in range(200)])
    assert abs(fields.mean()) < 0.05
    neighbours = np.abs(np.diff(fields, axis=2)).mean()
    assert neighbours < 0.1 * fields.std()  # neighbouring pixels nearly agree


def _pixels(config: StandinConfig, frames: int = 12):
    frame = make_frame()
    model = StandinPerception(config)
    model.reset(np.random.default_rng(0))
    pixels = np.random.default_rng(1).choice(frame.semantic.size, 3000, replace=False)
    logits, labels = [], []
    for _ in range(frames):
        output = model(frame)
        logits.append(output.logits.reshape(output.logits.shape[0], -1)[:, pixels].T)
        labels.append(frame.semantic.ravel()[pixels].astype(np.int64))
    return np.concatenate(logits), np.concatenate(labels)


@pytest.mark.parametrize("spread", [0.5, 1.5])
def test_it_is_calibrated_at_its_overconfidence_and_a_fitted_temperature_finds_it(spread):
    config = StandinConfig(
        overconfidence=4.0,
        confusion=0.3,
        region_errors=0.25,
        confidence_spread=spread,
        runner_up=0.9,
    )
    logits, labels = _pixels(config)
    assert ece(logits, labels, 4.0) < 0.06  # calibrated by construction
    assert ece(logits, labels) > 0.1  # overconfident as output
    temperature = fit_temperature(logits, labels)
    assert 2.0 < temperature < 5.0
    assert ece(logits, labels, temperature) < 0.08  # NLL's T is not quite ECE's


def goal_outputs(config: StandinConfig, goal: str | None, frames: int = 1, seed: int = 0):
    model = StandinPerception(config)
    model.reset(np.random.default_rng(seed))
    if goal is not None:
        model.set_goal(category_index(goal))
    frame = make_frame()
    return frame, [model(frame) for _ in range(frames)]


def test_a_look_alike_of_the_goal_is_taken_for_it_whole_and_the_goal_never_for_another():
    # the frame's sofa looks like a chair (its look-alikes: bed, chair), and the chair like a sofa
    frame, frames = goal_outputs(replace(QUIET, goal_lookalikes=1.0), "chair", frames=5)
    sofa, chair = frame.semantic == SOFA, frame.semantic == CHAIR
    for output in frames:
        assert np.all(output.labels[sofa] == CHAIR)
        assert np.all(output.labels[chair] == CHAIR)
        np.testing.assert_array_equal(output.logits.argmax(axis=0), output.labels)
    _, (other,) = goal_outputs(replace(QUIET, goal_lookalikes=1.0), "toilet")
    np.testing.assert_array_equal(other.labels, frame.semantic)  # nothing here looks like one


def test_other_furniture_is_taken_for_the_goal_at_its_own_share():
    frame, (output,) = goal_outputs(replace(QUIET, goal_others=1.0), "toilet")
    furniture = np.isin(frame.semantic, [CHAIR, SOFA])
    assert np.all(output.labels[furniture] == category_index("toilet"))
    assert np.all(output.labels[~furniture] == frame.semantic[~furniture])
    # the sofa looks like the chair goal, so goal_others does not apply to it
    _, (output,) = goal_outputs(replace(QUIET, goal_others=1.0), "chair")
    np.testing.assert_array_equal(output.labels, frame.semantic)


def test_a_look_alike_shows_as_the_goal_in_its_share_of_frames():
    config = replace(QUIET, goal_lookalikes=1.0, goal_lookalike_views=0.5)
    frame, frames = goal_outputs(config, "chair", frames=60, seed=3)
    sofa = frame.semantic == SOFA
    shown = [np.all(output.labels[sofa] == CHAIR) for output in frames]
    untouched = [np.all(output.labels[sofa] == SOFA) for output in frames]
    assert all(a or b for a, b in zip(shown, untouched))  # the whole instance, or none of it
    assert 0.3 < np.mean(shown) < 0.7


def test_which_look_alikes_are_taken_holds_all_episode_and_a_reset_draws_again():
    config = replace(QUIET, goal_lookalikes=0.5)
    taken = []
    for seed in range(12):
        frame, frames = goal_outputs(config, "chair", frames=4, seed=seed)
        sofa = frame.semantic == SOFA
        per_frame = {bool(np.all(output.labels[sofa] == CHAIR)) for output in frames}
        assert len(per_frame) == 1  # one decision per episode
        taken.append(per_frame.pop())
    assert 0 < sum(taken) < len(taken)


def test_without_a_goal_nothing_is_taken_for_one():
    # as when frames are calibrated outside an episode
    frame, (output,) = goal_outputs(replace(QUIET, goal_lookalikes=1.0, goal_others=1.0), None)
    np.testing.assert_array_equal(output.labels, frame.semantic)
    with pytest.raises(ValueError, match="goal category"):
        StandinPerception().set_goal(-1)


def test_the_env_tells_a_goal_conditioned_model_its_goal():
    import gymnasium

    import objnav_env  # noqa: F401  (registers the env IDs)

    env = gymnasium.make(
        "ObjNav-v0", perception="standin", perception_params={"goal_lookalikes": 0.5}
    )
    env.reset(seed=0)
    model = env.unwrapped.mapper.perception
    assert model._goal == category_index(env.unwrapped.task.episode.target)
    env.close()


def test_fitted_temperature_is_the_configs():
    assert StandinPerception(StandinConfig(temperature=2.7)).fitted_temperature() == 2.7


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("overconfidence", 0.0),
        ("region_errors", 1.0),
        ("confusion", 1.5),
        ("runner_up", 0.95),
        ("goal_lookalikes", 1.5),
        ("goal_others", -0.1),
        ("goal_lookalike_views", 0.0),
    ],
)
def test_bad_parameters_are_refused_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        StandinConfig(**{field: value})


def test_every_searched_field_is_a_config_field_with_its_default_inside_its_range():
    defaults = StandinConfig()
    for name, (low, high, _) in search_space().items():
        assert low <= getattr(defaults, name) <= high


def test_a_frame_before_reset_is_refused():
    with pytest.raises(RuntimeError, match="reset"):
        StandinPerception()(make_frame())


@pytest.mark.parametrize("network", NETWORKS)
def test_each_shipped_fit_loads_and_registers(network):
    config = load_fit(network)
    assert fit_path(network).with_suffix(".md").is_file()
    model = PERCEPTIONS.build(f"standin_{network}")
    assert model.standin == config
    assert model.fitted_temperature() == config.temperature


def test_a_missing_fit_names_the_command_that_writes_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="objnav-fit perception --network emsanet"):
        load_fit("emsanet", tmp_path)
    fit_path("emsanet", tmp_path).write_text("{not json")
    with pytest.raises(ValueError, match="corrupt"):
        load_fit("emsanet", tmp_path)
