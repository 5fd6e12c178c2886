"""Procedural textures: small seeded RGB images, tinted by the surface colour.

The images are greyscale-ish patterns around mid grey; the renderer multiplies
them with the surface colour, so colour and pattern vary independently.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

TEXTURE_SIZE = 64
#: Distinct pattern seeds per texture name; scene seeds are folded into this pool
#: so a renderer never holds more than a few dozen textures.
SEEDS_PER_TEXTURE = 4


def _noise(rng: np.random.Generator, n: int) -> np.ndarray:
    coarse = rng.random((8, 8)).astype(np.float32)
    return 0.75 + 0.25 * cv2.resize(coarse, (n, n), interpolation=cv2.INTER_CUBIC)


def _stripes(rng: np.random.Generator, n: int) -> np.ndarray:
    period = rng.integers(4, 16)
    x = np.arange(n)
    row = 0.8 + 0.2 * ((x // period) % 2)
    return np.tile(row, (n, 1)).astype(np.float32)


def _checker(rng: np.random.Generator, n: int) -> np.ndarray:
    period = int(rng.choice([8, 16, 32]))
    y, x = np.mgrid[:n, :n]
    return (0.75 + 0.25 * (((x // period) + (y // period)) % 2)).astype(np.float32)


def _wood(rng: np.random.Generator, n: int) -> np.ndarray:
    y, x = np.mgrid[:n, :n].astype(np.float32)
    freq = rng.uniform(0.3, 0.8)
    warp = 3.0 * np.sin(y / n * 2 * np.pi * rng.integers(1, 3))
    return (0.8 + 0.2 * np.sin((x + warp) * freq) ** 2).astype(np.float32)


def _speckle(rng: np.random.Generator, n: int) -> np.ndarray:
    return (0.85 + 0.15 * (rng.random((n, n)) > 0.8)).astype(np.float32)


def _tiles(rng: np.random.Generator, n: int) -> np.ndarray:
    period = int(rng.choice([16, 32]))
    y, x = np.mgrid[:n, :n]
    grout = ((x % period) < 2) | ((y % period) < 2)
    return np.where(grout, 0.6, 1.0).astype(np.float32)


PATTERNS: dict[str, Callable[[np.random.Generator, int], np.ndarray]] = {
    "plain": lambda rng, n: np.ones((n, n), np.float32),
    "noise": _noise,
    "stripes": _stripes,
    "checker": _checker,
    "wood": _wood,
    "speckle": _speckle,
    "tiles": _tiles,
}


def texture_image(name: str, seed: int) -> np.ndarray:
    """A (64, 64, 3) uint8 texture for pattern ``name`` and ``seed``.

    Raises:
        ValueError: for an unknown pattern name.
    """
    try:
        pattern = PATTERNS[name]
    except KeyError:
        raise ValueError(f"unknown texture {name!r}; known: {', '.join(PATTERNS)}") from None
    rng = np.random.default_rng([seed % SEEDS_PER_TEXTURE, len(name)])
    grey = np.clip(pattern(rng, TEXTURE_SIZE), 0.0, 1.0)
    return np.repeat((grey * 255).astype(np.uint8)[:, :, None], 3, axis=2)


def texture_file(name: str, seed: int, folder: Path) -> Path:
    """Write the texture PNG into ``folder`` (once) and return its path."""
    path = folder / f"{name}_{seed % SEEDS_PER_TEXTURE}.png"
    if not path.exists():
        cv2.imwrite(str(path), texture_image(name, seed))
    return path
