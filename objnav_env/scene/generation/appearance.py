"""Randomised appearance for generated scenes: colours, textures and lighting.

Colours come from a few *overlapping* palettes (woods, neutrals, pastels,
saturated) that every category, floor and wall may draw from, with only a mild
per-category bias, so that colour alone does not reveal an object's class.
"""

from __future__ import annotations

import numpy as np

from objnav_env.scene.spec import TEXTURES, Appearance, Lighting

RGB = tuple[float, float, float]

PALETTES: dict[str, tuple[RGB, ...]] = {
    "woods": (
        (0.55, 0.38, 0.22),
        (0.70, 0.52, 0.33),
        (0.40, 0.27, 0.16),
        (0.82, 0.66, 0.46),
        (0.60, 0.45, 0.30),
        (0.30, 0.20, 0.13),
        (0.75, 0.60, 0.45),
    ),
    "neutrals": (
        (0.95, 0.95, 0.93),
        (0.85, 0.84, 0.80),
        (0.62, 0.62, 0.62),
        (0.36, 0.36, 0.38),
        (0.16, 0.16, 0.17),
        (0.78, 0.72, 0.62),
        (0.55, 0.52, 0.47),
    ),
    "pastels": (
        (0.75, 0.85, 0.95),
        (0.95, 0.80, 0.80),
        (0.80, 0.92, 0.80),
        (0.95, 0.92, 0.75),
        (0.85, 0.80, 0.95),
        (0.80, 0.93, 0.93),
        (0.93, 0.85, 0.75),
    ),
    "saturated": (
        (0.80, 0.15, 0.15),
        (0.15, 0.35, 0.75),
        (0.15, 0.60, 0.30),
        (0.90, 0.60, 0.10),
        (0.55, 0.20, 0.60),
        (0.10, 0.55, 0.60),
        (0.85, 0.35, 0.50),
        (0.35, 0.50, 0.15),
    ),
}
PALETTE_NAMES: tuple[str, ...] = tuple(PALETTES)

#: Mild palette preference per category (weights over PALETTE_NAMES); default uniform.
CATEGORY_PALETTE_BIAS: dict[str, tuple[float, float, float, float]] = {
    "toilet": (0.6, 1.6, 1.0, 0.8),
    "sink": (0.7, 1.5, 1.0, 0.8),
    "bathtub": (0.6, 1.6, 1.0, 0.8),
    "plant": (0.8, 0.8, 1.1, 1.3),
    "tv_monitor": (0.8, 1.5, 0.9, 0.8),
    "bed": (1.1, 1.2, 1.0, 0.8),
    "table": (1.4, 1.0, 0.8, 0.8),
    "desk": (1.4, 1.0, 0.8, 0.8),
    "door_frame": (1.5, 1.5, 0.6, 0.4),
}

#: Texture weights (same for every object category so textures carry no class cue).
OBJECT_TEXTURES: dict[str, float] = {
    "plain": 0.3,
    "noise": 0.2,
    "wood": 0.15,
    "stripes": 0.08,
    "checker": 0.07,
    "speckle": 0.14,
    "tiles": 0.06,
}
FLOOR_TEXTURES: dict[str, float] = {
    "wood": 0.3,
    "tiles": 0.25,
    "noise": 0.15,
    "plain": 0.1,
    "checker": 0.08,
    "speckle": 0.12,
}
WALL_TEXTURES: dict[str, float] = {
    "plain": 0.45,
    "noise": 0.2,
    "speckle": 0.15,
    "stripes": 0.12,
    "tiles": 0.08,
}
FLOOR_PALETTES = (0.4, 0.35, 0.15, 0.1)
WALL_PALETTES = (0.08, 0.5, 0.32, 0.1)

assert set(OBJECT_TEXTURES) | set(FLOOR_TEXTURES) | set(WALL_TEXTURES) <= set(TEXTURES)


def _choice(rng: np.random.Generator, table: dict[str, float]) -> str:
    names = list(table)
    w = np.asarray([table[n] for n in names], dtype=float)
    return names[int(rng.choice(len(names), p=w / w.sum()))]


def sample_color(rng: np.random.Generator, palette_weights: tuple[float, ...] | None = None) -> RGB:
    """A jittered colour from one of the palettes (RGB in [0, 1], 3-decimal rounded)."""
    w = (
        np.ones(len(PALETTE_NAMES))
        if palette_weights is None
        else np.asarray(palette_weights, dtype=float)
    )
    palette = PALETTES[PALETTE_NAMES[int(rng.choice(len(w), p=w / w.sum()))]]
    base = np.asarray(palette[int(rng.integers(len(palette)))])
    color = base * rng.uniform(0.85, 1.15) + rng.normal(0.0, 0.03, 3)
    return tuple(round(float(c), 3) for c in np.clip(color, 0.03, 1.0))  # type: ignore[return-value]


def _appearance(
    rng: np.random.Generator,
    palette_weights: tuple[float, ...] | None,
    textures: dict[str, float],
    scale: tuple[float, float],
) -> Appearance:
    return Appearance(
        color=sample_color(rng, palette_weights),
        texture=_choice(rng, textures),
        texture_seed=int(rng.integers(0, 2**31 - 1)),
        texture_scale=round(float(np.exp(rng.uniform(np.log(scale[0]), np.log(scale[1])))), 3),
    )


def object_appearance(category: str, rng: np.random.Generator) -> Appearance:
    """Per-instance appearance of a furniture (or door-frame) object."""
    return _appearance(rng, CATEGORY_PALETTE_BIAS.get(category), OBJECT_TEXTURES, (0.08, 1.0))


def floor_appearance(rng: np.random.Generator) -> Appearance:
    """Appearance of one room's floor."""
    return _appearance(rng, FLOOR_PALETTES, FLOOR_TEXTURES, (0.2, 1.5))


def wall_appearance(rng: np.random.Generator) -> Appearance:
    """Appearance of one wall segment."""
    return _appearance(rng, WALL_PALETTES, WALL_TEXTURES, (0.2, 2.0))


def sample_lighting(rng: np.random.Generator) -> Lighting:
    """Random scene light: direction above the horizon, coefficients, warm/cool tint."""
    az = rng.uniform(0.0, 2.0 * np.pi)
    el = rng.uniform(np.deg2rad(35.0), np.deg2rad(85.0))
    direction = (np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el))
    t = rng.uniform(-1.0, 1.0)
    tint = np.array((1.0, 0.93, 0.82)) if t > 0 else np.array((0.86, 0.93, 1.0))
    color = 1.0 + abs(t) * (tint - 1.0)
    return Lighting(
        direction=tuple(round(float(v), 4) for v in direction),  # type: ignore[arg-type]
        color=tuple(round(float(c), 3) for c in color),  # type: ignore[arg-type]
        ambient=round(float(rng.uniform(0.4, 0.8)), 3),
        diffuse=round(float(rng.uniform(0.2, 0.5)), 3),
        specular=round(float(rng.uniform(0.0, 0.2)), 3),
    )
