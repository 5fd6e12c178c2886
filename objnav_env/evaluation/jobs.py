"""Evaluation as jobs: method configurations × episodes, run here or elsewhere (Ray).

:func:`evaluate_methods` plans :class:`EvalJob` s, runs them (one after the other, or with
a ``runner`` such as :func:`objnav_env.evaluation.distributed.ray_runner`) and merges
their records into one table row per method; a record never depends on which job,
process or machine produced it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium as gym

from objnav_env.agents import POLICIES
from objnav_env.agents.base import Policy
from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.core.metrics import summarize
from objnav_env.core.validation import check_int
from objnav_env.envs.config import horizon_option
from objnav_env.evaluation.rollout import Capture, run_episodes
from objnav_env.evaluation.shared import evaluate_shared, shared_env
from objnav_env.evaluation.tables import row_labels
from objnav_env.mapping.methods.configs import MethodConfig, tuned_profile
from objnav_env.mapping.pipeline import TrackedMethod
from objnav_env.scene.dataset.library import load_split
from objnav_env.task.scoring import PROTOCOLS


def evaluate(
    env: gym.Env,
    policy: Policy,
    episodes: int,
    labels: dict[str, str],
    capture: Capture | None = None,
    progress: bool = True,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Run the first ``episodes`` episodes of the env's split; returns (table row, records)."""
    available = len(env.unwrapped.episodes.episodes)
    if not 1 <= episodes <= available:
        raise ValueError(f"episodes must be in [1, {available}] for this split, got {episodes}")
    records = run_episodes(
        env,
        policy,
        range(episodes),
        " / ".join(labels.values()),
        progress,
        capture,
    )
    row = {**labels, **summarize(records)}
    return row, records


def method_env_kwargs(spec: MethodConfig, perception: str) -> dict[str, Any]:
    """``gymnasium.make`` options that run one method configuration on its own."""
    kwargs: dict[str, Any] = {
        "perception": spec.perception_of(perception),
        "method": spec.method,
        "calibrated": spec.calibrated,
        "uncertainty_found": spec.uncertainty_found,
    }
    if spec.weighting is not None:
        kwargs["method_params"] = {"weighting": spec.weighting}
    return kwargs


def supported_specs(
    specs: Sequence[MethodConfig], provides_probabilities: bool
) -> list[MethodConfig]:
    """The configurations a perception model can drive (label-only models: label methods)."""
    return [s for s in specs if provides_probabilities or not s.uses_probabilities]


@dataclass(frozen=True)
class EvalJob:
    """One unit of evaluation work: a batch of episodes under one rollout configuration.

    Attributes:
        env_id: registered env ID (without the ``objnav_env:`` prefix).
        policy: policy registry name.
        perception: perception model name.
        specs: the method configurations one rollout scores (several only when ``shared``).
        shared: one rollout per episode scores every spec (perception-independent policies).
        split: episode split.
        episodes: episode indices into the split, in order.
        env_options: further ``gymnasium.make`` options (already merged with the policy's).
        policy_kwargs: further arguments of the policy.
        render: make the env with ``render_mode="rgb_array"`` (videos).
        protocol: how episodes are scored (:data:`~objnav_env.task.scoring.PROTOCOLS`):
            ``"until_found"`` (the env's own rule) or ``"arrival"`` (the released
            shortest-path protocol).
    """

    env_id: str
    policy: str
    perception: str
    specs: tuple[MethodConfig, ...]
    shared: bool
    split: str
    episodes: tuple[int, ...]
    env_options: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    render: bool = False
    protocol: str = "until_found"

    @property
    def tuning(self) -> str:
        """The methods' tuned-parameter profile (the ``tuning`` env option)."""
        return self.env_options.get("tuning", "shortest_path")

    @property
    def description(self) -> str:
        what = f"{len(self.specs)} methods" if self.shared else self.specs[0].key
        return f"{self.policy} / {self.perception} / {what}"


#: Called with an episode index and ``{method key: record}`` as each episode ends.
RecordsCallback = Callable[[int, dict[str, dict[str, Any]]], None]


def run_job(
    job: EvalJob,
    progress: bool = False,
    on_episode_end: Any = None,
    capture: Capture | None = None,
    on_records: RecordsCallback | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """Run one job; returns ``{method key: [episode record, ...]}`` in episode order.

    Every episode is reset by index with :func:`episode_seed`, so a record does not depend on
    which job, process or machine runs it. ``on_episode_end`` (shared jobs) and ``capture``
    (videos and recordings of the first episodes of the split) are for local runs;
    ``on_records(index, {method key: record})`` is called as each episode ends.
    """
    if job.shared:
        env = shared_env(job.env_id, split=job.split, perception=job.perception, **job.env_options)
        try:
            rows = [
                TrackedMethod.build(spec, job.perception, tuning=job.tuning) for spec in job.specs
            ]
            policy = POLICIES.build(job.policy, env=env, **job.policy_kwargs)
            return evaluate_shared(
                env,
                policy,
                rows,
                job.episodes,
                progress,
                job.description,
                on_episode_end,
                job.protocol,
                None if capture is None else replace(capture, video_dir=None),  # no render mode
                on_records=on_records,
            )
        finally:
            env.close()
    (spec,) = job.specs
    render_mode = "rgb_array" if job.render else None
    options = dict(job.env_options)
    if job.protocol != "until_found":  # the protocol decides when an episode ends, not the env
        options["task"] = {**dict(options.get("task", {}) or {}), "end_on_found": False}
    env = gym.make(
        f"objnav_env:{job.env_id}",
        split=job.split,
        render_mode=render_mode,
        **method_env_kwargs(spec, job.perception),
        **horizon_option(options.get("task", {})),
        **options,
    )
    try:
        policy = POLICIES.build(job.policy, env=env, **job.policy_kwargs)
        if job.protocol != "until_found":
            own = env.unwrapped.main_method
            return evaluate_shared(
                env,
                policy,
                [own],
                job.episodes,
                progress,
                job.description,
                None,
                job.protocol,
                capture,
                on_records,
            )
        on_record = (
            None
            if on_records is None
            else (lambda index, record: on_records(index, {spec.key: record}))
        )
        return {
            spec.key: run_episodes(
                env,
                policy,
                job.episodes,
                job.description,
                progress,
                capture,
                on_record,
            )
        }
    finally:
        env.close()


def default_protocol(policy: str) -> str:
    """The scoring protocol a policy is evaluated with by default (its class attribute
    ``protocol``; ``"until_found"``, the env's own rule, for the others)."""
    return POLICIES.get(policy).protocol


@dataclass(frozen=True)
class EvaluationRequest:
    """What to evaluate: one policy on the first ``episodes`` episodes of a split, with one
    perception model and several method configurations (what ``evaluate.py`` builds from its
    flags; :func:`evaluate_methods` runs it).

    Attributes:
        env_id: registered env ID (without the ``objnav_env:`` prefix).
        policy: policy registry name.
        perception: perception model name.
        specs: the configurations (see ``PAPER_ROWS``).
        split: episode split.
        episodes: the first ``episodes`` episodes of the split.
        env_options: further ``gymnasium.make`` options (e.g. ``task``); the policy's own
            (:meth:`Policy.env_options <objnav_env.agents.base.Policy.env_options>`) are added.
        shared: force (True) or forbid (False) one shared rollout for all configurations; None
            decides by policy (shared for a ``perception_independent`` one).
        policy_kwargs: further arguments of the policy (e.g. a PPO ``checkpoint``).
        batch_size: episodes per job (None: one job per configuration).
        protocol: the scoring protocol (:data:`~objnav_env.task.scoring.PROTOCOLS`); None: the
            policy's default (``"arrival"`` for the shortest-path expert, the released
            protocol; ``"until_found"``, the env's own rule, for the others).
        exclude_targets: target categories whose episodes are skipped: the evaluation runs
            the first ``episodes`` episodes of the split with another target (the released
            evaluation scripts pass ``--exclude_classes plant``).
    """

    env_id: str
    policy: str
    perception: str
    specs: tuple[MethodConfig, ...]
    split: str
    episodes: int
    env_options: Mapping[str, Any] = field(default_factory=dict)
    shared: bool | None = None
    policy_kwargs: Mapping[str, Any] = field(default_factory=dict)
    batch_size: int | None = None
    protocol: str | None = None
    exclude_targets: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "specs", tuple(self.specs))
        object.__setattr__(self, "exclude_targets", tuple(self.exclude_targets))
        unknown = sorted(set(self.exclude_targets) - set(TARGET_CATEGORIES))
        if unknown:
            raise ValueError(
                f"exclude_targets: unknown target categories {unknown}; known: {', '.join(TARGET_CATEGORIES)}"
            )
        object.__setattr__(self, "env_options", dict(self.env_options or {}))
        object.__setattr__(self, "policy_kwargs", dict(self.policy_kwargs or {}))
        POLICIES.get(self.policy)
        check_int("episodes", self.episodes, 1)
        if self.batch_size is not None:
            check_int("batch_size", self.batch_size, 1)
        if not self.specs:
            raise ValueError("an evaluation needs at least one method configuration")


def episode_indices(
    episodes: Sequence[Any], count: int | None, exclude_targets: Sequence[str] = ()
) -> list[int]:
    """The indices of the first ``count`` (None: all) episodes of a split (its ``episodes``)
    whose target is not one of ``exclude_targets``.

    Raises:
        ValueError: the split has fewer such episodes.
    """
    kept = [i for i, episode in enumerate(episodes) if episode.target not in exclude_targets]
    if count is None:
        return kept
    if not 1 <= count <= len(kept):
        without = f" without {', '.join(exclude_targets)}" if exclude_targets else ""
        raise ValueError(
            f"episodes must be in [1, {len(kept)}] for this split{without}, got {count}"
        )
    return kept[:count]


def plan_jobs(request: EvaluationRequest) -> list[EvalJob]:
    """Split (configurations × episodes) into jobs of ``request.batch_size`` episodes (one job
    per configuration if None).

    Raises:
        ValueError: an impossible request (episode count, a shared rollout for a policy
            that depends on perception, a protocol the policy cannot be scored by).
    """
    policy, specs, episodes = request.policy, request.specs, request.episodes
    policy_kwargs = dict(request.policy_kwargs)
    policy_type = POLICIES.get(policy)
    env_options = {**policy_type.env_options(**policy_kwargs), **dict(request.env_options)}
    independent = policy_type.perception_independent
    shared = request.shared
    if shared is None:
        shared = independent and len(specs) > 1
    if shared and not independent:
        raise ValueError(
            f"policy {policy!r} depends on perception; its methods cannot share a rollout"
        )
    chosen = episode_indices(
        load_split(request.split, env_options.get("dataset_dir")).episodes,
        episodes,
        request.exclude_targets,
    )
    protocol = default_protocol(policy) if request.protocol is None else request.protocol
    PROTOCOLS.get(protocol)
    if protocol == "arrival" and not policy_type.knows_arrival:
        raise ValueError(
            f"the 'arrival' protocol needs a policy that knows when it has arrived, not {policy!r}"
        )
    step = request.batch_size or episodes
    batches = [tuple(chosen[start : start + step]) for start in range(0, episodes, step)]
    groups = [tuple(specs)] if shared else [(spec,) for spec in specs]
    return [
        EvalJob(
            request.env_id,
            policy,
            request.perception,
            group,
            shared,
            request.split,
            batch,
            env_options,
            policy_kwargs,
            protocol=protocol,
        )
        for group in groups
        for batch in batches
    ]


def merge_results(
    jobs: Sequence[EvalJob],
    results: Sequence[dict[str, list[dict[str, Any]]]],
    indexed: bool = False,
) -> dict[str, Any]:
    """Concatenate job results per method key in episode order (whatever order they finished
    in); with ``indexed``, as ``{method key: {episode index: record}}``."""
    merged: dict[str, list[tuple[int, dict[str, Any]]]] = {}
    for job, result in zip(jobs, results, strict=True):
        for key, records in result.items():
            merged.setdefault(key, []).extend(zip(job.episodes, records, strict=True))
    if indexed:
        return {key: dict(pairs) for key, pairs in merged.items()}
    return {
        key: [record for _, record in sorted(pairs, key=lambda pair: pair[0])]
        for key, pairs in merged.items()
    }


def checkpoint_label(
    policy: str,
    policy_kwargs: dict[str, Any],
    perception: str = "",
    method: str = "",
    tuning: str = "shortest_path",
) -> str:
    """A row's ``checkpoint`` column: the policy's ``checkpoint`` argument, else its default
    for the row's perception model, method and tuning (:meth:`Policy.checkpoint_for
    <objnav_env.agents.base.Policy.checkpoint_for>`; "" for policies without checkpoints)."""
    if policy_kwargs.get("checkpoint"):
        return str(policy_kwargs["checkpoint"])
    return str(POLICIES.get(policy).checkpoint_for(perception, method, tuning))


def result_table(
    jobs: Sequence[EvalJob], records: dict[str, list[dict[str, Any]]]
) -> list[dict[str, Any]]:
    """One table row per method configuration, in the order the jobs list them."""
    specs = list(dict.fromkeys(spec for job in jobs for spec in job.specs))
    job = jobs[0]
    return [
        row_labels(
            job.policy,
            spec.perception_of(job.perception),
            spec,
            job.protocol,
            checkpoint_label(
                job.policy,
                job.policy_kwargs,
                spec.perception_of(job.perception),
                spec.key,
                job.tuning,
            ),
            job.tuning,
            tuned_profile(job.perception, spec, tuning=job.tuning),
        )
        | summarize(records[spec.key])
        for spec in specs
    ]


#: Runs a list of jobs and returns their results in the same order (see ``objnav_env.evaluation.distributed``).
JobRunner = Callable[[Sequence[EvalJob]], Sequence[dict[str, list[dict[str, Any]]]]]


def evaluate_methods(
    request: EvaluationRequest,
    *,
    progress: bool = True,
    on_episode_end: Any = None,
    runner: JobRunner | None = None,
    capture: Capture | None = None,
    previous: dict[str, list[dict[str, Any]]] | dict[str, dict[int, dict[str, Any]]] | None = None,
    on_records: RecordsCallback | None = None,
) -> tuple[list[dict[str, Any]], dict[str, list[dict[str, Any]]]]:
    """Run an :class:`EvaluationRequest`: several method configurations of one perception model.

    A policy with ``perception_independent = True`` (the expert) drives all of them along
    one shared rollout per episode (:mod:`objnav_env.evaluation.shared`); any other policy
    gets one rollout per configuration, since its trajectory depends on the map.

    Args:
        request: what to evaluate.
        progress: show progress bars.
        on_episode_end: local shared rollouts only: called as ``f(index, rows, env)`` after
            each episode.
        runner: runs the jobs elsewhere (e.g. :func:`objnav_env.evaluation.distributed.ray_runner`); None
            runs them here, one after the other. Either way the results are the same.
        capture: local runs: mp4s (separate rollouts) and Rerun recordings of the first
            episodes (:class:`~objnav_env.evaluation.rollout.Capture`).
        previous: the episodes an earlier run of the same evaluation finished, as
            ``{method key: records}`` of the split's first episodes (a results JSON's
            ``episodes``, see :func:`~objnav_env.evaluation.tables.read_records`) or
            ``{method key: {episode index: record}}`` (an episode log, see
            :mod:`objnav_env.evaluation.episode_log`): only the other episodes run, and the rows
            cover all of them. Episodes are deterministic, so this equals running all
            ``episodes`` at once.
        on_records: called as ``f(index, {method key: record})`` as each episode ends, in
            this process (with a ``runner``, when its job returns).

    Returns:
        (table rows, ``{method key: [episode record, ...]}``).
    """
    split, env_options = request.split, request.env_options
    planned = plan_jobs(request)
    order = sorted({index for job in planned for index in job.episodes})
    done = {
        key: dict(zip(order, value)) if isinstance(value, list) else dict(value)
        for key, value in (previous or {}).items()
    }
    if done:
        _check_previous(done, planned, split, env_options)
    jobs = _still_to_run(planned, done)
    if runner is None:
        if capture is not None and capture.video_dir is not None:
            jobs = [replace(job, render=True) for job in jobs]
        results = [run_job(job, progress, on_episode_end, capture, on_records) for job in jobs]
    else:
        if on_episode_end is not None or capture is not None:
            raise ValueError(
                "figures, videos and recordings need the local runner (they read the env after "
                "each episode)"
            )
        results = runner(jobs, on_records=on_records) if on_records is not None else runner(jobs)
    for key, records in merge_results(jobs, results, indexed=True).items():
        done.setdefault(key, {}).update(records)
    ordered = {key: [done[key][index] for index in sorted(done[key])] for key in done}
    return result_table(planned, ordered), ordered


def _still_to_run(
    jobs: Sequence[EvalJob], done: dict[str, dict[int, dict[str, Any]]]
) -> list[EvalJob]:
    """The jobs without the episodes ``done`` has for every one of their methods."""
    remaining = []
    for job in jobs:
        episodes = tuple(
            i for i in job.episodes if not all(i in done.get(spec.key, {}) for spec in job.specs)
        )
        if episodes:
            remaining.append(replace(job, episodes=episodes))
    return remaining


def _check_previous(
    done: dict[str, dict[int, dict[str, Any]]],
    jobs: Sequence[EvalJob],
    split: str,
    env_options: dict[str, Any] | None,
) -> None:
    """Refuse earlier records that are not episodes of this evaluation's methods and split."""
    keys = list(dict.fromkeys(spec.key for job in jobs for spec in job.specs))
    if not set(done) <= set(keys):
        raise ValueError(
            f"the earlier results have methods {sorted(done)}, this evaluation {sorted(keys)}"
        )
    episodes = load_split(split, dict(env_options or {}).get("dataset_dir")).episodes
    wanted = {index for job in jobs for index in job.episodes}
    for key, records in done.items():
        for index, record in records.items():
            if index not in wanted or record.get("episode_id") != episodes[index].episode_id:
                raise ValueError(
                    f"the earlier record of {key!r} for episode {index} is not episode {index} of split {split!r}"
                    f" among this evaluation's episodes"
                )
