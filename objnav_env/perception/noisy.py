"""Noisy perception: ground truth corrupted the way a learned segmenter errs.

Errors are coherent, as a real model's are, so the map sees them as false or missed
objects rather than salt-and-pepper speckle:

- *misses*: a whole instance is labelled as its surrounding structure (floor, wall,
  door frame or void), with a probability that grows with its median depth;
- *confusion*: a whole instance, or the part of it on one side of a random line
  through its centroid, is relabelled as a look-alike category (:data:`LOOKALIKES`);
- *boundaries*: pixels within ``boundary_px`` of an instance edge take the label of a
  random neighbour (labels bleed across edges);
- *false positives*: random discs of a random target category on valid-depth pixels.

Logits are overconfident: the (possibly wrong) label gets log-odds ``logit_scale``
against the rest whether it is right or not (errors only slightly less confident, by
``error_hint``), so a temperature fitted on its output is above 1.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy import ndimage

from objnav_env.core.categories import (
    CATEGORIES,
    STRUCTURE_CATEGORIES,
    TARGET_CATEGORIES,
    VOID,
    category_index,
)
from objnav_env.core.frame import Frame
from objnav_env.core.validation import check_int, check_number
from objnav_env.perception.base import PERCEPTIONS, PerceptionOutput

#: Categories a segmenter mistakes each furniture category for (targets ↔ distractors).
LOOKALIKES: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "chair": ("sofa", "table"),
        "sofa": ("bed", "chair"),
        "bed": ("sofa",),
        "toilet": ("sink", "bathtub"),
        "tv_monitor": ("cabinet", "shelf", "desk"),
        "plant": ("lamp",),
        "table": ("chair", "desk"),
        "cabinet": ("tv_monitor", "shelf", "counter"),
        "shelf": ("cabinet", "tv_monitor"),
        "sink": ("toilet", "counter"),
        "bathtub": ("toilet", "sink"),
        "counter": ("cabinet", "table"),
        "desk": ("table", "chair"),
        "lamp": ("plant",),
    }
)

#: Image width (pixels) at which ``blob_radius_px`` is given; radii scale with width.
REFERENCE_WIDTH = 160

NUM_CLASSES = len(CATEGORIES)
_CONTEXT = np.array([category_index(name) for name in (VOID, *STRUCTURE_CATEGORIES)])
_TARGETS = np.array([category_index(name) for name in TARGET_CATEGORIES])
_FLOOR = category_index("floor")


def _lookalike_table(lookalikes: Mapping[str, tuple[str, ...]]) -> tuple[np.ndarray, np.ndarray]:
    """(C, K) int64 look-alike category indices per category (-1 padded) and (C,) counts."""
    width = max(len(alikes) for alikes in lookalikes.values())
    table = np.full((NUM_CLASSES, width), -1, dtype=np.int64)
    counts = np.zeros(NUM_CLASSES, dtype=np.int64)
    for name, alikes in lookalikes.items():
        row = category_index(name)
        table[row, : len(alikes)] = [category_index(alike) for alike in alikes]
        counts[row] = len(alikes)
    return table, counts


_LOOKALIKE_TABLE, _LOOKALIKE_COUNTS = _lookalike_table(LOOKALIKES)


def _check_range(name: str, value: float, low: float, high: float) -> None:
    check_number(f"NoiseConfig.{name}", value, low, high)


@dataclass(frozen=True)
class NoiseConfig:
    """How ground truth is corrupted (every decision per frame, except ``systematic``'s).

    Attributes:
        confusion: probability that an instance (all of it, or the part on one side of a
            random line through its centroid, 50/50) is relabelled as a look-alike, in [0, 1].
        false_positive_blobs: expected number (Poisson mean) of spurious target-category
            discs per frame, >= 0.
        blob_radius_px: (min, max) disc radius, pixels at a 160-pixel-wide image; scaled
            by ``width / 160``.
        miss_distance: instances whose median depth is below this are never missed, metres.
        miss_rate_far: miss probability at ``max_depth``, linear ramp from ``miss_distance``,
            in [0, 1]. A missed instance takes the label of the nearest structure pixel.
        max_depth: depth at which the miss ramp ends (the camera's max depth), metres;
            instances without valid depth count as this far.
        boundary_px: half-width of the band around instance edges whose pixels take the
            label of a random neighbour within that distance, pixels (0 = off).
        logit_scale: noise-free log-odds of the (possibly wrong) label against all other
            classes together, > 0: its logit is L = logit_scale + log(C - 1) over the others'
            0, so p(label) = sigmoid(logit_scale) (0.9975 at 6) right or wrong.
        logit_noise: standard deviation of i.i.d. Gaussian noise on every logit, >= 0.
        error_hint: on pixels whose label is wrong, the true category's logit is
            ``error_hint * L``, in [0, 0.99] (0 = errors as confident as hits; larger values make
            errors less confident, so uncertainty tells errors apart).
        systematic: probability that an object instance is mistaken, for the whole episode, for
            one of its look-alikes: every frame that shows it labels all of it so (unless it is
            missed), as a learned model's systematic errors do (seg_rgbd: 74.6 % of its
            false-target frames recur on the same object). In [0, 1]; 0 (default) keeps every
            error per frame, as before the field existed, with the same draws.
    """

    confusion: float = 0.15
    false_positive_blobs: float = 0.3
    blob_radius_px: tuple[float, float] = (3.0, 10.0)
    miss_distance: float = 3.0
    miss_rate_far: float = 0.5
    max_depth: float = 5.0
    boundary_px: int = 1
    logit_scale: float = 6.0
    logit_noise: float = 1.0
    error_hint: float = 0.5
    systematic: float = 0.0

    def __post_init__(self) -> None:
        _check_range("confusion", self.confusion, 0.0, 1.0)
        _check_range("miss_rate_far", self.miss_rate_far, 0.0, 1.0)
        _check_range("false_positive_blobs", self.false_positive_blobs, 0.0, 1e3)
        _check_range("logit_noise", self.logit_noise, 0.0, 1e3)
        _check_range("error_hint", self.error_hint, 0.0, 0.99)
        _check_range("systematic", self.systematic, 0.0, 1.0)
        radii = np.asarray(self.blob_radius_px, dtype=object).ravel()
        if radii.size != 2:
            raise ValueError(
                f"NoiseConfig.blob_radius_px must be (min, max), got {self.blob_radius_px!r}"
            )
        _check_range("blob_radius_px[0]", radii[0], 1e-6, 1e4)
        _check_range("blob_radius_px[1]", radii[1], float(radii[0]), 1e4)
        object.__setattr__(self, "blob_radius_px", (float(radii[0]), float(radii[1])))
        check_number("NoiseConfig.max_depth", self.max_depth, 1e-6, 1e3, "m")
        check_number("NoiseConfig.miss_distance", self.miss_distance, 0.0, 1e3, "m")
        if not self.miss_distance < self.max_depth:
            raise ValueError(
                f"NoiseConfig needs 0 <= miss_distance < max_depth, got {self.miss_distance!r}, {self.max_depth!r}"
            )
        check_int("NoiseConfig.boundary_px", self.boundary_px, 0)
        check_number("NoiseConfig.logit_scale", self.logit_scale, 1e-6, 1e3)

    @classmethod
    def disabled(cls) -> NoiseConfig:
        """No corruption at all: labels equal ground truth (logits are scaled one-hots)."""
        return cls(
            confusion=0.0,
            false_positive_blobs=0.0,
            miss_rate_far=0.0,
            boundary_px=0,
            logit_noise=0.0,
        )


def _median_depth(
    inverse: np.ndarray, depth: np.ndarray, count: int, fallback: float
) -> np.ndarray:
    """(count,) lower median of the valid (> 0) depth of each compact instance index, metres."""
    valid = depth > 0
    index, values = inverse[valid], depth[valid]
    order = np.lexsort((values, index))
    index, values = index[order], values[order]
    sizes = np.bincount(index, minlength=count)
    starts = np.cumsum(sizes) - sizes
    median = np.full(count, fallback, dtype=np.float64)
    seen = sizes > 0
    median[seen] = values[starts[seen] + (sizes[seen] - 1) // 2]
    return median


@PERCEPTIONS.register("noisy")
class NoisyPerception:
    """Ground-truth semantics with coherent, seeded, distance-dependent errors.

    Outputs logits over all env :data:`~objnav_env.core.categories.CATEGORIES` (void included),
    so ``class_to_category`` is the identity.

    Args:
        config: the corruption knobs.
    """

    provides_probabilities = True

    deterministic = False

    #: The options ``perception_params`` sets (``gymnasium.make(..., perception_params={...})``).
    params_type = NoiseConfig

    def __init__(self, config: NoiseConfig = NoiseConfig()) -> None:
        if not isinstance(config, NoiseConfig):
            raise ValueError(f"config must be a NoiseConfig, got {type(config).__name__}")
        self.config = config
        self._rng: np.random.Generator | None = None
        self._class_to_category = np.arange(NUM_CLASSES, dtype=np.int64)
        self._mistaken: dict[int, int] = {}  # instance id -> its look-alike this episode, or -1
        self._episode_rng: np.random.Generator | None = None

    def reset(self, rng: np.random.Generator) -> None:
        """Keep ``rng`` (the env's ``np_random``); every later draw comes from it. With
        ``systematic`` errors, one draw seeds the episode's own generator that decides, per
        instance, whether it is mistaken all episode (the per-frame draws stay as they were)."""
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        self._rng = rng
        self._mistaken = {}
        self._episode_rng = (
            np.random.default_rng(int(rng.integers(2**63))) if self.config.systematic > 0 else None
        )

    def fitted_temperature(self) -> float:
        """1.0: the noisy model ships no calibration, so its calibrated and uncalibrated
        probabilities coincide (its overconfidence is part of what it models)."""
        return 1.0

    def __call__(self, frame: Frame) -> PerceptionOutput:
        """Corrupted semantics of one frame: labels (H, W) uint8, logits (C, H, W) float32."""
        labels, semantic, _, rng = self._corrupted(frame)
        logits = self._logits(labels, semantic, rng)
        return PerceptionOutput(
            labels=logits.argmax(axis=0).astype(np.uint8),
            logits=logits,
            class_to_category=self._class_to_category.copy(),
        )

    def _corrupted(
        self, frame: Frame
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.random.Generator]:
        """(corrupted labels (H, W) int64, true semantic, depth, the generator) of one frame:
        the instance errors, the bleeding edges and the spurious discs, in that order."""
        rng = self._rng
        if rng is None:
            raise RuntimeError(
                f"{type(self).__name__}.reset(rng) must be called before the first frame"
            )
        semantic, depth, instance = self._checked(frame)
        labels = self._corrupt_instances(semantic, depth, instance, rng)
        labels = self._bleed_boundaries(labels, instance, rng)
        self._add_blobs(labels, depth, rng)
        return labels, semantic, depth, rng

    @staticmethod
    def _checked(frame: Frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The frame's semantic (int64), depth and instance arrays, validated."""
        semantic = np.asarray(frame.semantic)
        depth = np.asarray(frame.depth)
        instance = np.asarray(frame.instance)
        if semantic.ndim != 2 or depth.shape != semantic.shape or instance.shape != semantic.shape:
            raise ValueError(
                f"frame semantic, depth and instance must share one (H, W) shape, got "
                f"{semantic.shape}, {depth.shape}, {instance.shape}"
            )
        if semantic.size and int(semantic.max()) >= NUM_CLASSES:
            raise ValueError(
                f"frame.semantic has category {int(semantic.max())}; known: 0..{NUM_CLASSES - 1}"
            )
        return semantic.astype(np.int64), depth, instance

    # ------------------------------------------------------------------ stages
    def _corrupt_instances(
        self,
        semantic: np.ndarray,
        depth: np.ndarray,
        instance: np.ndarray,
        rng: np.random.Generator,
    ) -> np.ndarray:
        """Per-instance misses and confusions, decided by lookup tables over instances."""
        config = self.config
        height, width = semantic.shape
        ids, first, inverse = np.unique(instance.ravel(), return_index=True, return_inverse=True)
        count = len(ids)
        category = semantic.ravel()[first]
        draws = rng.random((count, 5))  # miss, confuse, which look-alike, whole or part, angle
        median = _median_depth(inverse, depth.ravel(), count, config.max_depth)
        ramp = np.clip(
            (median - config.miss_distance) / (config.max_depth - config.miss_distance), 0.0, 1.0
        )
        is_object = ids != 0
        missed = is_object & (draws[:, 0] < config.miss_rate_far * ramp)
        options = _LOOKALIKE_COUNTS[category]
        confused = is_object & ~missed & (options > 0) & (draws[:, 1] < config.confusion)
        choice = np.minimum((draws[:, 2] * options).astype(np.int64), np.maximum(options - 1, 0))
        alike = _LOOKALIKE_TABLE[category, choice]
        labels = semantic.ravel().copy()
        if confused.any():
            v, u = np.divmod(np.arange(height * width), width)
            sizes = np.bincount(inverse, minlength=count)
            cu = np.bincount(inverse, weights=u, minlength=count) / sizes
            cv = np.bincount(inverse, weights=v, minlength=count) / sizes
            angle = 2.0 * np.pi * draws[:, 4]
            side = (u - cu[inverse]) * np.cos(angle)[inverse] + (v - cv[inverse]) * np.sin(angle)[
                inverse
            ] > 0
            pixels = confused[inverse] & ((draws[:, 3] < 0.5)[inverse] | side)
            labels[pixels] = alike[inverse[pixels]]
        mistaken = self._persistent_labels(ids, category, rng)
        if mistaken is not None:
            pixels = (mistaken >= 0)[inverse]
            labels[pixels] = mistaken[inverse[pixels]]
        pixels = missed[inverse]
        if pixels.any():
            labels[pixels] = self._context(semantic).ravel()[pixels]
        return labels.reshape(height, width)

    def _persistent_labels(
        self, ids: np.ndarray, category: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray | None:
        """(count,) the label each instance of the frame is mistaken for by an error that holds
        all episode, -1 for none (None: none is): the ``systematic`` errors. ``rng`` is the
        frame's generator, for subclasses whose episode-long errors show in some frames only."""
        return self._mistaken_as(ids, category) if self._episode_rng is not None else None

    def _mistaken_as(self, ids: np.ndarray, category: np.ndarray) -> np.ndarray:
        """(count,) the look-alike each instance is mistaken for all episode, -1 for none;
        decided when an instance is first seen, in id order (so the same episode decides the
        same way however its frames come)."""
        rng = self._episode_rng
        assert rng is not None
        for ident, kind in zip(ids.tolist(), category.tolist()):
            if ident not in self._mistaken:
                options = int(_LOOKALIKE_COUNTS[kind])
                mistaken, which = rng.random(2)
                self._mistaken[ident] = (
                    int(_LOOKALIKE_TABLE[kind, min(int(which * options), options - 1)])
                    if ident != 0 and options > 0 and mistaken < self.config.systematic
                    else -1
                )
        return np.array([self._mistaken[i] for i in ids.tolist()], dtype=np.int64)

    @staticmethod
    def _context(semantic: np.ndarray) -> np.ndarray:
        """(H, W) label of the nearest structure/void pixel (floor if the frame has none)."""
        structure = np.isin(semantic, _CONTEXT)
        if not structure.any():
            return np.full_like(semantic, _FLOOR)
        nearest = ndimage.distance_transform_edt(
            ~structure, return_distances=False, return_indices=True
        )
        return semantic[nearest[0], nearest[1]]

    def _bleed_boundaries(
        self, labels: np.ndarray, instance: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Pixels within ``boundary_px`` of an instance edge copy a random neighbour's label."""
        band = self.config.boundary_px
        if band == 0:
            return labels
        size = 2 * band + 1
        edge = ndimage.maximum_filter(instance, size=size) != ndimage.minimum_filter(
            instance, size=size
        )
        rows, cols = np.nonzero(edge)
        offsets = rng.integers(-band, band + 1, size=(2, len(rows)))
        source_rows = np.clip(rows + offsets[0], 0, labels.shape[0] - 1)
        source_cols = np.clip(cols + offsets[1], 0, labels.shape[1] - 1)
        out = labels.copy()
        out[rows, cols] = labels[source_rows, source_cols]
        return out

    def _add_blobs(self, labels: np.ndarray, depth: np.ndarray, rng: np.random.Generator) -> None:
        """Paint Poisson-many target-category discs on valid-depth pixels, in place."""
        config = self.config
        blobs = int(rng.poisson(config.false_positive_blobs))
        valid = depth > 0
        candidates = np.flatnonzero(valid)
        if blobs == 0 or candidates.size == 0:
            return
        height, width = labels.shape
        centres = candidates[rng.integers(candidates.size, size=blobs)]
        radii = rng.uniform(*config.blob_radius_px, size=blobs) * (width / REFERENCE_WIDTH)
        categories = _TARGETS[rng.integers(len(_TARGETS), size=blobs)]
        for centre, radius, category in zip(centres, radii, categories):
            row, col = divmod(int(centre), width)
            reach = int(np.ceil(radius))
            r0, r1 = max(row - reach, 0), min(row + reach + 1, height)
            c0, c1 = max(col - reach, 0), min(col + reach + 1, width)
            rr, cc = np.ogrid[r0:r1, c0:c1]
            disc = ((rr - row) ** 2 + (cc - col) ** 2 <= radius**2) & valid[r0:r1, c0:c1]
            labels[r0:r1, c0:c1][disc] = category

    def _logits(
        self, labels: np.ndarray, semantic: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """(C, H, W) float32: noise, plus L = logit_scale + log(C - 1) at the label and
        ``error_hint * L`` at the true category where the label is wrong."""
        config = self.config
        height, width = labels.shape
        if config.logit_noise > 0:
            logits = rng.standard_normal((NUM_CLASSES, height, width), dtype=np.float32)
            logits *= np.float32(config.logit_noise)
        else:
            logits = np.zeros((NUM_CLASSES, height, width), dtype=np.float32)
        flat = logits.reshape(NUM_CLASSES, -1)
        pixels = np.arange(height * width)
        top = config.logit_scale + np.log(NUM_CLASSES - 1)  # log-odds logit_scale against the rest
        flat[labels.ravel(), pixels] += np.float32(top)
        wrong = np.flatnonzero(labels.ravel() != semantic.ravel())
        if config.error_hint > 0 and wrong.size:
            flat[semantic.ravel()[wrong], wrong] += np.float32(config.error_hint * top)
        return logits


@dataclass(frozen=True)
class NoiseRanges:
    """Per-episode ranges of the ``noisy_random`` model (domain randomisation of the errors):
    each episode draws every ranged field of :class:`NoiseConfig` uniformly in its (low,
    high); the other fields keep their defaults.

    Attributes:
        confusion: per-frame confusion probability.
        false_positive_blobs: spurious target discs per frame (Poisson mean).
        systematic: share of instances mistaken all episode (how persistent errors are).
        logit_scale: confidence of every label (2 ≈ p 0.88, under-confident; 8 ≈ 0.9997,
            over-confident).
        error_hint: how much less confident errors are than hits (0: as confident).
        logit_noise: logit noise standard deviation.
    """

    confusion: tuple[float, float] = (0.05, 0.35)
    false_positive_blobs: tuple[float, float] = (0.0, 1.0)
    systematic: tuple[float, float] = (0.0, 0.5)
    logit_scale: tuple[float, float] = (2.0, 8.0)
    error_hint: tuple[float, float] = (0.0, 0.8)
    logit_noise: tuple[float, float] = (0.5, 1.5)

    def __post_init__(self) -> None:
        for name, (low, high) in self.ranges().items():
            if not low <= high:
                raise ValueError(f"NoiseRanges.{name} needs low <= high, got ({low}, {high})")
            NoiseConfig(**{name: low}), NoiseConfig(**{name: high})  # both ends must be valid

    def ranges(self) -> dict[str, tuple[float, float]]:
        """``{field: (low, high)}``."""
        values = {}
        for name in self.__dataclass_fields__:
            pair = tuple(float(v) for v in getattr(self, name))
            if len(pair) != 2:
                raise ValueError(
                    f"NoiseRanges.{name} must be (low, high), got {getattr(self, name)!r}"
                )
            values[name] = pair
        return values

    def draw(self, rng: np.random.Generator) -> NoiseConfig:
        """One episode's :class:`NoiseConfig`."""
        return NoiseConfig(
            **{name: float(rng.uniform(low, high)) for name, (low, high) in self.ranges().items()}
        )


@PERCEPTIONS.register("noisy_random")
class RandomizedNoisyPerception(NoisyPerception):
    """The ``noisy`` model with its error parameters drawn per episode from
    :class:`NoiseRanges` (at :meth:`reset`, from the env's generator): false positives, how
    persistent and systematic errors are, over- or under-confidence. For training a policy that
    expects perception to lie without learning one network's quirks.

    Args:
        config: the ranges.

    Attributes:
        config: this episode's drawn :class:`NoiseConfig` (the defaults before the first reset).
    """

    params_type = NoiseRanges

    def __init__(self, config: NoiseRanges = NoiseRanges()) -> None:
        if not isinstance(config, NoiseRanges):
            raise ValueError(f"config must be NoiseRanges, got {type(config).__name__}")
        super().__init__()
        self.ranges = config

    def reset(self, rng: np.random.Generator) -> None:
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        self.config = self.ranges.draw(rng)
        super().reset(rng)
