"""Run a command and print the CPU time it and its children used (user + sys) beside its wall
time: the test suite's budget is CPU minutes, which vary less between these machines than wall
time does.

    python scripts/cpu_time.py --budget-min 12 -- make test

Exits with the command's status. Over ``--budget-min``, it says so on the last line (the status
stays the command's: a slow machine is reported, not failed).
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import time


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--budget-min", type=float, help="CPU minutes the command should stay within"
    )
    parser.add_argument("--label", default="command", help="what to call it on the line printed")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- then the command")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("give the command after --")
    started = time.monotonic()
    status = subprocess.run(command, check=False).returncode
    wall = time.monotonic() - started
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = used.ru_utime + used.ru_stime
    line = (
        f"{args.label}: {cpu / 60:.1f} CPU-min (user {used.ru_utime / 60:.1f} + sys "
        f"{used.ru_stime / 60:.1f}), wall {wall / 60:.1f} min, exit status {status}"
    )
    if args.budget_min is not None:
        verdict = "within" if cpu / 60 <= args.budget_min else "OVER"
        line += f"; {verdict} the budget of {args.budget_min:g} CPU-min"
    print(line, flush=True)
    return status


if __name__ == "__main__":
    sys.exit(main())
