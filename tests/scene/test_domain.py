"""The source appearance domain: a seeded, graded shift that keeps what placement relied on."""

from __future__ import annotations

import colorsys

import numpy as np
import pytest

from objnav_env.scene.generation.domain import DomainShift
from objnav_env.scene.generation.generator import generate_apartment
from objnav_env.scene.io.scenes import load_scene, save_scene


@pytest.fixture(scope="module")
def scene():
    return generate_apartment(500_003)


def test_strength_zero_is_the_target_domain(scene):
    assert DomainShift().apply(scene) is scene
    assert DomainShift(0.0, seed=5).apply(scene) is scene


def test_the_source_domain_keeps_layout_and_moves_appearance(scene):
    source = DomainShift(1.0).apply(scene)
    assert (
        source.rooms[0].bounds == scene.rooms[0].bounds
        and source.walls[0].start == scene.walls[0].start
    )
    furniture = [
        (a, b) for a, b in zip(scene.objects, source.objects) if a.category != "door_frame"
    ]
    for before, after in furniture:
        assert (after.position, after.yaw, after.size[:2]) == (
            before.position,
            before.yaw,
            before.size[:2],
        )
        assert after.mesh.variant == 0  # the target's other shape variants are never shown
        assert abs(after.size[2] / before.size[2] - 1.0) <= 0.35 + 1e-3
        assert after.appearance.color != before.appearance.color
    assert any(a.size[2] != b.size[2] for b, a in furniture)
    assert source.lighting.ambient < scene.lighting.ambient
    saturation = [
        colorsys.rgb_to_hls(*o.appearance.color)[2] for o in (source, scene) for o in o.objects
    ]
    half = len(saturation) // 2
    assert np.mean(saturation[:half]) > np.mean(saturation[half:])


def test_the_shift_is_seeded_and_graded(scene, tmp_path):
    a, b = DomainShift(1.0, seed=1).apply(scene), DomainShift(1.0, seed=1).apply(scene)
    assert a == b
    assert DomainShift(1.0, seed=2).apply(scene) != a
    weak = DomainShift(0.3, seed=1).apply(scene)
    hue = lambda s: np.array([colorsys.rgb_to_hls(*o.appearance.color)[0] for o in s.objects])  # noqa: E731
    gap = lambda s: np.abs((hue(s) - hue(scene) + 0.5) % 1.0 - 0.5).mean()  # noqa: E731
    assert 0 < gap(weak) < gap(a)
    save_scene(a, tmp_path / "source.json")  # a valid scene file
    assert load_scene(tmp_path / "source.json") == a


@pytest.mark.parametrize(
    ("strength", "seed"), [(-0.1, 0), (2.5, 0), (True, 0), (1.0, -1), (1.0, 1.5)]
)
def test_bad_shifts_are_refused(strength, seed):
    with pytest.raises(ValueError, match="DomainShift"):
        DomainShift(strength, seed)


def test_a_systematic_shift_turns_every_apartment_one_way(scene):
    """The diverse shift draws the hue direction per apartment; the systematic one takes its
    seed's direction everywhere and keeps every other draw (textures, stretches, variants)."""
    scenes = [generate_apartment(500_000 + k) for k in range(6)]

    def direction(shift: DomainShift, apartment) -> float:
        moved = shift.apply(apartment)
        before = np.array([colorsys.rgb_to_hls(*w.appearance.color)[0] for w in apartment.walls])
        after = np.array([colorsys.rgb_to_hls(*w.appearance.color)[0] for w in moved.walls])
        return float(np.sign(np.median((after - before + 0.5) % 1.0 - 0.5)))

    diverse, systematic = DomainShift(1.0, seed=3), DomainShift(1.0, seed=3, systematic=True)
    assert len({direction(diverse, s) for s in scenes}) == 2
    assert len({direction(systematic, s) for s in scenes}) == 1
    a, b = diverse.apply(scene), systematic.apply(scene)
    assert [o.size for o in a.objects] == [o.size for o in b.objects]
    assert [o.appearance.texture for o in a.objects] == [o.appearance.texture for o in b.objects]
    assert diverse.camera is None and systematic.camera in ((1.0, -1.0), (-1.0, 1.0))
    with pytest.raises(ValueError, match="systematic"):
        DomainShift(1.0, systematic=1)
