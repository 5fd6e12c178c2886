"""Evaluate a policy on ObjNav episodes and print the paper's metrics.

Examples:
    python evaluate.py --policy shortest_path --perception gt --split val --episodes 50 --out results.json
    python evaluate.py --policy shortest_path --perception seg_rgbd --methods all \\
        --split val --episodes 200 --out results/sp_seg_rgbd.json --figures results/figures
    python evaluate.py --policy frontier --perception noisy --methods all --episodes 300 \\
        --ray                      # on a local Ray (or --ray ray://HEAD:10001 for a cluster)
    python evaluate.py ... --out results/x.json --resume   # continue a killed run of the same command

With ``--out``, every finished episode is appended to ``<out>.episodes.jsonl`` as it ends, and
the JSON and CSV are written atomically at the end: a killed run loses only the episode it
was in, and ``--resume`` finishes it with the same final file as an uninterrupted run.

Method names are method registry names plus ablation flags: ``averaging/uncalibrated``,
``averaging/no_uncertainty_found``, ``weighted_averaging/complement``; ``all`` is every row
of the paper's tables the perception model can drive.
"""

from __future__ import annotations

import argparse
import inspect
import json
import shlex
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import objnav_env
from objnav_env.agents import POLICIES
from objnav_env.evaluation import (
    PAPER_COLUMNS,
    EvaluationRequest,
    checkpoint_label,
    evaluate_methods,
    format_table,
    read_records,
    supported_specs,
    write_results,
)
from objnav_env.evaluation.episode_log import (
    EpisodeLog,
    check_header,
    log_path,
    logged_episodes,
    read_log,
)
from objnav_env.evaluation.failures import breakdown_markdown
from objnav_env.evaluation.identity import (
    differences,
    fingerprint,
    row_checkpoints,
    settings_differences,
)
from objnav_env.evaluation.jobs import episode_indices
from objnav_env.evaluation.recording import rerun_module
from objnav_env.evaluation.rollout import Capture
from objnav_env.mapping.methods import METHODS
from objnav_env.mapping.methods.configs import PAPER_ROWS, MethodConfig
from objnav_env.mapping.methods.tuning import TUNINGS
from objnav_env.mapping.projection import HEIGHT_CUTS, HEIGHT_TIES
from objnav_env.perception import PERCEPTIONS, Perception
from objnav_env.pipelines._outputs import refuse_path_under_a_file
from objnav_env.pipelines._parser import CommandParser
from objnav_env.pipelines._plugins import add_plugin_option, import_plugins
from objnav_env.pipelines._stop import StopRequest
from objnav_env.pipelines._trust import add_trust_option, apply_trust
from objnav_env.scene.dataset.library import load_split
from objnav_env.sim.camera import RENDERER_NAMES
from objnav_env.sim.gl_renderer import resolve_renderer
from objnav_env.task.objectnav import FOUND_DISKS


def parse_methods(text: str, provides_probabilities: bool) -> list[MethodConfig]:
    """``all`` or comma-separated method keys → configurations (``all`` drops the ones a
    label-only model cannot drive; naming one explicitly is an error)."""
    if text == "all":
        return supported_specs(PAPER_ROWS, provides_probabilities)
    specs = [MethodConfig.parse(key.strip()) for key in text.split(",") if key.strip()]
    refused = [s.key for s in specs if s not in supported_specs(specs, provides_probabilities)]
    if refused:
        raise SystemExit(
            f"methods {refused} need class probabilities, which this perception model does not provide"
        )
    return specs


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``evaluate.py``."""
    parser = CommandParser(description="Evaluate a policy on ObjNav episodes.")
    add_plugin_option(parser)
    parser.add_argument(
        "--env-id", default="ObjNav-v0", choices=objnav_env.ENV_IDS, help="registered env ID"
    )
    parser.add_argument(
        "--policy", default="shortest_path", help=f"one of {', '.join(POLICIES.names())}"
    )
    parser.add_argument(
        "--tuning",
        choices=TUNINGS,
        default="shortest_path",
        help="the methods' tuned parameters: shortest_path (the paper's, tuned with the expert; default), search "
        "(tuned with the uncertainty-aware frontier explorer, for searching policies) or agent (tuned with the "
        "PPO agent ppo_scratch; methods without a row take their shortest_path values)",
    )
    parser.add_argument(
        "--checkpoint",
        help="--policy ppo / ppo_found: shipped checkpoint name or .zip path (default ppo_gt); --policy frontier_found: found model name or .json",
    )
    parser.add_argument(
        "--action-decimals",
        type=int,
        metavar="N",
        help="--policy ppo / ppo_found: round actions to N decimals (0: not at all), so that CPUs whose float32 "
        "kernels differ take the same actions (default: the checkpoint's setting; 0 for the checkpoints shipped "
        "before it, 3 for newer ones; docs/reliability.md)",
    )
    parser.add_argument("--perception", default="gt", help="perception model name (default gt)")
    parser.add_argument("--method", help="one aggregation method (default ground_truth)")
    parser.add_argument(
        "--methods", help="several methods: 'all' or comma-separated keys (the paper's tables)"
    )
    parser.add_argument("--split", default="val", choices=("train", "val", "test"))
    parser.add_argument("--episodes", type=int, default=50, help="first N episodes of the split")
    parser.add_argument(
        "--exclude-targets",
        metavar="CATEGORIES",
        help="comma-separated target categories whose episodes are skipped (the released evaluation "
        "scripts pass --exclude_classes plant); the first N episodes with other targets run, and the "
        "results record it",
    )
    parser.add_argument(
        "--found-radius",
        type=float,
        help="found radius, metres (default 0.9; the paper defines 1.0)",
    )
    parser.add_argument("--max-steps", type=int, help="episode step limit (default 1000)")
    parser.add_argument(
        "--height-cut",
        choices=HEIGHT_CUTS,
        help="where the map's height cut applies: points (default: drop high points, keep each cell's highest "
        "remaining one) or cells (the released code: a cell whose highest point is too high drops out)",
    )
    parser.add_argument(
        "--height-ties",
        choices=HEIGHT_TIES,
        help="which of a cell's equally high points gives its pixel: last (default, the largest pixel "
        "index) or first (the released projection's)",
    )
    parser.add_argument(
        "--found-disk",
        choices=FOUND_DISKS,
        help="the cells the found radius covers: centres (default: cells whose centre lies within it) "
        "or released (the disk cv2.circle fills around the agent's cell, as the released mapper tests it)",
    )
    parser.add_argument(
        "--separate", action="store_true", help="one rollout per method even for the expert"
    )
    parser.add_argument(
        "--sp-until-found",
        action="store_true",
        help="score the expert by the env's rule (each method's first found decision ends its episode) instead of "
        "the released protocol (the episode ends at arrival at the view point); a documented deviation",
    )
    parser.add_argument(
        "--renderer",
        default="auto",
        choices=RENDERER_NAMES,
        help="auto (default: gl where an OpenGL context can be made, else tiny), gl, tiny (TinyRenderer, the "
        "reference; what results written before renderers were recorded used) or egl; the results record it",
    )
    parser.add_argument("--out", type=Path, help="write results JSON here (and a CSV beside it)")
    parser.add_argument(
        "--resume",
        nargs="?",
        const="",
        metavar="JSON",
        help="continue the same evaluation: bare, from --out and its episode log (a killed run loses only the "
        "episode it was in); with JSON, extend that earlier --out to --episodes. Only missing episodes run",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="overwrite an existing --out and its episode log (without it, a run refuses to replace them)",
    )
    parser.add_argument(
        "--figures",
        type=Path,
        metavar="DIR",
        help="write the perception-gap chart and map pictures here",
    )
    parser.add_argument(
        "--figure-episodes", type=int, default=3, help="episodes to draw maps of (default 3)"
    )
    parser.add_argument(
        "--video", type=Path, metavar="DIR", help="single method: mp4 videos of the first episodes"
    )
    parser.add_argument(
        "--video-episodes", type=int, default=3, help="how many episodes to film (default 3)"
    )
    parser.add_argument(
        "--record",
        type=Path,
        metavar="DIR",
        help="Rerun recordings (.rrd) of the first episodes, every method of a shared trajectory "
        '(needs rerun-sdk: pip install -e ".[viewer]"; view with: rerun DIR/episode_0000.rrd)',
    )
    parser.add_argument(
        "--record-episodes", type=int, default=3, help="how many episodes to record (default 3)"
    )
    parser.add_argument(
        "--record-map-every",
        type=int,
        default=5,
        metavar="STEPS",
        help="log the map layers every STEPS steps (and at decisions; default 5)",
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    add_trust_option(parser)
    parser.add_argument(
        "--ray",
        nargs="?",
        const="",
        metavar="ADDRESS",
        help="run episode batches as Ray tasks: on a new local Ray without ADDRESS, else on the cluster "
        "at ADDRESS (e.g. auto, or ray://HEAD:10001); the results equal a local run's",
    )
    parser.add_argument(
        "--batch-size", type=int, help="episodes per task (default: 10 with --ray, else all)"
    )
    return parser


def request_from_args(
    parser: argparse.ArgumentParser, args: argparse.Namespace
) -> tuple[EvaluationRequest, Perception]:
    """The :class:`~objnav_env.evaluation.jobs.EvaluationRequest` the flags ask for and its
    perception model, built (errors go through ``parser``, naming what is allowed)."""
    if args.ray is not None and args.plugin:
        parser.error("--plugin parts are registered in this process only: run them without --ray")
    if args.ray is not None and (args.figures or args.video or args.record):
        parser.error(
            "--figures, --video and --record read the env after each episode: run them without --ray"
        )
    for flag in ("video_episodes", "record_episodes", "record_map_every"):
        if getattr(args, flag) < 1:
            parser.error(f"--{flag.replace('_', '-')} must be >= 1, got {getattr(args, flag)}")
    if args.record:
        try:
            rerun_module()
        except ImportError as error:
            parser.error(str(error))
    if args.video and args.methods:
        parser.error("--video films one method: use --method, not --methods")
    try:  # fail fast on unknown names, with the known ones
        policy_type = POLICIES.get(args.policy)
        perception = PERCEPTIONS.build(args.perception)
    except ValueError as error:
        parser.error(str(error))
    if args.checkpoint and not policy_type.checkpoint_kind:
        takers = [
            f"{name} ({POLICIES.get(name).checkpoint_kind})"
            for name in POLICIES.names()
            if POLICIES.get(name).checkpoint_kind
        ]
        parser.error(
            f"--policy {args.policy} takes no --checkpoint; policies that do: {', '.join(takers)}"
        )
    policy_kwargs: dict[str, Any] = {"checkpoint": args.checkpoint} if args.checkpoint else {}
    if args.action_decimals is not None:
        if "action_decimals" not in inspect.signature(policy_type).parameters:
            parser.error(
                f"--policy {args.policy} takes no --action-decimals (ppo and ppo_found do)"
            )
        policy_kwargs["action_decimals"] = args.action_decimals
    task = {
        k: v
        for k, v in (
            ("found_radius", args.found_radius),
            ("found_disk", args.found_disk),
            ("max_steps", args.max_steps),
        )
        if v is not None
    }
    options: dict = {"task": task} if task else {}
    projection = {
        k: v
        for k, v in (("height_cut", args.height_cut), ("ties", args.height_ties))
        if v is not None
    }
    if projection:
        options["projection"] = projection
    # Resolved here, so that every worker (and a --resume) draws with the same renderer.
    options["renderer"] = resolve_renderer(args.renderer)
    if args.tuning != "shortest_path":
        options["tuning"] = args.tuning
    try:
        if args.methods:
            specs = parse_methods(args.methods, perception.provides_probabilities)
        else:
            specs = [MethodConfig.parse(args.method)]
        request = EvaluationRequest(
            args.env_id,
            args.policy,
            args.perception,
            tuple(specs),
            args.split,
            args.episodes,
            options,
            shared=False if args.separate else None,
            policy_kwargs=policy_kwargs,
            batch_size=args.batch_size or (10 if args.ray is not None else None),
            protocol="until_found" if args.sp_until_found else None,
            exclude_targets=tuple(
                name.strip() for name in (args.exclude_targets or "").split(",") if name.strip()
            ),
        )
    except ValueError as error:
        parser.error(str(error))
    return request, perception


def main(argv: list[str] | None = None, on_episode: Callable[[], None] | None = None) -> None:
    """Run ``evaluate.py`` with ``argv`` (default: the command line).

    Args:
        argv: the arguments.
        on_episode: called after each finished episode of one rollout (a whole-run progress
            bar, as ``objnav-paper`` draws one over many evaluations).
    """
    import_plugins(argv, "evaluate.py")
    parser = build_parser()
    args = parser.parse_args(argv)
    apply_trust(args)
    if args.method is not None and args.methods is not None:
        parser.error(
            f"--method {args.method} and --methods {args.methods}: give one method (--method) or "
            f"several (--methods), e.g. --methods {args.methods},{args.method}"
        )
    args.method = args.method or "ground_truth"
    refuse_path_under_a_file(parser, "--out", args.out)
    if args.out is not None and args.out.is_dir():
        parser.error(
            f"--out {args.out} is a directory: give the results file, e.g. {args.out / 'results.json'}"
        )
    if args.force and args.resume is not None:
        parser.error("--force starts afresh and --resume continues: give one of them")
    if args.out is not None and args.resume is None and not args.force:
        existing = [path for path in (args.out, log_path(args.out)) if path.exists()]
        if existing:
            parser.error(
                f"{existing[0]} exists (an earlier run's): pass --resume to continue that run, or --force to "
                "overwrite it"
            )
    request, perception = request_from_args(parser, args)
    _check_checkpoints(parser, request)
    runner = None
    if args.ray is not None:
        from objnav_env.evaluation.distributed import ray_runner

        runner = ray_runner(args.ray or None, progress=not args.no_progress)
    hook = (
        _map_figures(args.figures, args.figure_episodes, args.perception) if args.figures else None
    )
    settings, header = _run_identity(request, args, perception)
    previous = (
        _previous_records(parser, args, settings, header, _episode_order(request))
        if args.resume is not None
        else None
    )
    log = (
        EpisodeLog(log_path(args.out), header, append=args.resume is not None) if args.out else None
    )
    stopped = StopRequest()
    try:
        with stopped:
            rows, records = evaluate_methods(
                request,
                progress=not args.no_progress,
                on_episode_end=hook,
                runner=runner,
                capture=Capture(
                    args.video,
                    args.video_episodes,
                    args.record,
                    args.record_episodes,
                    args.record_map_every,
                )
                if args.video or args.record
                else None,
                previous=previous,
                on_records=_notify(log, on_episode),
            )
    except (ValueError, FileNotFoundError) as error:
        parser.error(str(error))
    except KeyboardInterrupt:  # the log is flushed line by line: what it holds is kept
        given = sys.argv[1:] if argv is None else argv
        print(_interrupted_line(args, given, stopped.signal_name), file=sys.stderr)
        raise SystemExit(stopped.exit_code) from None
    finally:
        if log is not None:
            log.close()
    print(format_table(rows, PAPER_COLUMNS))
    print("\nWhy episodes failed (% of episodes; objnav-failures explains the classes):\n")
    print(breakdown_markdown({row["method"]: records[row["method"]] for row in rows}))
    if args.out:
        _write(args, rows, records, settings, sys.argv[1:] if argv is None else argv)
    if args.figures and args.methods and any(r["perception"] != "gt" for r in rows):
        from objnav_env.evaluation.plots import plot_perception_gap

        plot_perception_gap(rows, args.figures / "perception_gap.png")
        print(f"wrote figures to {args.figures}")


def _notify(log: EpisodeLog | None, on_episode: Callable[[], None] | None):
    """The ``on_records`` callback: log the episode, then tell ``on_episode``."""
    if on_episode is None:
        return log

    def logged(index: int, records: dict) -> None:
        if log is not None:
            log(index, records)
        on_episode()

    return logged


def _interrupted_line(args: argparse.Namespace, argv: list[str], signal_name: str) -> str:
    """The one line a stopped run prints: what was kept and how to go on (``argv``: the
    command's arguments)."""
    if not args.out:
        return f"evaluate.py: stopped by {signal_name}; nothing was kept (give --out to keep finished episodes)"
    path = log_path(args.out)
    kept = logged_episodes(path)
    again = shlex.join(a for a in argv if a != "--resume")
    return (
        f"evaluate.py: stopped by {signal_name}; {kept} episode record(s) are in {path}. "
        f"Go on with: python evaluate.py {again} --resume"
    )


def _check_checkpoints(parser: argparse.ArgumentParser, request: EvaluationRequest) -> None:
    """Refuse, before anything is written, a checkpoint a row would load that is unsafe
    (over its cap, or pickles holding more than data) or unreadable: one line naming it."""
    policy = POLICIES.get(request.policy)
    for path in sorted(set(row_checkpoints(request).values())):
        try:
            policy.check_checkpoint(path)
        except ValueError as error:  # UnsafeInputError is one
            parser.error(str(error))


def _run_identity(
    request: EvaluationRequest, args: argparse.Namespace, perception: Perception
) -> tuple[dict, dict]:
    """The results file's ``settings`` and the episode log's header (what a resume must match)."""
    settings: dict[str, Any] = {
        "env_id": request.env_id,
        "split": request.split,
        "env_options": request.env_options,
        "policy_kwargs": request.policy_kwargs,
    }
    if request.exclude_targets:  # recorded only when set: earlier files stay resumable
        settings["exclude_targets"] = list(request.exclude_targets)
    settings["fingerprint"] = fingerprint(request, perception)
    header = {
        "settings": settings,
        "policy": args.policy,
        "perception": args.perception,
        "tuning": args.tuning,
        "methods": [spec.key for spec in request.specs],
    }
    return settings, header


def _write(args: argparse.Namespace, rows: list, records: dict, settings: dict, argv: list) -> None:
    """The results JSON and CSV, with the command that made them."""
    keyed = {f"{args.policy}/{r['perception']}/{r['method']}": records[r["method"]] for r in rows}
    command = " ".join(["python evaluate.py", *(shlex.quote(a) for a in argv)])
    csv_path = write_results(args.out, rows, keyed, settings, command)
    print(f"wrote {args.out} and {csv_path}")


def _episode_order(request: EvaluationRequest) -> list[int]:
    """The split indices of the evaluation's episodes, in order (a results file lists its
    records in this order)."""
    episodes = load_split(request.split, request.env_options.get("dataset_dir")).episodes
    return episode_indices(episodes, None, request.exclude_targets)


def _previous_records(
    parser: argparse.ArgumentParser,
    args: argparse.Namespace,
    settings: dict,
    header: dict,
    order: list[int],
) -> dict:
    """The episodes ``--resume`` keeps, ``{method key: {episode index: record}}``: a results
    JSON's (``--resume JSON``, else ``--out`` if it exists; its records are the episodes of
    ``order``, in order) and those of ``--out``'s episode log; refused where they are not this
    evaluation's."""
    if args.figures or args.video or args.record:
        parser.error("--resume runs only the missing episodes: no --figures, --video or --record")
    if not args.resume and not args.out:
        parser.error("a bare --resume continues --out: give --out (or --resume JSON)")
    results = Path(args.resume) if args.resume else args.out
    if args.resume and not results.is_file():
        parser.error(f"--resume: no results file {results}")
    done: dict = {}
    if results.is_file():
        done = {
            key: dict(zip(order, value))
            for key, value in _finished_records(parser, results, args, settings).items()
        }
    if args.out:
        path = log_path(args.out)
        try:
            logged_header, logged = read_log(path)
            check_header(path, logged_header, header)
        except ValueError as error:
            parser.error(str(error))
        for key, records in logged.items():
            done.setdefault(key, {}).update(records)
    if not args.resume and not done:
        parser.error(
            f"--resume: neither {args.out} nor its episode log {log_path(args.out)} exists"
        )
    return done


def _finished_records(
    parser: argparse.ArgumentParser, path: Path, args: argparse.Namespace, settings: dict
) -> dict:
    """A finished results JSON's records, refused where its rows or settings are not this evaluation's."""
    try:
        records, rows, earlier = read_records(path)
        if not isinstance(rows, list) or not isinstance(records, dict):
            raise TypeError("'rows' must be a list and 'episodes' an object")
        if not all(isinstance(row, dict) and isinstance(row.get("method"), str) for row in rows):
            raise TypeError("every row must be an object with a method name")
    except (ValueError, KeyError, TypeError, AttributeError, IndexError) as error:
        # JSONDecodeError and UnicodeDecodeError are ValueErrors.
        parser.error(
            f"--resume {path} is not an evaluate.py results file ({type(error).__name__}: {error}); "
            "give a JSON an earlier --out wrote, or run without --resume"
        )
    for row in rows:
        kwargs = {"checkpoint": args.checkpoint} if args.checkpoint else {}
        checkpoint = checkpoint_label(
            args.policy, kwargs, row.get("perception", ""), row.get("method", ""), args.tuning
        )
        try:
            perception = MethodConfig.parse(row["method"]).perception_of(args.perception)
        except ValueError as error:
            parser.error(f"--resume {path}: row {row['method']!r}: {error}")
        mine = {
            "policy": args.policy,
            "perception": perception,
            "tuning": args.tuning,
            "checkpoint": checkpoint,
        }
        theirs = {key: row.get(key, "") for key in mine}
        if theirs != mine:
            parser.error(
                f"--resume {path} is another evaluation: row {row.get('method', '')!r} differs in "
                + "; ".join(differences(theirs, mine))
            )
    if earlier is None:
        print(
            f"note: {path} records no settings (written before they were); give the same --max-steps and --found-radius as its run"
        )
        return records
    # Results written before the renderer was recorded were drawn by TinyRenderer.
    earlier.setdefault("env_options", {}).setdefault("renderer", "tiny")
    if "fingerprint" not in earlier:
        print(
            f"note: {path} records no fingerprint (written before they were): its checkpoint, weights and "
            "tuned parameters are taken to be this run's"
        )
    changed = settings_differences(earlier, json.loads(json.dumps(settings)))
    if changed:
        parser.error(f"--resume {path} is another evaluation: it differs in " + "; ".join(changed))
    return records


def figure_preference() -> list[str]:
    """The methods whose map the figures draw, best first, from the registry: the paper's plain
    rows that keep an uncertainty map, the later (the more refined) first, then the others."""
    plain = [s for s in reversed(PAPER_ROWS) if "/" not in s.key and s.key != "ground_truth"]
    keeps = {s.key: METHODS.build(s.method).rule.has_uncertainty for s in plain}
    return [s.key for s in plain if keeps[s.key]] + [s.key for s in plain if not keeps[s.key]]


def _map_figures(folder: Path, episodes: int, perception: str):
    """An ``on_episode_end`` hook drawing Fig. 4 for the first episodes: GT semantics, the
    best uncertainty-aware method's map (weighted averaging if run) and its uncertainty."""
    from objnav_env.evaluation.plots import plot_map_triptych

    preference = figure_preference()

    def hook(index: int, rows, env) -> None:
        if index >= episodes:
            return
        by_key = {row.key: row for row in rows}
        truth = by_key.get("ground_truth")
        chosen = next((by_key[k] for k in preference if k in by_key), None)
        if truth is None or chosen is None:
            return
        episode = env.task.episode
        plot_map_triptych(
            truth.map.labels(),
            chosen.map.labels(),
            chosen.map.uncertainty(),
            env.geometry.explored,
            chosen.detections.false_detections(),
            folder / f"map_{perception}_episode_{index:04d}.png",
            f"{perception} / {chosen.key}: {episode.episode_id} (target {episode.target})",
        )

    return hook


if __name__ == "__main__":
    main()
