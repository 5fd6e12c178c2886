"""The map pipeline: one temperature per stream, decided in one place; maps ride along."""

from __future__ import annotations

import shutil

import gymnasium as gym
import numpy as np
import pytest

from objnav_env.mapping.methods import METHODS
from objnav_env.mapping.methods.configs import PAPER_ROWS, MethodConfig
from objnav_env.mapping.pipeline import STREAMS, MapPipeline, TrackedMethod, stream_of
from objnav_env.mapping.projection import Projector
from objnav_env.perception import PERCEPTIONS
from objnav_env.perception.calibration import normalized_entropy, softmax
from objnav_env.perception.learned import WEIGHTS_DIR, LearnedSegmentation

FAST = {"split": "val", "width": 64, "height": 48}


def _map(stream: str, method: str = "averaging") -> TrackedMethod:
    return TrackedMethod(method, METHODS.build(method), stream)


def test_every_paper_row_reads_a_known_stream():
    streams = {spec.key: stream_of(spec) for spec in PAPER_ROWS}
    assert set(streams.values()) <= set(STREAMS)
    assert streams["ground_truth"] == "ground_truth"
    assert streams["latest"] == "labels"
    assert (
        streams["averaging"] == "calibrated" and streams["averaging/uncalibrated"] == "uncalibrated"
    )


def test_the_pipeline_decides_each_streams_temperature():
    model = LearnedSegmentation("seg_rgbd")
    pipeline = MapPipeline(model, _map("calibrated"))
    assert pipeline.temperature("calibrated") == model.fitted_temperature() != 1.0
    assert pipeline.temperature("uncalibrated") == 1.0
    with pytest.raises(ValueError, match="no probabilities"):
        pipeline.temperature("labels")
    with pytest.raises(ValueError, match="unknown cell stream"):
        _map("calibrated_twice")


def test_probability_streams_need_a_probability_model():
    with pytest.raises(ValueError, match="class probabilities"):
        MapPipeline(PERCEPTIONS.build("gt"), _map("uncalibrated"))
    pipeline = MapPipeline(PERCEPTIONS.build("gt"), _map("labels", "latest"))
    with pytest.raises(ValueError, match="class probabilities"):
        pipeline.attach([_map("calibrated")])


def test_gathered_probabilities_are_the_calibration_softmax():
    env = gym.make("objnav_env:ObjNav-v0", **FAST, perception="seg_rgbd", method="averaging")
    env.reset(seed=0, options={"episode_index": 0})
    base = env.unwrapped
    projected, output = base.last_projection, base.last_perception
    temperature = base.mapper.temperature("calibrated")
    cells = Projector.gather(projected, output, temperature)
    logits = output.logits.reshape(output.logits.shape[0], -1)[:, projected.pixel].T
    expected = softmax(logits, temperature, axis=1)
    np.testing.assert_array_equal(cells.probabilities, expected)
    np.testing.assert_array_equal(cells.uncertainty, normalized_entropy(expected, axis=1))
    np.testing.assert_array_equal(
        base.last_cells.probabilities, cells.probabilities
    )  # what the env's map saw
    env.close()


@pytest.fixture
def uncalibrated_model(tmp_path):
    """A perception model whose calibration record does not exist yet."""
    shutil.copy(WEIGHTS_DIR / "seg_rgbd.pt", tmp_path / "seg_rgbd.pt")
    PERCEPTIONS.register("_seg_rgbd_uncalibrated")(
        lambda: LearnedSegmentation("seg_rgbd", folder=tmp_path)
    )
    yield "_seg_rgbd_uncalibrated"
    PERCEPTIONS._factories.pop("_seg_rgbd_uncalibrated")


def test_calibrated_false_runs_a_model_without_a_calibration_record(uncalibrated_model):
    env = gym.make(
        "objnav_env:ObjNav-v0",
        **FAST,
        perception=uncalibrated_model,
        method="averaging",
        calibrated=False,
    )
    env.reset(seed=0, options={"episode_index": 0})
    env.step(env.action_space.sample())
    assert env.unwrapped.mapper.main.stream == "uncalibrated"
    env.close()
    with pytest.raises(FileNotFoundError, match="seg_rgbd.calibration.json.*calibrated=False"):
        gym.make("objnav_env:ObjNav-v0", **FAST, perception=uncalibrated_model, method="averaging")
    # Label-only methods never need the temperature either.
    env = gym.make("objnav_env:ObjNav-v0", **FAST, perception=uncalibrated_model, method="latest")
    env.reset(seed=0, options={"episode_index": 0})
    env.close()


def test_attached_maps_ride_along_and_frozen_ones_stop():
    env = gym.make(
        "objnav_env:ObjNav-v0",
        **FAST,
        perception="noisy",
        method="latest",
        task={"end_on_found": False},
    )
    mapper = env.unwrapped.mapper
    twin = TrackedMethod.build(MethodConfig("latest"), "noisy", key="twin")
    frozen = TrackedMethod.build(MethodConfig("latest"), "noisy", key="frozen")
    mapper.attach([twin, frozen])
    env.reset(seed=3, options={"episode_index": 0})
    frozen.frozen = True
    first = frozen.map.labels().copy()
    for _ in range(4):
        env.step(np.array([0.0, 1.0], dtype=np.float32))
    np.testing.assert_array_equal(twin.map.labels(), mapper.main.map.labels())
    np.testing.assert_array_equal(frozen.map.labels(), first)
    assert not np.array_equal(first, twin.map.labels())
    assert [m.key for m in mapper.methods] == ["latest", "twin", "frozen"]
    mapper.detach()
    assert [m.key for m in mapper.methods] == ["latest"]
    env.close()
