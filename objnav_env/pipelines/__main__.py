"""``python -m objnav_env.pipelines``: list the offline commands and what each does."""

from __future__ import annotations

import ast
from pathlib import Path

from objnav_env.pipelines._parser import CommandParser

HERE = Path(__file__).parent


def commands() -> dict[str, str]:
    """Command module name → the first line of its docstring, for every command here."""
    found = {}
    for path in sorted(HERE.glob("*.py")):
        if path.stem.startswith("_"):
            continue
        tree = ast.parse(path.read_text())
        defines_main = any(
            isinstance(node, ast.FunctionDef) and node.name == "main" for node in tree.body
        )
        if defines_main:
            found[path.stem] = (ast.get_docstring(tree) or "").strip().splitlines()[0]
    return found


def main(argv: list[str] | None = None) -> None:
    """Print every command with its summary."""
    parser = CommandParser(
        prog="python -m objnav_env.pipelines",
        description="List the offline commands and what each does.",
    )
    parser.parse_args(argv)
    print("Offline commands (python -m objnav_env.pipelines.<name> --help):\n")
    for name, summary in commands().items():
        print(f"  {name:22s} {summary}")


if __name__ == "__main__":
    main()
