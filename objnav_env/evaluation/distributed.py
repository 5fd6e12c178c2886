"""Running evaluation jobs on Ray (an optional extra: ``pip install -e ".[ray]"``).

:func:`objnav_env.evaluation.jobs.plan_jobs` splits (method configurations × episodes) into
:class:`~objnav_env.evaluation.jobs.EvalJob` batches; :func:`ray_runner` runs each as a Ray task
and hands the results back in job order, so the merged records and the table are exactly a
local run's (every episode is reset by index with its own fixed seed). Nothing here is
imported unless asked for: without ``--ray`` no Ray is loaded.

Workers need ``objnav_env`` (and ``agents`` for the policies) importable: on one machine the
editable install does it; on a cluster install the package on every node or pass a
``runtime_env``. The env IDs register themselves when a worker imports ``objnav_env``, which
``gymnasium.make("objnav_env:ObjNav-v0")`` does.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from tqdm import tqdm

from objnav_env.evaluation.jobs import EvalJob, JobRunner, run_job

INSTALL_HINT = 'Ray is an optional extra: pip install -e ".[ray]" (or pip install "ray>=2.9")'


def import_ray() -> Any:
    """``import ray``, or an ImportError that says how to install it."""
    try:
        import ray
    except ImportError as error:
        raise ImportError(f"{INSTALL_HINT} ({error})") from None
    return ray


def init_ray(
    address: str | None = None, num_cpus: int | None = None, runtime_env: dict | None = None
) -> Any:
    """Connect to the Ray cluster at ``address`` (``"auto"``, ``"ray://HEAD:10001"``), or start
    a local one when None; a no-op when Ray is already initialised. Returns the ``ray`` module."""
    ray = import_ray()
    if not ray.is_initialized():
        options: dict[str, Any] = {
            "ignore_reinit_error": True,
            "include_dashboard": False,
            "log_to_driver": False,
        }
        if address:
            options["address"] = address
        elif num_cpus is not None:
            options["num_cpus"] = num_cpus
        if runtime_env:
            options["runtime_env"] = runtime_env
        ray.init(**options)
    return ray


def ray_runner(
    address: str | None = None,
    progress: bool = True,
    num_cpus: int | None = None,
    cpus_per_task: float = 1.0,
    runtime_env: dict | None = None,
) -> JobRunner:
    """A job runner that runs each job as one Ray task.

    Args:
        address: cluster address; None starts (or reuses) a local Ray.
        progress: a progress bar over finished episodes.
        num_cpus: CPUs of a local Ray (default: all).
        cpus_per_task: CPUs Ray reserves per task (one env and its policy run on one core).
        runtime_env: passed to ``ray.init`` (e.g. ``{"working_dir": "."}`` for a cluster
            whose nodes lack the package).
    """

    def run(
        jobs: Sequence[EvalJob], on_records: Any = None
    ) -> list[dict[str, list[dict[str, Any]]]]:
        """Run ``jobs``; ``on_records(index, {method key: record})`` is called here for each
        episode of a job as the job returns."""
        ray = init_ray(address, num_cpus, runtime_env)
        task = ray.remote(num_cpus=cpus_per_task)(run_job)
        pending = {task.remote(job): index for index, job in enumerate(jobs)}
        results: list[dict[str, list[dict[str, Any]]] | None] = [None] * len(jobs)
        bar = tqdm(
            total=sum(len(job.episodes) for job in jobs),
            desc="ray",
            unit="episode",
            disable=not progress,
        )
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            index = pending.pop(done[0])
            results[index] = ray.get(done[0])  # re-raises a task's exception here
            if on_records is not None:
                for position, episode in enumerate(jobs[index].episodes):
                    on_records(
                        episode, {key: records[position] for key, records in results[index].items()}
                    )
            bar.update(len(jobs[index].episodes))
        bar.close()
        return results  # type: ignore[return-value]

    return run
