"""Miniworld's step rate, the peer our env's step rate is compared with.

``python benchmarks/miniworld_peer.py`` times ``env.step`` of Miniworld's
``MiniWorld-FourRooms-v0`` (first-person RGB observations, here 160x120 like ``ObjNav-v0``)
under seeded random actions and prints milliseconds per step and steps per second. Episode
ends reset the env outside the timing (our env is timed without resets too).

Miniworld draws with pyglet; it runs headless here (``pyglet.options["headless"] = True``
before Miniworld is imported: an EGL pbuffer, Mesa's llvmpipe on a CPU), so no display is
needed. It is the optional ``peer`` extra: ``pip install -e ".[peer]"``.

``benchmarks/performance.py`` interleaves Miniworld's steps with its own in chunks
(:class:`PeerProcess`): Miniworld runs in a child process of its own, since pyglet makes its
GL context current on every frame, which would leave another renderer's context in the same
process drawing into the wrong one.

``--quick`` times a few steps (a smoke test; the same code paths).
"""

from __future__ import annotations

import argparse
import importlib.util
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

#: The peer env and its default observation size, pixels (``ObjNav-v0``'s camera).
PEER_ID = "MiniWorld-FourRooms-v0"
WIDTH, HEIGHT = 160, 120
#: Timed steps of ``--quick``.
QUICK_STEPS = 20
#: Marks the worker's protocol lines on its stdout (Miniworld and pyglet print there too).
_MARK = "MINIWORLD_PEER"


class PeerError(RuntimeError):
    """Miniworld could not be imported or run (the message says why)."""


def problem() -> str | None:
    """Why Miniworld cannot be used here (None: it is installed); does not import it."""
    for module in ("miniworld", "pyglet"):
        if importlib.util.find_spec(module) is None:
            return f"{module} is not installed (the optional peer extra: pip install -e '.[peer]')"
    return None


def make_env(width: int = WIDTH, height: int = HEIGHT, env_id: str = PEER_ID) -> Any:
    """A headless Miniworld env with ``width`` x ``height`` pixel observations.

    Sets ``pyglet.options["headless"]`` before importing Miniworld (which registers its IDs);
    in a process that already opened a pyglet window, that comes too late.

    Raises:
        PeerError: Miniworld is not installed.
    """
    reason = problem()
    if reason is not None:
        raise PeerError(reason)
    import pyglet

    pyglet.options["headless"] = True
    import gymnasium as gym
    import miniworld  # noqa: F401  (registers the MiniWorld-* IDs)

    return gym.make(env_id, obs_width=width, obs_height=height)


class StepTimer:
    """Steps one Miniworld env under seeded random actions and times the steps.

    Args:
        env: a Miniworld env (see :func:`make_env`).
        seed: seeds the first reset and the action draws.
    """

    def __init__(self, env: Any, seed: int = 0) -> None:
        self.env = env
        env.reset(seed=seed)
        env.action_space.seed(seed)
        self.steps(1)  # warm-up (first-frame allocations, shader and texture uploads)

    def steps(self, count: int) -> float:
        """Take ``count`` steps; returns their seconds (resets at episode ends excluded)."""
        env, elapsed = self.env, 0.0
        for _ in range(count):
            action = env.action_space.sample()
            started = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(action)
            elapsed += time.perf_counter() - started
            if terminated or truncated:
                env.reset()
        return elapsed


def steps_per_second(
    steps: int = 500, width: int = WIDTH, height: int = HEIGHT, seed: int = 0
) -> float:
    """Miniworld ``FourRooms`` env steps per second, in this process.

    Args:
        steps: timed steps.
        width: observation width, pixels.
        height: observation height, pixels.
        seed: seeds the resets and the actions.

    Raises:
        PeerError: Miniworld is not installed.
    """
    env = make_env(width, height)
    try:
        return steps / StepTimer(env, seed).steps(steps)
    finally:
        env.close()


class PeerProcess:
    """Miniworld stepping in a child process, timed chunk by chunk on request, so that a
    caller can interleave its own timings with Miniworld's (machine drifts hit both).

    Only the steps are timed, inside the child; the request and reply are not.

    Args:
        width: observation width, pixels.
        height: observation height, pixels.
        seed: seeds the resets and the actions.
        timeout: seconds to wait for the child to start or to answer one request.

    Raises:
        PeerError: Miniworld is not installed, or the child failed (the message has the end of
            its output).
    """

    def __init__(
        self, width: int = WIDTH, height: int = HEIGHT, seed: int = 0, timeout: float = 120.0
    ) -> None:
        reason = problem()
        if reason is not None:
            raise PeerError(reason)
        self.timeout = timeout
        self._tail: list[str] = []
        self._lines: queue.Queue[str | None] = queue.Queue()
        command = [
            sys.executable,
            str(Path(__file__).resolve()),
            "--worker",
            "--width",
            str(width),
            "--height",
            str(height),
            "--seed",
            str(seed),
        ]
        self._process = subprocess.Popen(
            command,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
        )
        threading.Thread(target=self._read, daemon=True).start()
        try:
            self._answer()  # "ready"
        except PeerError:
            self.close()
            raise

    def _read(self) -> None:
        assert self._process.stdout is not None
        for line in self._process.stdout:
            self._lines.put(line.rstrip("\n"))
        self._lines.put(None)

    def _answer(self) -> str:
        """The next protocol line's payload; other lines are kept for error messages."""
        deadline = time.monotonic() + self.timeout
        while True:
            try:
                line = self._lines.get(timeout=max(deadline - time.monotonic(), 0.0))
            except queue.Empty:
                waited = f"the Miniworld worker did not answer in {self.timeout:.0f} s"
                raise PeerError(f"{waited}: {self._said()}") from None
            if line is None:
                raise PeerError(f"the Miniworld worker exited: {self._said()}")
            if line.startswith(_MARK + " "):
                return line[len(_MARK) + 1 :]
            self._tail = [*self._tail[-19:], line]

    def _said(self) -> str:
        return " | ".join(self._tail[-8:]) or "(no output)"

    def seconds(self, steps: int) -> float:
        """Take ``steps`` Miniworld steps in the child; returns their seconds."""
        if self._process.poll() is not None or self._process.stdin is None:
            raise PeerError(f"the Miniworld worker has exited: {self._said()}")
        self._process.stdin.write(f"{int(steps)}\n")
        self._process.stdin.flush()
        return float(self._answer())

    def close(self) -> None:
        """Stop the child; safe to call twice."""
        process = self._process
        if process.poll() is None:
            try:
                assert process.stdin is not None
                process.stdin.close()  # EOF: the worker closes its env and exits
                process.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                process.kill()
                process.wait()

    def __enter__(self) -> PeerProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _serve(width: int, height: int, seed: int) -> None:
    """The child of :class:`PeerProcess`: answer each stdin line ``N`` with the seconds of N steps."""
    env = make_env(width, height)
    timer = StepTimer(env, seed)
    print(_MARK, "ready", flush=True)
    for line in sys.stdin:
        if line.strip():
            print(_MARK, repr(timer.steps(int(line))), flush=True)
    env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500, help="timed env steps")
    parser.add_argument("--width", type=int, default=WIDTH, help="observation width, pixels")
    parser.add_argument("--height", type=int, default=HEIGHT, help="observation height, pixels")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_STEPS} steps (a smoke test)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        _serve(args.width, args.height, args.seed)
        return
    steps = QUICK_STEPS if args.quick else args.steps
    try:
        rate = steps_per_second(steps, args.width, args.height, args.seed)
    except PeerError as error:
        sys.exit(f"miniworld_peer: {error}")
    print(
        f"{PEER_ID} at {args.width}x{args.height}, headless (pyglet over EGL), {steps} random steps"
    )
    print(f"{'measure':24s} {'value':>9s} unit")
    print(f"{'env.step':24s} {1e3 / rate:9.3f} ms")
    print(f"{'env steps per second':24s} {rate:9.1f} steps/s")


if __name__ == "__main__":
    main()
