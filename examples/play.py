"""Drive the robot yourself: w forward, a / d turn (w+a, w+d curve). Needs pygame and a screen.

python examples/play.py                      # continuous actions, the robot stands when no key is down
python examples/play.py --discrete           # Habitat's discrete actions, one step per key press
"""

from __future__ import annotations

import argparse

import gymnasium as gym
from gymnasium.utils.play import play

import objnav_env  # noqa: F401


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--discrete", action="store_true")
    parser.add_argument("--perception", default="gt")
    parser.add_argument("--zoom", type=float, default=2.0)
    parser.add_argument(
        "--quit-after", type=int, help="stop after this many steps (for scripted runs)"
    )
    args = parser.parse_args()

    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        render_mode="rgb_array",
        perception=args.perception,
        action_type="discrete" if args.discrete else "continuous",
    )
    noop = env.unwrapped.actions.noop
    steps = 0

    def callback(previous, observation, action, reward, terminated, truncated, info) -> None:
        nonlocal steps
        steps += 1
        if terminated or truncated:
            print(f"{info['episode_id']}: success {info['success']:.0f}, SPL {info['spl']:.2f}")
        if args.quit_after is not None and steps >= args.quit_after:
            import pygame

            pygame.event.post(pygame.event.Event(pygame.QUIT))

    # Discrete actions have no "do nothing": wait for a key press between steps.
    play(
        env,
        zoom=args.zoom,
        fps=8,
        noop=0 if noop is None else noop,
        wait_on_player=noop is None,
        callback=callback,
        seed=0,
    )
    print(f"played {steps} steps")


if __name__ == "__main__":
    main()
