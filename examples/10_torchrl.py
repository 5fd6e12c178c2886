"""The env in torchrl: ``GymEnv`` by ID, its specs checked, and a ``ParallelEnv`` rollout.

``torchrl.envs.GymEnv("objnav_env:ObjNav-v0")`` works as it is (torchrl's ``frameskip`` is
dropped because the env rejects it with a ``TypeError``); ``objnav_env.integrations.torchrl``
adds an info reader with specs, so ``spl``, ``is_success``, ``pose`` ... are in the
tensordicts. Needs ``pip install -e ".[integrations]"``.

    python examples/10_torchrl.py --workers 2 --steps 20
"""

from __future__ import annotations

import argparse
from functools import partial

from torchrl.envs import GymEnv, ParallelEnv
from torchrl.envs.utils import check_env_specs

from objnav_env.integrations.torchrl import make_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument(
        "--small", action="store_true", help="32x24 camera, 10-step episodes (a smoke test)"
    )
    args = parser.parse_args()
    options = (
        {"width": 32, "height": 24, "task": {"max_steps": 10}, "max_episode_steps": 10}
        if args.small
        else {}
    )

    check_env_specs(GymEnv("objnav_env:ObjNav-v0", **options))  # torchrl's own wrapper, untouched
    env = make_env("ObjNav-v0", **options)
    check_env_specs(env)
    rollout = env.rollout(args.steps, break_when_any_done=False)
    done = rollout["next", "done"].squeeze(-1)
    print(
        f"{args.steps} steps, {int(done.sum())} episode ends; SPL at the ends: {rollout['next', 'spl'][done].tolist()}"
    )

    parallel = ParallelEnv(args.workers, partial(make_env, "ObjNav-v0", **options))
    batch = parallel.rollout(args.steps, break_when_any_done=False)
    print(
        f"ParallelEnv({args.workers}): rgb {tuple(batch['rgb'].shape)}, is_success {tuple(batch['next', 'is_success'].shape)}"
    )
    parallel.close()


if __name__ == "__main__":
    main()
