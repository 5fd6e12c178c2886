"""Train the PPO search agent on ground-truth semantics.

Examples:
    python train.py --out runs/ppo/gt --total-steps 200000
    python train.py --out runs/ppo/gt --init runs/ppo/bc.zip          # fine-tune an imitation warm start
    python train.py --out runs/ppo/gt --resume runs/ppo/gt/latest.zip  # continue a run
    python train.py --config agents/ppo/checkpoints/ppo_gt.json --out runs/ppo/again

Every field of ``objnav_env.agents.ppo.settings.PPOSettings`` is a flag (``--n-envs 2``,
``--learning-rate 1e-4``, ...); a ``--config`` JSON sets them first, flags override it.
TensorBoard logs go to ``OUT/tensorboard`` (``tensorboard --logdir OUT/tensorboard``).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import fields
from pathlib import Path

from objnav_env.agents.ppo.settings import PPOSettings


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Train the PPO agent (ground-truth perception by default).")
    parser.add_argument("--out", type=Path, required=True, help="run folder (checkpoints, curve, TensorBoard)")
    parser.add_argument("--config", type=Path, help="PPO settings JSON")
    parser.add_argument("--init", type=Path, help="start from this checkpoint's weights")
    parser.add_argument("--resume", type=Path, help="continue this checkpoint's run")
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
    if args.init and args.resume:
        parser.error("--init and --resume are exclusive")
    values = PPOSettings.load(args.config).to_dict() if args.config else {}
    values.update({f.name: getattr(args, f.name) for f in fields(PPOSettings) if getattr(args, f.name) is not None})
    try:
        settings = PPOSettings.from_dict(values)
    except ValueError as error:
        parser.error(str(error))
    from objnav_env.pipelines.train_ppo import train

    train(settings, args.out, init=args.init, resume=args.resume, progress=not args.no_progress, evaluate=not args.no_eval)
    print(f"wrote {args.out}/latest.zip")


if __name__ == "__main__":
    main()
