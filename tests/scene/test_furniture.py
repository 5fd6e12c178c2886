"""Procedural furniture: size boxes, determinism, variants, triangle budget, heights."""

from __future__ import annotations

import numpy as np
import pytest

from objnav_env.core.categories import FURNITURE_CATEGORIES, TARGET_CATEGORIES
from objnav_env.scene.furniture import catalog as F

CASES = [(c, v) for c in F.PROCEDURAL_CATEGORIES for v in range(F.variant_count(c))]
MAX_TRIANGLES = 300


def _sizes(category: str, variant: int, n: int = 6) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng([7, F.PROCEDURAL_CATEGORIES.index(category), variant])
    return [F.sample_size(category, variant, rng) for _ in range(n)]


def test_every_furniture_category_has_three_variants() -> None:
    for category in FURNITURE_CATEGORIES:
        assert F.variant_count(category) >= 3, category
    assert F.variant_count("door_frame") >= 1
    assert set(F.PROCEDURAL_CATEGORIES) == {*FURNITURE_CATEGORIES, "door_frame"}


@pytest.mark.parametrize(("category", "variant"), CASES)
def test_parts_stay_in_size_box(category: str, variant: int) -> None:
    for k, size in enumerate(_sizes(category, variant)):
        raw = F._build_raw(category, variant, size, seed=k)
        verts = np.vstack([m.vertices for m, _ in raw])
        hi = np.array([size[0] / 2, size[1] / 2, size[2]])
        lo = np.array([-hi[0], -hi[1], 0.0])
        assert (verts >= lo - 1e-6).all() and (verts <= hi + 1e-6).all(), (category, variant, size)
        # The object stands on the floor and fills most of its box.
        assert verts[:, 2].min() < 0.01
        assert np.all(verts.max(axis=0) - verts.min(axis=0) >= 0.8 * (hi - lo)), (
            category,
            variant,
            size,
        )


@pytest.mark.parametrize(("category", "variant"), CASES)
def test_parts_are_low_poly_and_shaded(category: str, variant: int) -> None:
    for k, size in enumerate(_sizes(category, variant, 4)):
        parts = F.build_parts(category, variant, size, seed=k)
        assert parts
        assert sum(len(p.mesh.faces) for p in parts) <= MAX_TRIANGLES
        for p in parts:
            assert 0.0 < p.shade <= 1.5
            assert len(p.mesh.faces) > 0 and np.isfinite(p.mesh.vertices).all()


@pytest.mark.parametrize(("category", "variant"), CASES)
def test_build_is_deterministic(category: str, variant: int) -> None:
    size = _sizes(category, variant, 1)[0]
    a = F.build_parts(category, variant, size, seed=123)
    b = F.build_parts(category, variant, size, seed=123)
    assert len(a) == len(b)
    for pa, pb in zip(a, b):
        assert np.array_equal(pa.mesh.vertices, pb.mesh.vertices)
        assert np.array_equal(pa.mesh.faces, pb.mesh.faces)
        assert pa.shade == pb.shade


def test_seed_jitters_details() -> None:
    size = (0.45, 0.5, 0.9)
    builds = {
        tuple(
            np.round(
                np.vstack([p.mesh.vertices for p in F.build_parts("chair", 0, size, s)]).sum(
                    axis=0
                ),
                6,
            )
        )
        for s in range(6)
    }
    assert len(builds) > 1


@pytest.mark.parametrize("category", TARGET_CATEGORIES)
def test_targets_have_geometry_below_mapper_height(category: str) -> None:
    """The downstream mapper keeps points below 0.98 m."""
    for variant in range(F.variant_count(category)):
        for k, size in enumerate(_sizes(category, variant)):
            parts = F.build_parts(category, variant, size, seed=k)
            area_low = area_all = 0.0
            for p in parts:
                tri = p.mesh.vertices[p.mesh.faces]
                a = 0.5 * np.linalg.norm(
                    np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1
                )
                area_all += a.sum()
                area_low += a[tri[:, :, 2].mean(axis=1) < 0.95].sum()
            assert area_low / area_all > 0.3, (category, variant, size, area_low / area_all)


def test_tv_screen_reaches_low() -> None:
    for variant in range(F.variant_count("tv_monitor")):
        for k, size in enumerate(_sizes("tv_monitor", variant, 10)):
            assert size[2] <= 1.2
            parts = F.build_parts("tv_monitor", variant, size, seed=k)
            screen = min(parts, key=lambda p: p.shade)  # the dark screen face
            assert screen.mesh.vertices[:, 2].min() < 0.8, (variant, size)


@pytest.mark.parametrize(
    ("category", "axis", "lo", "hi"),
    [
        ("bed", 1, 1.9, 2.2),
        ("sofa", 0, 1.6, 2.4),
        ("toilet", 2, 0.68, 0.95),
        ("chair", 2, 0.75, 1.05),
        ("tv_monitor", 2, 0.5, 1.2),
    ],
)
def test_sample_size_is_realistic(category: str, axis: int, lo: float, hi: float) -> None:
    rng = np.random.default_rng(0)
    for variant in range(F.variant_count(category)):
        for _ in range(20):
            size = F.sample_size(category, variant, rng)
            assert all(s > 0 for s in size)
            assert lo <= size[axis] <= hi, (category, variant, size)


def test_door_frame_leaves_clear_opening() -> None:
    width, depth, height = 0.9 + 2 * F.DOOR_JAMB_WIDTH, 0.14, 2.1
    for variant in range(F.variant_count("door_frame")):
        verts = np.vstack(
            [
                p.mesh.vertices
                for p in F.build_parts("door_frame", variant, (width, depth, height), 0)
            ]
        )
        # No geometry inside the opening below the header.
        inside = (np.abs(verts[:, 0]) < 0.45 - 1e-6) & (
            verts[:, 2] < height - F.DOOR_HEADER_HEIGHT - 1e-6
        )
        assert not inside.any()


def test_bad_arguments_raise_value_error() -> None:
    with pytest.raises(ValueError, match="known: chair"):
        F.build_parts("spaceship", 0, (1, 1, 1), 0)
    with pytest.raises(ValueError, match="known"):
        F.variant_count("spaceship")
    n = F.variant_count("chair")
    for bad in (-1, n, 1.5, True):
        with pytest.raises(ValueError, match=f"allowed: 0..{n - 1}"):
            F.build_parts("chair", bad, (0.45, 0.5, 0.9), 0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="allowed"):
        F.sample_size("bed", 99, np.random.default_rng(0))
    with pytest.raises(ValueError, match="positive"):
        F.build_parts("chair", 0, (0.45, 0.0, 0.9), 0)


@pytest.mark.parametrize(("category", "variant"), CASES)
def test_sample_size_within_bounds(category: str, variant: int) -> None:
    bounds = F.size_bounds(category, variant)
    for size in _sizes(category, variant, 10):
        for value, (lo, hi) in zip(size, bounds):
            assert lo - 1e-3 <= value <= hi + 1e-3
