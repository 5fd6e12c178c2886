from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from objnav_env.core.categories import CATEGORIES, TARGET_CATEGORIES, category_index
from objnav_env.core.frame import CameraIntrinsics, CameraPose, Frame
from objnav_env.perception import PERCEPTIONS
from objnav_env.perception.calibration import (
    ece,
    fit_temperature,
    normalized_entropy,
    softmax,
)
from objnav_env.perception.noisy import LOOKALIKES, NoiseConfig, NoisyPerception

W, H = 160, 120
CHAIR, SOFA = category_index("chair"), category_index("sofa")
STRUCTURE = [category_index(name) for name in ("void", "wall", "floor", "door_frame")]
OFF = NoiseConfig(
    confusion=0.0, false_positive_blobs=0.0, miss_rate_far=0.0, boundary_px=0, logit_noise=0.0
)


def make_frame(near: float = 1.0, far: float = 4.8, width: int = W, height: int = H) -> Frame:
    """Wall above, floor below, a void strip on top; a chair (id 7) near, a sofa (id 1_000_003) far."""
    semantic = np.full((height, width), category_index("floor"), np.uint8)
    semantic[: height // 2] = category_index("wall")
    semantic[: height // 10] = 0
    depth = np.where(semantic == category_index("floor"), 2.0, 3.5).astype(np.float32)
    depth[semantic == 0] = 0.0
    instance = np.zeros((height, width), np.int32)
    boxes = (
        (7, CHAIR, near, slice(height // 3, 2 * height // 3), slice(width // 8, 3 * width // 8)),
        (
            1_000_003,
            SOFA,
            far,
            slice(height // 3, 2 * height // 3),
            slice(5 * width // 8, 7 * width // 8),
        ),
    )
    for ident, category, distance, rows, cols in boxes:
        semantic[rows, cols], instance[rows, cols], depth[rows, cols] = category, ident, distance
    rgb = np.zeros((height, width, 3), np.uint8)
    pose = CameraPose((0.0, 0.0, 0.88), 0.0, -0.35)
    return Frame(
        rgb,
        depth,
        semantic,
        instance,
        pose,
        CameraIntrinsics.from_hfov(width, height, np.deg2rad(79)),
    )


def perceive(config: NoiseConfig, seed: int, frames: int = 1, frame: Frame | None = None) -> list:
    model = NoisyPerception(config)
    model.reset(np.random.default_rng(seed))
    frame = frame or make_frame()
    return [model(frame) for _ in range(frames)]


def test_registered_and_shapes():
    model = PERCEPTIONS.build("noisy")
    assert isinstance(model, NoisyPerception) and model.provides_probabilities
    model.reset(np.random.default_rng(0))
    out = model(make_frame())
    assert out.logits.shape == (len(CATEGORIES), H, W) and out.logits.dtype == np.float32
    assert out.labels.shape == (H, W) and out.labels.dtype == np.uint8
    np.testing.assert_array_equal(out.class_to_category, np.arange(len(CATEGORIES)))
    np.testing.assert_array_equal(out.labels, out.logits.argmax(axis=0))


def test_call_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        NoisyPerception()(make_frame())


def test_reproducible_under_seed():
    a, b, c = (perceive(NoiseConfig(), seed, frames=3) for seed in (5, 5, 6))
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.logits, y.logits)
    assert not all(np.array_equal(x.logits, z.logits) for x, z in zip(a, c))


def test_disabled_noise_is_ground_truth():
    frame = make_frame()
    for out in perceive(NoiseConfig.disabled(), 0, frames=3, frame=frame) + perceive(
        OFF, 1, frame=frame
    ):
        np.testing.assert_array_equal(out.labels, frame.semantic)


def test_false_positive_blobs_paint_targets_on_valid_depth():
    frame = make_frame()
    outs = perceive(replace(OFF, false_positive_blobs=4.0), 2, frames=10, frame=frame)
    targets = [category_index(name) for name in TARGET_CATEGORIES]
    spurious = 0
    for out in outs:
        changed = out.labels != frame.semantic
        assert np.all(frame.depth[changed] > 0)
        assert np.all(np.isin(out.labels[changed], targets))
        spurious += int(changed.sum())
    assert spurious > 100


def test_blob_radius_scales_with_width():
    config = replace(OFF, false_positive_blobs=3.0, blob_radius_px=(6.0, 6.0))
    small = sum(int((o.labels != make_frame().semantic).sum()) for o in perceive(config, 3, 20))
    big_frame = make_frame(width=4 * W, height=4 * H)
    big = sum(
        int((o.labels != big_frame.semantic).sum()) for o in perceive(config, 3, 20, big_frame)
    )
    assert 8 < big / max(small, 1) < 24  # area grows ~16x (edges and overlaps blur it)


def test_miss_rate_grows_with_distance():
    frame = make_frame(near=1.0, far=4.8)
    config = replace(OFF, miss_rate_far=0.8, miss_distance=3.0)
    outs = perceive(config, 4, frames=300, frame=frame)
    near_missed = np.mean([np.all(o.labels[frame.instance == 7] != CHAIR) for o in outs])
    far_missed = np.mean([np.all(o.labels[frame.instance == 1_000_003] != SOFA) for o in outs])
    assert near_missed == 0.0
    assert abs(far_missed - 0.8 * 1.8 / 2.0) < 0.08
    for out in outs:  # a miss is all-or-nothing, and becomes structure context
        sofa = out.labels[frame.instance == 1_000_003]
        assert np.all(sofa == SOFA) or np.all(np.isin(sofa, STRUCTURE))


def test_confusion_is_coherent_and_uses_lookalikes():
    frame = make_frame()
    outs = perceive(replace(OFF, confusion=1.0), 5, frames=40, frame=frame)
    partial = 0
    for out in outs:
        np.testing.assert_array_equal(
            out.labels[frame.instance == 0], frame.semantic[frame.instance == 0]
        )
        for ident, category in ((7, CHAIR), (1_000_003, SOFA)):
            seen = out.labels[frame.instance == ident]
            wrong = np.unique(seen[seen != category])
            assert len(wrong) == 1  # confusion=1: always confused, one look-alike per instance
            assert CATEGORIES[wrong[0]] in LOOKALIKES[CATEGORIES[category]]
            partial += bool(np.any(seen == category))
    assert 0 < partial < 80  # whole instances and half-plane parts both occur


def test_confusion_rate_per_instance():
    frame = make_frame()
    outs = perceive(replace(OFF, confusion=0.3), 6, frames=400, frame=frame)
    rate = np.mean([np.any(o.labels[frame.instance == 7] != CHAIR) for o in outs])
    assert abs(rate - 0.3) < 0.07


def test_boundary_noise_stays_near_edges():
    frame = make_frame()
    outs = perceive(replace(OFF, boundary_px=2), 7, frames=5, frame=frame)
    from scipy import ndimage

    near_edge = ndimage.maximum_filter(frame.instance, 5) != ndimage.minimum_filter(
        frame.instance, 5
    )
    changed = np.any([o.labels != frame.semantic for o in outs], axis=0)
    assert changed.any() and not np.any(changed & ~near_edge)


def test_default_noise_is_overconfident_and_errors_less_certain():
    frame = make_frame()
    outs = perceive(NoiseConfig(), 8, frames=10, frame=frame)
    valid = np.tile(frame.depth.ravel() > 0, len(outs))
    logits = np.concatenate([o.logits.reshape(len(CATEGORIES), -1).T for o in outs])[valid]
    labels = np.tile(frame.semantic.ravel().astype(np.int64), len(outs))[valid]
    temperature = fit_temperature(logits, labels)
    assert temperature > 1.1
    assert ece(logits, labels, temperature) < ece(logits, labels)
    u = normalized_entropy(softmax(logits, temperature, axis=1), axis=1)
    wrong = logits.argmax(axis=1) != labels
    assert wrong.any() and u[wrong].mean() > u[~wrong].mean()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"confusion": 1.5},
        {"false_positive_blobs": -1.0},
        {"blob_radius_px": (10.0, 3.0)},
        {"miss_distance": 6.0},
        {"miss_rate_far": float("nan")},
        {"boundary_px": 1.5},
        {"logit_scale": 0.0},
        {"logit_noise": -0.1},
        {"error_hint": 1.0},
    ],
)
def test_config_validation(kwargs):
    with pytest.raises(ValueError, match="NoiseConfig"):
        NoiseConfig(**kwargs)


def test_rejects_mismatched_frame():
    model = NoisyPerception()
    model.reset(np.random.default_rng(0))
    frame = make_frame()
    bad = replace(frame, depth=frame.depth[:, :-1])
    with pytest.raises(ValueError, match="shape"):
        model(bad)


def test_systematic_errors_mistake_the_same_instance_the_same_way_all_episode():
    """systematic = 1: every instance with look-alikes is one of them in every frame (the whole
    of it), the same one each frame; without per-frame noise nothing else changes."""
    frame = make_frame(near=1.0, far=1.5)  # both close: never missed
    config = replace(OFF, systematic=1.0)
    outputs = perceive(config, seed=3, frames=5, frame=frame)
    chair, sofa = frame.instance == 7, frame.instance == 1_000_003
    for out in outputs:
        for pixels, category in ((chair, "chair"), (sofa, "sofa")):
            (label,) = np.unique(out.labels[pixels])
            assert CATEGORIES[label] in LOOKALIKES[category]
        np.testing.assert_array_equal(out.labels, outputs[0].labels)
        structure = ~(chair | sofa)
        np.testing.assert_array_equal(out.labels[structure], frame.semantic[structure])
    choices = {
        tuple(np.unique(perceive(config, seed, frame=frame)[0].labels[chair])) for seed in range(12)
    }
    assert len(choices) == 2  # the chair is a sofa in some episodes, a table in others


def test_systematic_errors_at_zero_leave_the_draws_as_they_were():
    """The default (0) takes no extra draw: a seed's per-frame errors are those of the model
    before ``systematic`` existed (the digest was taken from that code), so the shipped
    ``noisy`` tables stand."""
    import hashlib

    digest = hashlib.sha256()
    for out in perceive(NoiseConfig(confusion=0.4, false_positive_blobs=1.0), 5, frames=3):
        digest.update(out.logits.tobytes())
    assert digest.hexdigest()[:16] == "ab2c7084e16b3330"


def test_half_the_instances_are_mistaken_at_systematic_one_half():
    from objnav_env.perception.noisy import _LOOKALIKE_COUNTS

    model = NoisyPerception(replace(OFF, systematic=0.5))
    model.reset(np.random.default_rng(0))
    ids = np.arange(1, 2001)
    category = np.full(ids.size, CHAIR)
    assert _LOOKALIKE_COUNTS[CHAIR] == 2
    share = (model._mistaken_as(ids, category) >= 0).mean()
    assert 0.45 < share < 0.55


def test_noisy_random_draws_its_errors_per_episode_within_the_ranges():
    from objnav_env.perception.noisy import NoiseRanges, RandomizedNoisyPerception

    model = PERCEPTIONS.build("noisy_random")
    assert isinstance(model, RandomizedNoisyPerception) and model.provides_probabilities
    drawn = []
    for seed in range(20):
        model.reset(np.random.default_rng(seed))
        drawn.append(model.config)
        model(make_frame())
    for name, (low, high) in NoiseRanges().ranges().items():
        values = [getattr(config, name) for config in drawn]
        assert low <= min(values) < max(values) <= high, name
    model.reset(np.random.default_rng(7))
    again = RandomizedNoisyPerception()
    again.reset(np.random.default_rng(7))
    assert again.config == model.config
    np.testing.assert_array_equal(again(make_frame()).logits, model(make_frame()).logits)


def test_noise_ranges_refuse_inverted_or_invalid_ends():
    from objnav_env.perception.noisy import NoiseRanges

    with pytest.raises(ValueError, match="low <= high"):
        NoiseRanges(confusion=(0.5, 0.1))
    with pytest.raises(ValueError, match="confusion"):
        NoiseRanges(confusion=(0.1, 1.5))
    with pytest.raises(ValueError, match="low, high"):
        NoiseRanges(systematic=(0.1,))
    env_ranges = PERCEPTIONS.get("noisy_random").params_type(systematic=[0.2, 0.4])
    assert env_ranges.ranges()["systematic"] == (0.2, 0.4)  # JSON lists are fine
