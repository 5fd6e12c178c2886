"""Train the PPO search agent on ground-truth semantics.

Examples:
    python train.py --out runs/ppo/gt --total-steps 200000
    python train.py --out runs/ppo/gt --init runs/ppo/bc.zip          # fine-tune an imitation warm start
    python train.py --out runs/ppo/gt --resume                         # continue a killed run
    python train.py --config agents/ppo/scratch.json --out runs/ppo/scratch  # the paper's agent: PPO from scratch
    python train.py --config agents/ppo/checkpoints/ppo_gt.json --out runs/ppo/again

Every field of ``objnav_env.agents.ppo.settings.PPOSettings`` is a flag (``--n-envs 2``,
``--learning-rate 1e-4``, ...); a ``--config`` JSON sets them first, flags override it.
TensorBoard logs go to ``OUT/tensorboard`` (``tensorboard --logdir OUT/tensorboard``).

A run can be killed at any moment: every file is replaced atomically, and ``--resume``
continues from ``OUT/latest.zip`` (weights, optimiser, step count, curriculum, curve,
TensorBoard run), repeating only the steps since that checkpoint (``--checkpoint-every``).
"""

from __future__ import annotations

import argparse
import json
import sys
import zipfile
from dataclasses import fields
from pathlib import Path

from objnav_env.agents.ppo.settings import PPOSettings, config_names
from objnav_env.core.docstrings import attribute_docs, plain_roles
from objnav_env.evaluation.identity import differences
from objnav_env.pipelines._outputs import refuse_path_under_a_file
from objnav_env.pipelines._parser import CommandParser
from objnav_env.pipelines._stop import StopRequest
from objnav_env.pipelines._trust import add_trust_option, apply_trust


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description="Train the PPO agent (ground-truth perception by default).")
    parser.add_argument(
        "--out", type=Path, required=True, help="run folder (checkpoints, curve, TensorBoard)"
    )
    parser.add_argument(
        "--config",
        help="PPO settings JSON, or a shipped config by name ("
        + ", ".join(config_names())
        + "; scratch: ppo_scratch's recipe)",
    )
    parser.add_argument("--init", type=Path, help="start from this checkpoint's weights")
    parser.add_argument(
        "--resume",
        nargs="?",
        const="",
        help="continue the run from this checkpoint (default OUT/latest.zip), with the run's own "
        "OUT/settings.json; flags given with it change those settings (listed in a warning)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="start afresh in an OUT that holds a run (without it, train.py refuses to overwrite it)",
    )
    parser.add_argument(
        "--no-eval",
        action="store_true",
        help="skip the val evaluations (a resumed run keeps the choice it started with)",
    )
    parser.add_argument(
        "--eval",
        action="store_true",
        help="with --resume: evaluate again, although the run started with --no-eval",
    )
    parser.add_argument("--no-progress", action="store_true")
    add_trust_option(parser)
    defaults = PPOSettings()
    described = attribute_docs(PPOSettings)
    for f in fields(PPOSettings):
        value = getattr(defaults, f.name)
        flag = "--" + f.name.replace("_", "-")
        about = plain_roles(described.get(f.name, "")).rstrip(".").replace("%", "%%")
        if isinstance(value, (dict, tuple)):
            parser.add_argument(
                flag, type=json.loads, help=f"{about} JSON (default {json.dumps(value)})"
            )
        else:
            parser.add_argument(flag, type=type(value), help=f"{about} (default {value})")
    args = parser.parse_args(argv)
    apply_trust(args)
    refuse_path_under_a_file(parser, "--out", args.out, folder=True)
    if args.init and args.resume is not None:
        parser.error("--init and --resume are exclusive")
    if args.eval and (args.no_eval or args.resume is None):
        parser.error(
            "--eval turns the evaluations of a --resume'd run back on: give it with --resume, without --no-eval"
        )
    if args.force and args.resume is not None:
        parser.error("--force starts afresh and --resume continues: give one of them")
    if args.init is not None and not args.init.is_file():
        parser.error(
            f"--init: no checkpoint {args.init} (an imitation warm start comes from "
            "`python -m objnav_env.pipelines.ppo_imitation pretrain`, docs/training.md)"
        )
    if args.resume is None and not args.force and (args.out / "latest.zip").is_file():
        parser.error(
            f"{args.out} holds a run ({args.out / 'latest.zip'}): pass --resume to continue it, or --force to "
            "start afresh over it"
        )
    if args.resume is not None:
        args.resume = Path(args.resume) if args.resume else args.out / "latest.zip"
        if not args.resume.is_file():
            parser.error(f"--resume: no checkpoint {args.resume}")
    for flag, source in (("--init", args.init), ("--resume", args.resume)):
        if source is not None:
            _check_source(parser, flag, source)
    settings = _settings(parser, args)
    if args.resume is not None:
        steps = _checkpoint_steps(parser, args.resume, args.out)
        if steps >= settings.total_steps:
            print(
                f"train.py: {args.out} is finished: {args.resume} is at {steps:,} of {settings.total_steps:,} "
                "steps; give a larger --total-steps to train on"
            )
            return
    evaluate = _evaluates(args)
    from objnav_env.training.ppo import train, write_json_atomically

    stopped = StopRequest()
    try:
        with stopped:
            args.out.mkdir(parents=True, exist_ok=True)
            write_json_atomically(args.out / OPTIONS_FILE, {"evaluate": evaluate})
            train(
                settings,
                args.out,
                init=args.init,
                resume=args.resume,
                progress=not args.no_progress,
                evaluate=evaluate,
            )
    except KeyboardInterrupt:  # every file was replaced atomically: the last checkpoint stands
        print(_stopped_line(args.out, stopped.signal_name), file=sys.stderr)
        raise SystemExit(stopped.exit_code) from None
    print(f"wrote {args.out}/latest.zip{_last_evaluation(args.out) if evaluate else ''}")


#: The run's own options that are not settings (``{"evaluate": bool}``), kept for ``--resume``.
OPTIONS_FILE = "train_options.json"


def _evaluates(args: argparse.Namespace) -> bool:
    """Whether the run evaluates: ``--no-eval`` / ``--eval``, else as the resumed run started."""
    if args.no_eval:
        return False
    if args.eval or args.resume is None:
        return True
    own = args.out / OPTIONS_FILE
    try:
        started = bool(json.loads(own.read_text()).get("evaluate", True)) if own.is_file() else True
    except (ValueError, AttributeError, OSError):
        started = True
    if not started:
        print(
            f"train.py: resuming {args.out} without val evaluations, as it started (--no-eval); "
            "--eval turns them on",
            file=sys.stderr,
        )
    return started


def _last_evaluation(out: Path) -> str:
    """``"; val SR x % (SPL y) at step N"`` from the run's curve, or "" without one."""
    try:
        point = json.loads((out / "curve.json").read_text())[-1]
        return f"; val SR {point['SR']:.1f} % (SPL {point['SPL']:.1f}) at step {point['steps']:,}"
    except (OSError, ValueError, IndexError, KeyError, TypeError):
        return ""


def _stopped_line(out: Path, signal_name: str) -> str:
    """The one line a stopped run prints: the checkpoint it goes on from, and the command."""
    latest = out / "latest.zip"
    if not latest.is_file():
        return f"train.py: stopped by {signal_name} before the first checkpoint; nothing to resume"
    try:
        from objnav_env.agents.ppo.policy import checkpoint_steps

        at = f" (step {checkpoint_steps(latest):,})"
    except (zipfile.BadZipFile, KeyError, ValueError, OSError):
        at = ""
    return (
        f"train.py: stopped by {signal_name}; {latest}{at} is the last checkpoint. "
        f"Go on with: python train.py --out {out} --resume"
    )


def _settings(parser: argparse.ArgumentParser, args: argparse.Namespace) -> PPOSettings:
    """The settings a run trains with: ``--config`` then the flags; a resumed run's own
    ``settings.json`` then the flags, a ``--config`` that contradicts it refused and every
    change a flag makes listed in a warning."""
    flags = {
        f.name: getattr(args, f.name)
        for f in fields(PPOSettings)
        if getattr(args, f.name) is not None
    }
    try:
        config = PPOSettings.load(args.config).to_dict() if args.config else {}
        own = args.out / "settings.json"
        if args.resume is None or not own.is_file():
            return PPOSettings.from_dict({**config, **flags})
        started = _plain(PPOSettings.load(own).to_dict())
    except (ValueError, OSError) as error:
        parser.error(str(error))
    if config:
        contradictions = differences(started, _plain(config))
        if contradictions:
            parser.error(
                f"--config {args.config} is not the settings {own} the run started with: it differs in "
                + "; ".join(line.replace("(this run:", "(--config:") for line in contradictions)
                + ". Drop --config to resume as the run started, or give the settings to change as flags"
            )
    changes = differences({k: started.get(k) for k in flags}, _plain(flags))
    if changes:
        print(
            f"train.py: warning: resuming {args.out} with changed settings: "
            + "; ".join(line.replace("(this run:", "(now:") for line in changes),
            file=sys.stderr,
        )
    try:
        return PPOSettings.from_dict({**started, **flags})
    except (ValueError, TypeError) as error:
        parser.error(str(error))


def _plain(values: dict) -> dict:
    """``values`` as JSON gives them back (tuples become lists), so that a setting read from a
    file compares equal to the same setting given as a flag."""
    return json.loads(json.dumps(values))


def _check_source(parser: argparse.ArgumentParser, flag: str, checkpoint: Path) -> None:
    """Refuse a checkpoint to start from that is unsafe to load (over its cap, or pickles
    holding more than data), before any env starts or file is written; for ``--init``, one
    that is no readable checkpoint too (``--resume`` names those with an earlier one to use)."""
    from objnav_env.agents.ppo.checkpoint import verify_checkpoint
    from objnav_env.core.limits import UnsafeInputError

    try:
        verify_checkpoint(checkpoint)
    except UnsafeInputError as error:
        parser.error(f"{flag}: {error}")
    except (zipfile.BadZipFile, KeyError, ValueError, TypeError, OSError) as error:
        if flag == "--init":
            parser.error(
                f"--init: {checkpoint} is not a readable checkpoint ({type(error).__name__}: {error})"
            )


def _checkpoint_steps(parser: argparse.ArgumentParser, checkpoint: Path, out: Path) -> int:
    """The steps a checkpoint was saved at; a file that is no readable checkpoint is named,
    with the run's (``out``'s) last checkpoint to resume from instead."""
    from objnav_env.agents.ppo.policy import checkpoint_steps

    try:
        return checkpoint_steps(checkpoint)
    except (zipfile.BadZipFile, KeyError, ValueError, TypeError, OSError) as error:
        earlier = sorted(
            (out / "checkpoints").glob("step_*.zip"),
            key=lambda path: int(path.stem.removeprefix("step_") or 0),
        )
        hint = (
            f"resume from an earlier one, e.g. --resume {earlier[-1]}"
            if earlier
            else "start afresh with --force"
        )
        parser.error(
            f"--resume: {checkpoint} is not a readable checkpoint ({type(error).__name__}: {error}); {hint}"
        )


if __name__ == "__main__":
    main()
