"""The source domain's camera: exposure, gamma and noise, with invalid depth kept invalid."""

from __future__ import annotations

import numpy as np
import pytest

from objnav_env.pipelines.render_frames import shift_camera


def test_strength_zero_leaves_frames_alone():
    rgb = np.full((6, 8, 3), 120, np.uint8)
    depth = np.ones((6, 8), np.float32)
    out_rgb, out_depth = shift_camera(rgb, depth, 0.0, np.random.default_rng(0))
    assert out_rgb is rgb and out_depth is depth


def test_the_source_camera_changes_images_and_keeps_invalid_depth():
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (24, 32, 3), dtype=np.uint8)
    depth = rng.uniform(0.5, 5.0, (24, 32)).astype(np.float32)
    depth[:4] = 0.0
    out_rgb, out_depth = shift_camera(rgb, depth, 1.0, np.random.default_rng(1))
    assert (
        out_rgb.dtype == np.uint8
        and out_rgb.shape == rgb.shape
        and not np.array_equal(out_rgb, rgb)
    )
    assert (
        out_depth.dtype == np.float32 and (out_depth[:4] == 0).all() and (out_depth[4:] > 0).all()
    )
    assert np.abs(out_depth[4:] / depth[4:] - 1.0).max() < 0.1
    again = shift_camera(rgb, depth, 1.0, np.random.default_rng(1))
    np.testing.assert_array_equal(again[0], out_rgb)


def test_a_systematic_camera_is_the_same_for_every_frame():
    """Fixed exposure and gamma: frames drawn with different generators differ only by noise,
    and the diverse camera's own draws spread far wider."""
    rgb = np.full((24, 32, 3), 100, np.uint8)
    depth = np.ones((24, 32), np.float32)
    bright = [
        shift_camera(rgb, depth, 1.0, np.random.default_rng(seed), camera=(1.0, -1.0))[0].mean()
        for seed in range(6)
    ]
    diverse = [
        shift_camera(rgb, depth, 1.0, np.random.default_rng(seed))[0].mean() for seed in range(6)
    ]
    expected = 255.0 * (100 / 255.0 * 2.0**0.6) ** 0.75  # +0.6 stops, gamma 0.75
    assert np.abs(np.asarray(bright) - expected).max() < 2.0
    assert np.ptp(diverse) > 10 * np.ptp(bright)


def test_a_narrower_source_camera_sees_the_same_poses():
    """A camera's ``hfov_deg`` changes only the camera: the same poses, so the optical axis hits
    the same surface (equal depth at the image centre), while the images differ."""
    from objnav_env.pipelines.render_frames import render_set

    kwargs = dict(trajectory_episodes=0, random_frames=4, seed=3, resolution=(64, 48))
    wide = render_set("val", None, **kwargs)
    narrow = render_set("val", None, cameras=[{"hfov_deg": 40.0}], **kwargs)
    centre = (slice(23, 25), slice(31, 33))
    valid = (wide.depth[(slice(None), *centre)] > 0).all(axis=(1, 2))
    assert valid.any()
    np.testing.assert_allclose(
        narrow.depth[(slice(None), *centre)][valid].astype(float),
        wide.depth[(slice(None), *centre)][valid].astype(float),
        rtol=0.05,
    )
    assert not np.array_equal(narrow.rgb, wide.rgb)


def test_several_sensors_share_the_frames_in_turn():
    """The first sensor's share is the frames one camera alone would render first; the next
    sensor (mounted higher) takes the rest with the same generator."""
    from objnav_env.pipelines.render_frames import render_set

    kwargs = dict(trajectory_episodes=0, seed=5, resolution=(32, 24))
    both = render_set("val", None, random_frames=4, cameras=[{}, {"mount_height": 1.4}], **kwargs)
    alone = render_set("val", None, random_frames=2, **kwargs)
    assert len(both) == 4
    np.testing.assert_array_equal(both.rgb[:2], alone.rgb)
    np.testing.assert_array_equal(both.depth[:2], alone.depth)


@pytest.mark.parametrize(
    ("text", "options"),
    [
        ("58", {"hfov_deg": 58.0}),
        ("57:1.2", {"hfov_deg": 57.0, "mount_height": 1.2}),
        ("70:1.4:-25", {"hfov_deg": 70.0, "mount_height": 1.4, "pitch_deg": -25.0}),
    ],
)
def test_camera_specs_read(text, options):
    from objnav_env.pipelines.render_frames import parse_camera

    assert parse_camera(text) == options


@pytest.mark.parametrize(
    ("text", "message"),
    [("58:1:2:3", "HFOV\\[:HEIGHT"), ("wide", "expected numbers"), ("200", "hfov_deg")],
)
def test_bad_camera_specs_are_refused(text, message):
    from objnav_env.pipelines.render_frames import parse_camera

    with pytest.raises(ValueError, match=message):
        parse_camera(text)
