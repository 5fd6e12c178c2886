"""Stand-in perception: the ``noisy`` model's coherent errors with a learned network's confidence.

A stand-in is fitted to a published table (``objnav-fit perception``) so that the suite's
shortest-path table reproduces the paper's for one network; the RL table then tests it. Its
errors are the ``noisy`` model's (:class:`~objnav_env.perception.noisy.NoisyPerception`:
whole or half instances confused with look-alikes, per frame or all episode, misses that grow
with distance, bleeding edges, spurious discs), so they stay coherent objects. It adds two
things. First, the persistent false positives a network's averaged map holds: furniture taken
for the episode's goal all episode (``goal_lookalikes`` of the instances that look like the
goal, ``goal_others`` of the rest), shown in the ``goal_lookalike_views`` share of frames. The
``noisy`` model's ``systematic`` errors persist too, but symmetrically: each look-alike taken
for the goal costs as many goals taken for look-alikes, which a network's tables do not show
(EMSANet: 4.3 false detections and 0.08 missed ones per episode). So the model is told the goal
(:class:`~objnav_env.perception.base.GoalConditioned`); a model of the error *statistics* the
paper's tables condition on the goal may be, though a network is not. Second, the confidence a
segmentation network puts on its labels, calibrated by construction and then overconfident:

- each pixel's *calibrated* log-odds m of its label against the rest is drawn so that a
  pixel of log-odds m is right with probability sigmoid(m): wrong pixels draw m from
  N(mu, s^2), right ones from N(mu + s^2, s^2) (the exponential tilt that makes P(right | m) =
  sigmoid(m)), with mu = logit(a) - s^2 / 2 for the frame's pixel accuracy a. The standard
  normal draws come from a smooth per-frame field (a coarse Gaussian grid, bilinearly
  upsampled), so confidence varies over regions as a network's does. The spread s
  (``confidence_spread``) sets how well confidence tells errors apart (their mean log-odds lie
  s^2 below the hits'); the runner-up (a wrong label's: the true category; a right one's: its
  usual confusion) takes the share ``runner_up`` of the probability the label leaves and the
  rest is spread evenly, so the label keeps probability sigmoid(m) and stays the argmax;
- the logits it outputs are those log-odds times ``overconfidence``: a network trained with
  cross-entropy is overconfident, and a temperature fitted on its output undoes it. The fitted
  temperature is part of the model (``temperature``, fitted by NLL on its own outputs, as
  ``calibrate_perception`` fits a network's), so ``calibrated`` methods divide by it.

The label of each pixel is its corrupted label (no logit noise can flip it), so no argmax is
needed, and the noise is a (6, 8) grid per frame: a frame costs a few milliseconds.

Shipped fits (``perception/weights/standin_<network>.json``, with a card ``.md``) register as
``standin_emsanet`` and ``standin_segformer``; ``standin`` is the family itself, whose
``perception_params`` are the :class:`StandinConfig` fields.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from objnav_env.core.categories import FURNITURE_CATEGORIES, STRUCTURE_CATEGORIES, category_index
from objnav_env.core.frame import Frame
from objnav_env.core.validation import check_number
from objnav_env.perception.base import PERCEPTIONS, PerceptionOutput
from objnav_env.perception.noisy import LOOKALIKES, NUM_CLASSES, NoiseConfig, NoisyPerception

#: Where the shipped fits live (beside the learned models' weights).
STANDIN_DIR = Path(__file__).parent / "weights"

#: The published networks a stand-in is fitted for (keys of the paper's results.json).
NETWORKS = ("emsanet", "segformer")

#: Coarse grid (rows, columns) of the per-frame confidence noise field.
NOISE_GRID = (6, 8)

_STRUCTURE_SWAP = np.arange(NUM_CLASSES, dtype=np.int64)
for _true, _said in (("wall", "floor"), ("floor", "wall"), ("door_frame", "wall")):
    _STRUCTURE_SWAP[category_index(_true)] = category_index(_said)
#: Each category's usual confusion (its first look-alike; structure as swapped; void: none).
_RUNNER_UP = np.where(_STRUCTURE_SWAP != np.arange(NUM_CLASSES), _STRUCTURE_SWAP, -1)
for _name, _alikes in LOOKALIKES.items():
    _RUNNER_UP[category_index(_name)] = category_index(_alikes[0])
#: [category, goal]: whether ``category``'s look-alikes include ``goal``.
_LOOKS_LIKE = np.zeros((NUM_CLASSES, NUM_CLASSES), dtype=bool)
for _name, _alikes in LOOKALIKES.items():
    _LOOKS_LIKE[category_index(_name), [category_index(alike) for alike in _alikes]] = True
_IS_FURNITURE = np.isin(np.arange(NUM_CLASSES), [category_index(c) for c in FURNITURE_CATEGORIES])
_IS_STRUCTURE = np.isin(np.arange(NUM_CLASSES), [category_index(c) for c in STRUCTURE_CATEGORIES])


def norm_quantile(probability: float) -> float:
    """The standard normal quantile of ``probability`` in (0, 1)."""
    from scipy.special import ndtri

    return float(ndtri(probability))


@lru_cache(maxsize=8)
def _field_std(height: int, width: int) -> np.ndarray:
    """(height, width) standard deviation of :func:`smooth_field` per pixel."""
    rows = np.square(_upsampling(height, NOISE_GRID[0])).sum(axis=1)
    cols = np.square(_upsampling(width, NOISE_GRID[1])).sum(axis=1)
    return np.sqrt(np.outer(rows, cols)).astype(np.float32)


def searched(default: float, low: float, high: float, log: bool = False) -> Any:
    """A :class:`StandinConfig` field with its fit search range ``[low, high]`` (in
    ``metadata["search"]``; ``log``: searched on a log scale)."""
    return field(default=default, metadata={"search": (float(low), float(high), bool(log))})


@dataclass(frozen=True)
class StandinConfig:
    """The stand-in's parameters: the error process and the confidence on it.

    Error fields are :class:`~objnav_env.perception.noisy.NoiseConfig`'s (see it for their
    meaning); the confidence fields are this model's. Every field with a search range is fitted
    by ``objnav-fit perception`` (:func:`search_space`).

    Attributes:
        confusion: per-frame probability that an instance (whole or half) is a look-alike.
        systematic: share of instances mistaken for a look-alike all episode.
        false_positive_blobs: spurious target discs per frame (Poisson mean).
        blob_radius_max: largest disc radius, pixels at 160 px width (smallest: 3).
        miss_distance: instances nearer than this are never missed, metres.
        miss_rate_far: miss probability at ``max_depth`` (linear ramp from ``miss_distance``).
        max_depth: the camera's max depth, metres.
        boundary_px: half-width of the band of bleeding edge labels, pixels.
        region_errors: share of structure pixels (wall, floor, door frame) labelled as another
            structure category, in smooth regions (where a second noise field is highest):
            the bulk of a network's pixel errors, which no target row sees but its calibration
            does. In [0, 1).
        confidence_spread: s, the standard deviation of the calibrated log-odds within right
            and within wrong pixels (the module docstring), > 0.
        goal_lookalikes: share of the instances that look like the episode's goal (whose
            look-alikes include it) which are taken for the goal all episode: the persistent
            false positives a network's averaged map holds, drawn without the symmetric
            ``systematic`` errors' cost of goals taken for look-alikes. In [0, 1].
        goal_others: the same share for the other furniture instances (not of the goal's
            category), whatever they look like. In [0, 1].
        goal_lookalike_views: share of the frames in which such an instance shows as the
            goal (the rest of the frames: as the other errors leave it). In (0, 1].
        runner_up: share of the probability a label leaves that goes to its runner-up (a
            wrong label's: the true category; a right one's: its usual confusion), in [0, 0.9]
            (less where the label would not stay the argmax).
        overconfidence: factor on every output logit (> 0; > 1 is overconfident).
        temperature: the temperature fitted by NLL on this model's outputs (what calibrated
            methods divide the logits by); ``objnav-fit perception`` measures and stores it.
    """

    confusion: float = searched(0.15, 0.0, 0.6)
    systematic: float = searched(0.05, 0.0, 0.5)
    false_positive_blobs: float = searched(0.3, 0.0, 3.0)
    blob_radius_max: float = searched(10.0, 3.0, 20.0)
    miss_distance: float = searched(3.0, 0.5, 4.5)
    miss_rate_far: float = searched(0.5, 0.0, 1.0)
    max_depth: float = 5.0
    boundary_px: int = 1
    region_errors: float = searched(0.1, 0.0, 0.5)
    goal_lookalikes: float = searched(0.0, 0.0, 1.0)
    goal_others: float = searched(0.0, 0.0, 0.5)
    goal_lookalike_views: float = searched(1.0, 0.2, 1.0)
    confidence_spread: float = searched(1.0, 0.2, 3.0)
    runner_up: float = searched(0.7, 0.3, 0.9)
    overconfidence: float = searched(3.0, 1.0, 6.0)
    temperature: float = 1.0

    def __post_init__(self) -> None:
        check_number("StandinConfig.region_errors", self.region_errors, 0.0, 0.999)
        check_number("StandinConfig.goal_lookalikes", self.goal_lookalikes, 0.0, 1.0)
        check_number("StandinConfig.goal_others", self.goal_others, 0.0, 1.0)
        check_number("StandinConfig.goal_lookalike_views", self.goal_lookalike_views, 1e-3, 1.0)
        check_number("StandinConfig.blob_radius_max", self.blob_radius_max, 3.0, 1e4)
        check_number("StandinConfig.confidence_spread", self.confidence_spread, 1e-3, 1e2)
        check_number("StandinConfig.runner_up", self.runner_up, 0.0, 0.9)
        check_number("StandinConfig.overconfidence", self.overconfidence, 1e-3, 1e3)
        check_number("StandinConfig.temperature", self.temperature, 1e-3, 1e3)
        self.errors()  # the error fields are validated where they are defined

    def errors(self) -> NoiseConfig:
        """The error process as the ``noisy`` model's config (its logit fields unused)."""
        return NoiseConfig(
            confusion=self.confusion,
            systematic=self.systematic,
            false_positive_blobs=self.false_positive_blobs,
            blob_radius_px=(3.0, self.blob_radius_max),
            miss_distance=self.miss_distance,
            miss_rate_far=self.miss_rate_far,
            max_depth=self.max_depth,
            boundary_px=self.boundary_px,
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def search_space() -> dict[str, tuple[float, float, bool]]:
    """``{field: (low, high, log)}``: what the fit searches."""
    return {f.name: f.metadata["search"] for f in fields(StandinConfig) if "search" in f.metadata}


@lru_cache(maxsize=8)
def _upsampling(size: int, coarse: int) -> np.ndarray:
    """(size, coarse) float32 bilinear interpolation weights, cell centres aligned."""
    position = (np.arange(size) + 0.5) * coarse / size - 0.5
    low = np.clip(np.floor(position).astype(np.int64), 0, coarse - 1)
    high = np.minimum(low + 1, coarse - 1)
    weight = np.clip(position - low, 0.0, 1.0)
    matrix = np.zeros((size, coarse), dtype=np.float32)
    matrix[np.arange(size), low] += 1.0 - weight
    matrix[np.arange(size), high] += weight
    return matrix


def smooth_field(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """(height, width) float32: a standard-normal :data:`NOISE_GRID` grid, bilinearly upsampled."""
    coarse = rng.standard_normal(NOISE_GRID, dtype=np.float32)
    return _upsampling(height, NOISE_GRID[0]) @ coarse @ _upsampling(width, NOISE_GRID[1]).T


@PERCEPTIONS.register("standin")
class StandinPerception(NoisyPerception):
    """The ``noisy`` model's coherent errors with a network's (over)confidence on them.

    Outputs logits over every env category (``class_to_category`` is the identity). It is
    :class:`~objnav_env.perception.base.GoalConditioned`: with ``goal_lookalikes`` > 0 the map
    pipeline tells it the episode's goal, and look-alikes of the goal are taken for it.

    Args:
        config: the parameters (a shipped fit's, or your own).
        name: the fit it is (for messages and records; ``standin`` for the family).
    """

    params_type = StandinConfig

    def __init__(self, config: StandinConfig = StandinConfig(), name: str = "standin") -> None:
        if not isinstance(config, StandinConfig):
            raise ValueError(f"config must be a StandinConfig, got {type(config).__name__}")
        super().__init__(config.errors())
        self.standin = config
        self.name = name
        self._goal = -1
        self._goal_rng: np.random.Generator | None = None
        self._taken_for_goal: dict[int, bool] = {}  # instance id -> taken for the goal

    def reset(self, rng: np.random.Generator) -> None:
        """As the ``noisy`` model's; with ``goal_lookalikes`` > 0, one more draw seeds the
        episode's generator that decides which look-alikes of the goal are taken for it. The
        goal is forgotten until :meth:`set_goal`."""
        super().reset(rng)
        self._goal = -1
        self._taken_for_goal = {}
        self._goal_rng = (
            np.random.default_rng(int(rng.integers(2**63)))
            if self.standin.goal_lookalikes > 0 or self.standin.goal_others > 0
            else None
        )

    def set_goal(self, category: int) -> None:
        """The episode's goal category (an env category index; the map pipeline calls it)."""
        if not 0 <= int(category) < NUM_CLASSES:
            raise ValueError(f"goal category must be in 0..{NUM_CLASSES - 1}, got {category}")
        self._goal = int(category)

    def fitted_temperature(self) -> float:
        """The temperature fitted on this model's outputs (``StandinConfig.temperature``)."""
        return self.standin.temperature

    def __call__(self, frame: Frame) -> PerceptionOutput:
        """Semantics of one frame: labels (H, W) uint8, logits (C, H, W) float32."""
        labels, semantic, depth, rng = self._corrupted(frame)
        self._confuse_regions(labels, semantic, rng)
        return PerceptionOutput(
            labels=labels.astype(np.uint8),
            logits=self._confident_logits(labels, semantic, depth, rng),
            class_to_category=self._class_to_category.copy(),
        )

    def _persistent_labels(
        self, ids: np.ndarray, category: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray | None:
        """The ``systematic`` errors, and over them the goal's look-alikes taken for the goal
        (each decided when first seen, in id order; shown in the ``goal_lookalike_views``
        share of frames)."""
        mistaken = super()._persistent_labels(ids, category, rng)
        if self._goal_rng is None or self._goal < 0:
            return mistaken
        for ident, kind in zip(ids.tolist(), category.tolist()):
            if ident not in self._taken_for_goal:
                share = (
                    self.standin.goal_lookalikes
                    if _LOOKS_LIKE[kind, self._goal]
                    else self.standin.goal_others
                )
                self._taken_for_goal[ident] = bool(
                    self._goal_rng.random() < share
                    and ident != 0
                    and _IS_FURNITURE[kind]
                    and kind != self._goal
                )
        taken = np.array([self._taken_for_goal[i] for i in ids.tolist()], dtype=bool)
        taken &= rng.random(len(ids)) < self.standin.goal_lookalike_views
        if not taken.any():
            return mistaken
        if mistaken is None:
            mistaken = np.full(len(ids), -1, dtype=np.int64)
        mistaken[taken] = self._goal
        return mistaken

    def _confuse_regions(
        self, labels: np.ndarray, semantic: np.ndarray, rng: np.random.Generator
    ) -> None:
        """Relabel the ``region_errors`` share of structure pixels where a smooth field is
        highest (wall as floor, floor as wall, door frame as wall), in place."""
        share = self.standin.region_errors
        if share <= 0:
            return
        height, width = labels.shape
        noise = smooth_field(rng, height, width)
        # the field's per-pixel marginal is normal with the variance of its interpolation
        threshold = norm_quantile(1.0 - share) * _field_std(height, width)
        pixels = (noise > threshold) & (labels == semantic) & _IS_STRUCTURE[semantic]
        labels[pixels] = _STRUCTURE_SWAP[semantic[pixels]]

    def _confident_logits(
        self, labels: np.ndarray, semantic: np.ndarray, depth: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """(C, H, W) float32: ``overconfidence`` times the calibrated log-odds (module docstring)."""
        config = self.standin
        height, width = labels.shape
        wrong = labels != semantic
        valid = depth > 0
        accuracy = float(np.clip(1.0 - wrong[valid].mean() if valid.any() else 1.0, 0.01, 0.99))
        spread = np.float32(config.confidence_spread)
        mean = np.float32(np.log(accuracy / (1.0 - accuracy)) - config.confidence_spread**2 / 2)
        normal = smooth_field(rng, height, width) / _field_std(height, width)
        log_odds = mean + spread * normal + np.where(wrong, np.float32(0), spread * spread)
        # A right label's log-odds m against C - 1 others at 0 is a logit of m + log(C - 1),
        # floored just above 0 so that the label stays the argmax.
        log_odds = np.maximum(log_odds, np.float32(1e-3 - np.log(NUM_CLASSES - 1))).ravel()
        top = log_odds + np.float32(np.log(NUM_CLASSES - 1))
        scale = np.float32(config.overconfidence)
        logits = np.zeros((NUM_CLASSES, height * width), dtype=np.float32)
        pixels = np.arange(height * width)
        # A wrong label's runner-up is the true category, a right one's its usual confusion.
        wrong_pixels = np.flatnonzero(wrong.ravel())
        _add_runner_up(logits, top, log_odds, wrong_pixels, semantic.ravel()[wrong_pixels], config)
        right_pixels = np.flatnonzero(~wrong.ravel() & (_RUNNER_UP[labels.ravel()] >= 0))
        runner_ups = _RUNNER_UP[labels.ravel()[right_pixels]]
        _add_runner_up(logits, top, log_odds, right_pixels, runner_ups, config)
        logits[labels.ravel(), pixels] = top * scale
        return logits.reshape(NUM_CLASSES, height, width)


def _add_runner_up(
    logits: np.ndarray,
    top: np.ndarray,
    log_odds: np.ndarray,
    pixels: np.ndarray,
    runner_ups: np.ndarray,
    config: StandinConfig,
) -> None:
    """Give ``pixels`` (flat indices) their runner-up class, in place: it takes the share q of
    the mass 1 - sigmoid(m) their label leaves, the C - 2 others the rest evenly, so logits
    log(q (C - 2) / (1 - q)) and (``top``) m + log((C - 2) / (1 - q)) keep p(label) =
    sigmoid(m); q < e^m keeps the label the argmax."""
    if not pixels.size:
        return
    m = log_odds[pixels]
    share = np.minimum(np.float32(config.runner_up), np.float32(0.9) * np.exp(m))
    rest = np.float32(NUM_CLASSES - 2) / (np.float32(1.0) - share)
    top[pixels] = np.maximum(m + np.log(rest), np.float32(1e-3))
    runner_up = np.log(np.maximum(share * rest, np.float32(1e-30)))
    logits[runner_ups, pixels] = np.minimum(runner_up, top[pixels] - np.float32(1e-3)) * np.float32(
        config.overconfidence
    )


def fit_path(network: str, folder: Path = STANDIN_DIR) -> Path:
    """The shipped fit record of the stand-in for ``network``."""
    return folder / f"standin_{network}.json"


def load_fit(network: str, folder: Path = STANDIN_DIR) -> StandinConfig:
    """The fitted parameters of the stand-in for ``network``.

    Raises:
        FileNotFoundError / ValueError: the record is missing or corrupt (naming the command
            that writes it).
    """
    path = fit_path(network, folder)
    fix = f"fit it with `objnav-fit perception --network {network} --update-shipped`"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no fitted stand-in for {network!r}; {fix}")
    try:
        record = json.loads(path.read_text())
        return StandinConfig(**record["params"])
    except (ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path}: corrupt stand-in fit ({error}); {fix}") from None


def _fitted(network: str):
    def build() -> StandinPerception:
        return StandinPerception(load_fit(network), name=f"standin_{network}")

    build.__doc__ = (
        f"The stand-in fitted to the paper's {network} shortest-path table "
        f"(perception/weights/standin_{network}.md; the family itself is ``standin``)."
    )
    build.provides_probabilities = True
    return build


for _network in NETWORKS:
    PERCEPTIONS.register(f"standin_{_network}")(_fitted(_network))
