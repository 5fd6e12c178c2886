"""A learned found decision: which target clusters of the map are worth raising found at.

The methods' found rules decide per *cell* (e.g. weighted averaging: the cell's
uncertainty below a threshold ξ). :class:`FoundModel` decides per *cluster* of target
evidence (connected accepted or candidate cells), from what the method's
:class:`~objnav_env.mapping.methods.base.Belief` says about the whole cluster: how big
it is, how much of it the rule accepts, and how uncertain it is. A small logistic
regression, fitted by ``python -m objnav_env.pipelines.train_found`` on training apartments
seen through the same perception model, with the label "the cluster lies on a target
instance" (the paper's #FP definition, GT boxes).

:class:`LearnedFoundPlanner` puts it in front of the verifying planner: clusters the model
accepts become the planner's accepted targets, the others its candidates (verified from
new view points, then given up), and the policy raises the found decision itself
(``found_decision="policy"``) once it is within the found radius of an accepted cluster.
:class:`WithLearnedFound` gives any other policy (a PPO checkpoint) the same decision.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import cv2
import gymnasium as gym
import numpy as np

from objnav_env.agents.base import Policy, unwrap
from objnav_env.mapping.frontier_planner import Plan, PlannerView, dilate
from objnav_env.mapping.methods.base import Belief
from objnav_env.mapping.verifying_planner import VerifyingPlanner
from objnav_env.task.robot import FoundAction

#: Shipped models, by name (``<name>.json``).
MODEL_DIR = Path(__file__).parent / "found"

#: The per-cluster features, in order.
FEATURES: tuple[str, ...] = (
    "log_cells",  # log(1 + target cells in the cluster)
    "accepted_fraction",  # share of its cells the found rule accepts
    "mean_uncertainty",  # mean map uncertainty over its cells (0 for methods without one)
    "min_uncertainty",
    "confident_fraction",  # share of its cells with uncertainty below 0.5
)


def target_clusters(
    belief: Belief, cell_size: float, merge_distance: float = 0.3
) -> tuple[int, np.ndarray]:
    """Connected clusters of target evidence (accepted or candidate cells).

    Args:
        belief: the method's belief.
        cell_size: map cell size, metres.
        merge_distance: evidence this close forms one cluster, metres.

    Returns:
        (count, labels): ``labels`` (H, W) int32, 0 off the evidence, 1..count-1 per cluster
        on the evidence cells (the merging gap cells stay 0).
    """
    evidence = belief.accepted | belief.candidate
    if not evidence.any():
        return 1, np.zeros(evidence.shape, dtype=np.int32)
    merged = dilate(evidence, round(merge_distance / cell_size))
    count, labels = cv2.connectedComponents(merged.view(np.uint8), connectivity=8)
    labels = labels.astype(np.int32)
    labels[~evidence] = 0
    return count, labels


def cluster_features(belief: Belief, count: int, labels: np.ndarray) -> np.ndarray:
    """(count - 1, len(FEATURES)) float64 features of clusters 1..count-1 (see :data:`FEATURES`)."""
    flat = labels.ravel()
    on = flat > 0
    index = flat[on]
    cells = np.bincount(index, minlength=count)[1:].astype(np.float64)
    safe = np.maximum(cells, 1.0)
    accepted = np.bincount(
        index, weights=belief.accepted.ravel()[on].astype(np.float64), minlength=count
    )[1:]
    if belief.uncertainty is None:
        mean_u = np.zeros_like(cells)
        min_u = np.zeros_like(cells)
        confident = np.ones_like(cells)
    else:
        u = belief.uncertainty.ravel()[on].astype(np.float64)
        mean_u = np.bincount(index, weights=u, minlength=count)[1:] / safe
        min_u = np.ones(count)
        np.minimum.at(min_u, index, u)
        min_u = min_u[1:]
        confident = (
            np.bincount(index, weights=(u < 0.5).astype(np.float64), minlength=count)[1:] / safe
        )
    return np.stack([np.log1p(cells), accepted / safe, mean_u, min_u, confident], axis=1)


@dataclass(frozen=True)
class FoundModel:
    """A logistic regression over standardised :data:`FEATURES`: P(the cluster is a target).

    Attributes:
        method: the aggregation method (key) whose belief it reads.
        perception: the perception model it was fitted with.
        tuning: the parameter profile of the method.
        mean, scale: feature standardisation.
        weights: one per feature; bias: the intercept.
        threshold: clusters with a probability at or above it are accepted.
        fitted_on: what it was fitted on (episodes, rows), for the record.
    """

    method: str
    perception: str
    tuning: str
    mean: tuple[float, ...]
    scale: tuple[float, ...]
    weights: tuple[float, ...]
    bias: float
    threshold: float = 0.5
    fitted_on: dict | None = None

    def __post_init__(self) -> None:
        for name in ("mean", "scale", "weights"):
            if len(getattr(self, name)) != len(FEATURES):
                raise ValueError(
                    f"FoundModel.{name} needs {len(FEATURES)} values ({', '.join(FEATURES)}), got {len(getattr(self, name))}"
                )
        if not 0.0 < self.threshold < 1.0:
            raise ValueError(f"FoundModel.threshold must be in (0, 1), got {self.threshold!r}")

    def probabilities(self, features: np.ndarray) -> np.ndarray:
        """(N,) P(target) of (N, len(FEATURES)) cluster features."""
        z = (features - np.asarray(self.mean)) / np.asarray(self.scale)
        return 1.0 / (1.0 + np.exp(-(z @ np.asarray(self.weights) + self.bias)))

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(asdict(self) | {"features": list(FEATURES)}, indent=2) + "\n")

    @classmethod
    def load(cls, name_or_path: str | Path) -> FoundModel:
        """A shipped model by name (``agents/found/<name>.json``) or a JSON path."""
        path = found_model_path(name_or_path)
        if not path.exists():
            shipped = sorted(p.stem for p in MODEL_DIR.glob("*.json"))
            raise ValueError(
                f"no found model {str(name_or_path)!r}; shipped: {', '.join(shipped) or 'none'}"
            )
        command = "python -m objnav_env.pipelines.train_found --update-shipped"
        fix = f"refit it with `{command}` (docs/findings.md)"
        try:
            values = json.loads(path.read_text())
            features = tuple(values.pop("features"))
            model = cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})
        except (
            ValueError,
            TypeError,
            KeyError,
            AttributeError,
        ) as error:  # JSONDecodeError is a ValueError
            raise ValueError(f"found model {path} is corrupt ({error}); {fix}") from None
        if features != FEATURES:
            raise ValueError(f"found model {path} was fitted on other features {features}; {fix}")
        return model


def fit_logistic(
    features: np.ndarray, labels: np.ndarray, l2: float = 1e-2, iterations: int = 50
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """L2-regularised logistic regression by Newton's method on standardised features.

    Returns:
        (mean, scale, weights, bias).
    """
    if features.ndim != 2 or len(features) != len(labels) or len(labels) == 0:
        raise ValueError(
            f"need (N, F) features and N labels, got {features.shape} and {labels.shape}"
        )
    if labels.min() == labels.max():
        raise ValueError("the labels are all one class: collect more episodes")
    mean = features.mean(axis=0)
    scale = features.std(axis=0)
    scale[scale < 1e-9] = 1.0
    x = np.hstack([(features - mean) / scale, np.ones((len(features), 1))])
    y = labels.astype(np.float64)
    w = np.zeros(x.shape[1])
    penalty = l2 * len(y) * np.eye(x.shape[1])
    penalty[-1, -1] = 0.0  # no penalty on the intercept
    for _ in range(iterations):
        p = 1.0 / (1.0 + np.exp(-x @ w))
        gradient = x.T @ (p - y) + penalty @ w
        hessian = (x * (p * (1 - p))[:, None]).T @ x + penalty
        step = np.linalg.solve(hessian, gradient)
        w -= step
        if np.abs(step).max() < 1e-8:
            break
    return mean, scale, w[:-1], float(w[-1])


def found_model_path(name_or_path: str | Path) -> Path:
    """The JSON file of a found model's name (``agents/found/<name>.json``) or path (it may not exist)."""
    path = Path(name_or_path)
    return path if path.suffix == ".json" else MODEL_DIR / f"{name_or_path}.json"


def default_found_model(perception: str, method_key: str, tuning: str) -> str:
    """The shipped found model's name for a perception model, method and tuning profile."""
    return f"{perception}_{method_key.replace('/', '_')}" + (
        "" if tuning == "shortest_path" else f".{tuning}"
    )


def env_found_model(env: gym.Env, checkpoint: str | None = None) -> FoundModel:
    """The found model ``checkpoint`` (default: the one fitted for the env's perception, method
    and tuning), checked against the env: it must raise found itself and map what the model reads."""
    config = unwrap(env).config
    if config.found_decision != "policy":
        raise ValueError(
            "a learned found decision raises found itself: make the env with found_decision='policy' "
            "(evaluate.py does for frontier_found and ppo_found)"
        )
    name = checkpoint or default_found_model(
        config.perception, config.method_config.key, config.tuning
    )
    found = FoundModel.load(name)
    if (found.method, found.perception) != (config.method_config.key, config.perception):
        raise ValueError(
            f"found model {name!r} reads {found.perception} / {found.method} maps; this env has {config.perception} / {config.method_config.key}"
        )
    return found


def relabel(
    belief: Belief, cell_size: float, model: FoundModel, merge_distance: float = 0.3
) -> Belief:
    """The belief with the model's verdict per cluster: accepted clusters' cells accepted, the
    other clusters' cells candidates (rejected cells and uncertainty unchanged)."""
    count, labels = target_clusters(belief, cell_size, merge_distance)
    if count <= 1:
        return belief
    keep = np.concatenate(
        [[False], model.probabilities(cluster_features(belief, count, labels)) >= model.threshold]
    )
    accepted = keep[labels]
    return replace(belief, accepted=accepted, candidate=(labels > 0) & ~accepted)


def within_found_radius(view: PlannerView, cells: np.ndarray) -> bool:
    """Whether any of the (H, W) bool ``cells`` lies within the found radius of the agent (the
    methods' found rule, on other cells)."""
    return bool(view.grid.any_within(cells, (view.pose.x, view.pose.y), view.found_radius))


class LearnedFoundPlanner:
    """The verifying planner over the belief a :class:`FoundModel` relabels (see the module
    docstring); :attr:`found_now`, set by each :meth:`step`, is the learned found decision.

    Args:
        planner: the verifying planner it drives.
        model: the found model.
        merge_distance: evidence this close forms one cluster, metres.
    """

    def __init__(
        self, planner: VerifyingPlanner, model: FoundModel, merge_distance: float = 0.3
    ) -> None:
        self.planner = planner
        self.model = model
        self.merge_distance = merge_distance
        #: The last planned step is within the found radius of a cluster the model accepts.
        self.found_now = False

    def reset(self) -> None:
        self.planner.reset()
        self.found_now = False

    def summary(self) -> dict[str, int]:
        return self.planner.summary()

    def relabel(self, belief: Belief, cell_size: float) -> Belief:
        """:func:`relabel` with this planner's model."""
        return relabel(belief, cell_size, self.model, self.merge_distance)

    def step(self, view: PlannerView) -> Plan:
        if view.belief is None:
            raise ValueError(
                "LearnedFoundPlanner needs the method's belief: use env.planner_view(with_belief=True)"
            )
        belief = self.relabel(view.belief, view.grid.cell_size)
        self.found_now = within_found_radius(view, belief.accepted)
        return self.planner.step(replace(view, belief=belief))


class WithLearnedFound(Policy):
    """Any policy's motion, with the found decision raised by a :class:`FoundModel`: found
    when the agent is within the found radius of a cluster the model accepts.

    The wrapped policy acts in the env's motion action space (e.g. a PPO checkpoint trained
    with the rule); the env must be made with ``found_decision="policy"``.

    Args:
        env: the env it acts in (wrappers allowed).
        policy: the policy whose actions drive the robot.
        model: the found model.
        merge_distance: evidence this close forms one cluster, metres.
    """

    def __init__(
        self, env: gym.Env, policy: Policy, model: FoundModel, merge_distance: float = 0.3
    ) -> None:
        self.env = unwrap(env)
        if not isinstance(self.env.actions, FoundAction):
            raise ValueError(
                "WithLearnedFound raises found itself: make the env with found_decision='policy'"
            )
        self.policy = policy
        self.model = model
        self.merge_distance = merge_distance

    def seed(self, seed: int) -> None:
        self.policy.seed(seed)

    def reset(self) -> None:
        self.policy.reset()

    def act(self, observation: Any) -> Any:
        action = self.policy.act(observation)
        view = self.env.planner_view(with_belief=True)
        assert view.belief is not None
        belief = relabel(view.belief, view.grid.cell_size, self.model, self.merge_distance)
        return self.env.actions.with_found(action, within_found_radius(view, belief.accepted))
