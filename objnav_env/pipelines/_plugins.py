"""``--plugin MODULE``: commands import the user's modules first, so that the parts they
register (methods, perception models, policies) can be named (docs/extending.md)."""

from __future__ import annotations

import argparse

from objnav_env.core.registry import import_plugin


def add_plugin_option(parser: argparse.ArgumentParser) -> None:
    """The ``--plugin`` option (repeatable); :func:`import_plugins` acts on it."""
    parser.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE",
        help="import this module or .py file first, so that the methods, perception models and "
        "policies it registers can be named (repeatable; docs/extending.md). It runs as code: "
        "load only plug-ins you trust",
    )


def import_plugins(argv: list[str] | None, prog: str) -> None:
    """Import the ``--plugin`` modules of ``argv`` before a parser lists the registered names."""
    early = argparse.ArgumentParser(add_help=False)
    early.add_argument("--plugin", action="append", default=[])
    for name in early.parse_known_args(argv)[0].plugin:
        try:
            import_plugin(name)
        except ValueError as error:
            raise SystemExit(f"{prog}: error: --plugin: {error}") from None
