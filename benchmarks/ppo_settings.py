"""PPO training speed of the recipes the research needs, each beside the shipped one, in one run.

``python benchmarks/ppo_settings.py`` trains ``agents/ppo/scratch.json`` (the ``ppo_scratch``
recipe: 2 envs, 32-px crops) and variants of it for a fixed number of steps each and prints
env steps per second of the whole loop (rollouts and updates, wall clock, after an untimed
warm-up rollout) and each variant's ratio to the shipped recipe measured in the same run:

- ``128px``: the released config's crop size (``ego_maps.pixels`` 128), the same extractor;
- ``128px_patch4``: 128-px crops with a 4×4 stride-4 patch stem (``stem_stride`` 4);
- ``seg_rgbd``: ``perception`` ``seg_rgbd`` and ``method`` ``weighted_averaging`` in the
  loop (32-px crops);
- ``noisy_random``: the domain-randomised parametric model (``agents/ppo/loop_random.json``'s
  perception) with weighted averaging in the loop (32-px crops).

``--only NAME,...`` runs some of them; ``--steps`` sets the timed steps per setting;
``--quick`` runs every setting for a few dozen steps with tiny rollouts and one env (a smoke
test).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from ppo_throughput import QUICK_BATCH, QUICK_ROLLOUT, QUICK_STEPS, steps_per_second

from objnav_env.agents.ppo.settings import PPOSettings

RECIPE = Path(__file__).resolve().parents[1] / "agents" / "ppo" / "scratch.json"


def variants(base: PPOSettings) -> dict[str, PPOSettings]:
    """The settings measured, by name: the shipped recipe first."""

    def with_options(**changes: object) -> dict:
        options = json.loads(json.dumps(base.env_options))
        for key, value in changes.items():
            if isinstance(value, dict):
                options.setdefault(key, {}).update(value)
            else:
                options[key] = value
        return options

    return {
        "scratch": base,
        "128px": replace(base, env_options=with_options(ego_maps={"pixels": 128})),
        "128px_patch4": replace(
            base, env_options=with_options(ego_maps={"pixels": 128}), stem_stride=4
        ),
        "seg_rgbd": replace(
            base,
            env_options=with_options(perception="seg_rgbd", method="weighted_averaging"),
        ),
        "noisy_random": replace(
            base,
            env_options=with_options(perception="noisy_random", method="weighted_averaging"),
        ),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2048, help="timed env steps per setting")
    parser.add_argument("--only", help="comma-separated setting names (default: all)")
    parser.add_argument("--quick", action="store_true", help="a few dozen steps per setting")
    args = parser.parse_args()
    base = PPOSettings.load(RECIPE)
    if args.quick:
        # one env in this process: the same settings' code paths without a worker spawn each
        # (the 2-env workers are smoke-tested by ppo_throughput.py --quick)
        base = replace(base, n_envs=1, n_steps=QUICK_ROLLOUT, batch_size=QUICK_BATCH, n_epochs=1)
        args.steps = QUICK_STEPS
    chosen = variants(base)
    if args.only:
        names = [name.strip() for name in args.only.split(",")]
        unknown = sorted(set(names) - set(chosen))
        if unknown:
            parser.error(f"unknown settings {unknown}; known: {', '.join(chosen)}")
        chosen = {name: chosen[name] for name in ["scratch", *names] if name in chosen}
    rates = {}
    for name, settings in chosen.items():
        rates[name] = steps_per_second(settings, args.steps)
        print(f"{name}: {rates[name]:.1f} PPO steps/s", flush=True)
    for name, rate in rates.items():
        if name != "scratch":
            print(f"{name} / scratch: {rate / rates['scratch']:.2f}")


if __name__ == "__main__":
    main()
