"""The commands the README, the docs pages, the changelog and the Makefile quote, found by reading them.

``tests/test_documented_commands.py`` runs ``--help`` on every program found here and a tiny
real run of a few. ``python tests/documented_commands.py`` lists what it finds, one command a
line with the file and line it was read from.

What counts as a command:

- in a Markdown file, every line of a fenced shell block (```` ```bash ````, ```` ```sh ````,
  ```` ```console ```` or no language) and every inline code span that starts with ``python``,
  ``.venv/bin/python``, ``make`` or a ``scripts/*.sh`` path, after ``VAR=value`` prefixes;
  ``\\`` continuations are joined, ``# comments`` dropped, ``&&`` and ``;`` split commands;
- in the Makefile, every recipe line, with ``$(VAR)`` and ``$$var`` left as they are (only
  the program part of a command is run).

The left column of a ``| old | new |`` table (the renamed commands of CHANGELOG.md) names
commands that are gone on purpose: :func:`removed_programs` lists them apart.

Most commands import the whole stack (torch, scipy, trimesh, gymnasium, SB3) at import time, a
few seconds each on 2 cores. :func:`run_forked` pays that once: it imports the common
dependencies, then runs each command in a forked child, as ``python -m`` or ``python script.py``
would (``__main__``, ``sys.argv``, ``sys.path[0]``, the exit status, stdout and stderr).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import re
import runpy
import shlex
import signal
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Shell fences whose lines are commands (a ```python fence is code, not a command).
SHELL_FENCES = {"", "bash", "sh", "shell", "console"}
#: How a command line starts once ``VAR=value`` prefixes are dropped.
COMMAND_STARTS = ("python ", "python3 ", ".venv/bin/python ", "make ", "bash scripts/", "scripts/")
ENVIRONMENT_PREFIX = re.compile(r"^(?:[A-Z_][A-Z0-9_]*=\S*\s+)+")
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.MULTILINE | re.DOTALL)
#: An inline code span: may wrap onto the next line of its paragraph, never across a blank line.
INLINE_CODE = re.compile(r"`((?:[^`\n]|\n(?!\s*\n))+)`")
MAKE_TARGET = re.compile(r"^([A-Za-z][\w-]*):(?!=)", re.MULTILINE)
RENAMED_HEADER = re.compile(r"^\|\s*old\s*\|\s*new\s*\|\s*$", re.IGNORECASE)


@dataclass(frozen=True)
class Command:
    """One quoted command.

    Attributes:
        text: the command as quoted (continuations joined, comment and prefixes dropped).
        source: the file it was read from, relative to the repository root.
        line: the line number where it starts.
    """

    text: str
    source: str
    line: int

    @property
    def words(self) -> list[str]:
        """The command split like a shell would (quotes respected, braces left as they are)."""
        try:
            return shlex.split(self.text)
        except ValueError:  # an unbalanced quote in an abbreviated command
            return self.text.split()

    @property
    def program(self) -> tuple[str, ...] | None:
        """What runs, without its arguments: ``("-m", "module")`` or ``("script.py",)`` for a
        Python command, ``("make", target)`` for make, ``(script.sh,)`` for a shell script;
        None for a command this module does not run (``pip``, ``mkdir``, ``cp``...)."""
        words = self.words
        if not words:
            return None
        if words[0] in ("python", "python3", ".venv/bin/python"):
            if len(words) >= 3 and words[1] == "-m":
                return ("-m", words[2])
            if len(words) >= 2 and words[1].endswith(".py"):
                return (words[1],)
            return None
        if words[0] == "make" and len(words) >= 2 and not words[1].startswith("-"):
            return ("make", words[1])
        if words[0] == "bash" and len(words) >= 2 and words[1].endswith(".sh"):
            return (words[1],)
        if words[0].endswith(".sh"):
            return (words[0],)
        return None


def _strip_comment(line: str) -> str:
    """The line without a trailing ``# comment`` (a ``#`` after white space, outside quotes)."""
    quote = None
    for index, char in enumerate(line):
        if char in "'\"" and quote in (None, char):
            quote = None if quote == char else char
        elif char == "#" and quote is None and (index == 0 or line[index - 1].isspace()):
            return line[:index].rstrip()
    return line.rstrip()


def _split_commands(text: str) -> list[str]:
    """``a && b; c`` → ``[a, b, c]``, each without its ``VAR=value`` prefixes."""
    parts = re.split(r"\s*(?:&&|;|\|\|)\s*", text)
    return [ENVIRONMENT_PREFIX.sub("", part.strip()) for part in parts if part.strip()]


def _is_command(text: str) -> bool:
    return text.startswith(COMMAND_STARTS) or text in ("make",)


def _block_commands(block: str, source: str, first_line: int) -> list[Command]:
    commands = []
    pending, start = "", first_line
    for offset, raw in enumerate(block.splitlines()):
        line = _strip_comment(raw.strip().removeprefix("$ "))
        if not pending:
            start = first_line + offset
        if line.endswith("\\"):
            pending += line[:-1].strip() + " "
            continue
        text, pending = (pending + line).strip(), ""
        parts = _split_commands(text)
        commands += [Command(part, source, start) for part in parts if _is_command(part)]
    return commands


def markdown_commands(path: Path) -> list[Command]:
    """The commands quoted in one Markdown file (fenced shell blocks and inline code spans)."""
    text = path.read_text()
    source = str(path.relative_to(ROOT))
    commands = []
    for fence in FENCE.finditer(text):
        if fence.group(1).lower() in SHELL_FENCES:
            first_line = text.count("\n", 0, fence.start(2)) + 1
            commands += _block_commands(fence.group(2), source, first_line)
    prose = FENCE.sub(lambda match: "\n" * match.group(0).count("\n"), text)
    for span in INLINE_CODE.finditer(prose):
        number = prose.count("\n", 0, span.start()) + 1
        for part in _split_commands(" ".join(span.group(1).split())):
            if _is_command(part):
                commands.append(Command(part, source, number))
    return commands


def makefile_commands(path: Path) -> list[Command]:
    """The commands of the Makefile's recipes (tab-indented lines, ``\\`` continuations joined)."""
    source = str(path.relative_to(ROOT))
    commands = []
    lines = path.read_text().splitlines()
    pending, start = "", 0
    for number, raw in enumerate(lines, start=1):
        if not raw.startswith("\t") and not pending:
            continue
        line = raw.strip()
        if not pending:  # make's @ and - prefixes start a recipe line, not a continuation
            line, start = line.lstrip("@-"), number
        if line.endswith("\\"):
            pending += line[:-1].strip() + " "
            continue
        text, pending = (pending + line).strip(), ""
        # A shell loop's body holds the command: `for m in ...; do CMD || exit 1; done`.
        for part in _split_commands(text):
            part = re.sub(r"^(?:do|then|else)\s+", "", part)
            if _is_command(part):
                commands.append(Command(part, source, start))
    return commands


def make_targets(path: Path) -> set[str]:
    """The targets a Makefile defines."""
    return set(MAKE_TARGET.findall(path.read_text()))


def documents() -> list[Path]:
    """The files whose commands are checked: README.md, every docs page, CHANGELOG.md, the Makefile."""
    return [
        ROOT / "README.md",
        *sorted((ROOT / "docs").glob("*.md")),
        ROOT / "CHANGELOG.md",
        ROOT / "Makefile",
    ]


def documented_commands() -> list[Command]:
    """Every command quoted in :func:`documents`, in reading order."""
    found: list[Command] = []
    for path in documents():
        found += makefile_commands(path) if path.name == "Makefile" else markdown_commands(path)
    return found


def removed_commands(path: Path) -> list[Command]:
    """The left column of every ``| old | new |`` table in a Markdown file: commands the page
    says are gone."""
    source = str(path.relative_to(ROOT))
    removed, in_table = [], False
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if RENAMED_HEADER.match(line.strip()):
            in_table = True
            continue
        if not line.startswith("|"):
            in_table = False
        elif in_table:
            old = line.strip("|").split("|")[0]
            removed += [Command(span.strip(), source, number) for span in INLINE_CODE.findall(old)]
    return [command for command in removed if _is_command(command.text)]


def removed_programs() -> set[tuple[str, ...]]:
    """The programs the docs name as removed (:func:`removed_commands` of every page)."""
    pages = [path for path in documents() if path.suffix == ".md"]
    return {c.program for path in pages for c in removed_commands(path) if c.program}


def programs() -> dict[tuple[str, ...], list[Command]]:
    """Each program (see :attr:`Command.program`) and the commands that run it, without the
    programs the docs name as removed."""
    removed = removed_programs()
    grouped: dict[tuple[str, ...], list[Command]] = {}
    for command in documented_commands():
        if command.program is not None and command.program not in removed:
            grouped.setdefault(command.program, []).append(command)
    return grouped


#: Imported once before the forked runs: what nearly every command imports.
SHARED_IMPORTS = (
    "numpy",
    "scipy.optimize",
    "scipy.ndimage",
    "torch",
    "gymnasium",
    "stable_baselines3",
    "matplotlib",
    "trimesh",
    "objnav_env",
    "objnav_env.agents",
    "objnav_env.evaluation",
)


def _run_in_child(argv: list[str]) -> int:
    """Run ``python *argv`` in this (forked) process; returns the exit status."""
    if argv[0] == "-m":
        sys.argv = [argv[1], *argv[2:]]
        sys.path[0] = os.getcwd()
        run = lambda: runpy.run_module(argv[1], run_name="__main__", alter_sys=True)  # noqa: E731
    else:
        script = os.path.abspath(argv[0])
        sys.argv = [argv[0], *argv[1:]]
        sys.path[0] = os.path.dirname(script)
        run = lambda: runpy.run_path(script, run_name="__main__")  # noqa: E731
    try:
        run()
    except SystemExit as done:
        if done.code is None or isinstance(done.code, int):
            return done.code or 0
        print(done.code, file=sys.stderr)  # what the interpreter does with SystemExit("text")
        return 1
    except BaseException:  # noqa: BLE001 - report it as the interpreter would
        traceback.print_exc()
        return 1
    return 0


def run_forked(argvs: list[list[str]], timeout: float = 120.0) -> list[dict]:
    """Run each ``python *argv`` in a forked child of this process, one after the other.

    Args:
        argvs: the interpreter's arguments of each command (``["-m", "module", "--help"]``).
        timeout: seconds a command may take before it is killed (status -9).

    Returns:
        Per command: ``argv``, ``returncode``, ``output`` (stdout and stderr together) and
        ``seconds``.
    """
    for name in SHARED_IMPORTS:
        try:
            importlib.import_module(name)
        except ImportError:
            pass  # a command that needs it reports the error itself
    results = []
    for argv in argvs:
        with tempfile.TemporaryFile() as log:
            sys.stdout.flush()
            sys.stderr.flush()
            started = time.perf_counter()
            child = os.fork()
            if child == 0:  # the command
                os.dup2(log.fileno(), 1)
                os.dup2(log.fileno(), 2)
                status = _run_in_child(argv)
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(status)
            deadline = started + timeout
            done = os.waitpid(child, os.WNOHANG)
            while done[0] == 0 and time.perf_counter() < deadline:
                time.sleep(0.02)
                done = os.waitpid(child, os.WNOHANG)
            if done[0] == 0:
                os.kill(child, signal.SIGKILL)
                done = os.waitpid(child, 0)
            log.seek(0)
            results.append(
                {
                    "argv": argv,
                    "returncode": os.waitstatus_to_exitcode(done[1]),
                    "output": log.read().decode(errors="replace"),
                    "seconds": round(time.perf_counter() - started, 2),
                }
            )
    return results


def main(argv: list[str] | None = None) -> None:
    """Print the documented commands (or, with ``--programs``, the programs they run)."""
    parser = argparse.ArgumentParser(
        description="List the commands the README, docs and Makefile quote."
    )
    parser.add_argument(
        "--programs", action="store_true", help="one line per program, with how often it is quoted"
    )
    parser.add_argument(
        "--run-forked",
        action="store_true",
        help="read a JSON list of argument lists on stdin, run each (see run_forked), "
        "print the results as JSON",
    )
    args = parser.parse_args(argv)
    if args.run_forked:
        results = run_forked(json.load(sys.stdin))
        sys.stdout.write(json.dumps(results))
        return
    if args.programs:
        for program, commands in programs().items():
            first = commands[0]
            print(f"{' '.join(program):60s} {len(commands):3d}  first: {first.source}:{first.line}")
        return
    for command in documented_commands():
        print(f"{command.source}:{command.line}: {command.text}")


if __name__ == "__main__":
    main()
