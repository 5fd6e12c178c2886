"""Evaluation: the one episode loop, shared-trajectory scoring, jobs, tables, Ray, plots.

Public names are re-exported here (``from objnav_env.evaluation import evaluate_methods``);
modules inside this package import each other directly.
"""

from __future__ import annotations

from objnav_env.evaluation.jobs import (
    EvalJob,
    EvaluationRequest,
    JobRunner,
    checkpoint_label,
    evaluate,
    evaluate_methods,
    merge_results,
    method_env_kwargs,
    plan_jobs,
    result_table,
    run_job,
    supported_specs,
)
from objnav_env.evaluation.rollout import (
    Step,
    episode_record,
    episode_seed,
    rollout,
    run_episode,
    run_episodes,
    write_video,
)
from objnav_env.evaluation.shared import evaluate_shared, run_shared_episode, shared_env
from objnav_env.evaluation.tables import (
    PAPER_COLUMNS,
    TABLE_COLUMNS,
    format_table,
    read_records,
    row_labels,
    write_results,
)

__all__ = [
    "PAPER_COLUMNS",
    "TABLE_COLUMNS",
    "EvalJob",
    "EvaluationRequest",
    "JobRunner",
    "Step",
    "checkpoint_label",
    "episode_record",
    "episode_seed",
    "evaluate",
    "evaluate_methods",
    "evaluate_shared",
    "format_table",
    "merge_results",
    "method_env_kwargs",
    "plan_jobs",
    "read_records",
    "result_table",
    "rollout",
    "row_labels",
    "run_episode",
    "run_episodes",
    "run_job",
    "run_shared_episode",
    "shared_env",
    "supported_specs",
    "write_results",
    "write_video",
]
