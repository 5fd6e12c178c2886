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
from dataclasses import fields
from pathlib import Path

from objnav_env.agents.ppo.settings import PPOSettings


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description="Train the PPO agent (ground-truth perception by default)."
    )
    parser.add_argument(
        "--out", type=Path, required=True, help="run folder (checkpoints, curve, TensorBoard)"
    )
    parser.add_argument("--config", type=Path, help="PPO settings JSON")
    parser.add_argument("--init", type=Path, help="start from this checkpoint's weights")
    parser.add_argument(
        "--resume",
        nargs="?",
        const="",
        help="continue the run from this checkpoint (default OUT/latest.zip)",
    )
    parser.add_argument("--no-eval", action="store_true", help="skip the periodic val evaluations")
    parser.add_argument("--no-progress", action="store_true")
    defaults = PPOSettings()
    for f in fields(PPOSettings):
        value = getattr(defaults, f.name)
        flag = "--" + f.name.replace("_", "-")
        if isinstance(value, (dict, tuple)):
            parser.add_argument(flag, type=json.loads, help=f"JSON (default {json.dumps(value)})")
        else:
            parser.add_argument(flag, type=type(value), help=f"default {value}")
    args = parser.parse_args(argv)
    if args.init and args.resume is not None:
        parser.error("--init and --resume are exclusive")
    if args.resume is not None:
        args.resume = Path(args.resume) if args.resume else args.out / "latest.zip"
    if args.resume is not None and not args.resume.is_file():
        parser.error(f"--resume: no checkpoint {args.resume}")
    values = PPOSettings.load(args.config).to_dict() if args.config else {}
    if args.resume is not None and not args.config and (args.out / "settings.json").is_file():
        values = PPOSettings.load(args.out / "settings.json").to_dict()  # the run's own settings
    values.update(
        {
            f.name: getattr(args, f.name)
            for f in fields(PPOSettings)
            if getattr(args, f.name) is not None
        }
    )
    try:
        settings = PPOSettings.from_dict(values)
    except ValueError as error:
        parser.error(str(error))
    from objnav_env.training.ppo import train

    train(
        settings,
        args.out,
        init=args.init,
        resume=args.resume,
        progress=not args.no_progress,
        evaluate=not args.no_eval,
    )
    print(f"wrote {args.out}/latest.zip")


if __name__ == "__main__":
    main()
