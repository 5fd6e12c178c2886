"""Train PPO with rl_zoo3 on a registered ID, with the hyperparameters objnav_env ships.

The same as running rl_zoo3's command line yourself::

    python -m rl_zoo3.train --algo ppo --env ObjNav-v0 --gym-packages objnav_env \\
        --conf-file objnav_env.integrations.rl_zoo3 --vec-env subproc -n 100000 -f runs/zoo

rl_zoo3's evaluations report the success rate (``info["is_success"]``). Needs
``pip install -e ".[integrations]"``.

    python examples/09_rl_zoo3.py --steps 256 --out runs/examples/zoo
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="ObjNav-v0", choices=["ObjNav-v0", "ObjNavDiscrete-v0"])
    parser.add_argument("--steps", type=int, default=256)
    parser.add_argument("--out", type=Path, default=Path("runs/examples/zoo"))
    parser.add_argument(
        "--small",
        action="store_true",
        help="64x48 camera, one env, 20-step episodes (a smoke test)",
    )
    args = parser.parse_args()

    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", args.env,
        "--gym-packages", "objnav_env", "--conf-file", "objnav_env.integrations.rl_zoo3",
        "-n", str(args.steps), "-f", str(args.out), "--seed", "0",
        "--eval-freq", str(max(args.steps // 2, 1)), "--eval-episodes", "2",
    ]  # fmt: skip
    if args.small:
        command += ["--env-kwargs", "width:64", "height:48", "task:dict(max_steps=20)",
                    "--hyperparams", "n_envs:1", "n_steps:32", "batch_size:32"]  # fmt: skip
    subprocess.run(command, check=True)
    import numpy as np

    for evaluations in sorted(args.out.glob(f"ppo/{args.env}_*/evaluations.npz")):
        successes = np.load(evaluations)["successes"]
        print(
            f"{evaluations.parent.name}: success rate per evaluation {successes.mean(axis=1).round(2).tolist()}"
        )


if __name__ == "__main__":
    main()
