"""``--trust-checkpoint``: load PPO checkpoints with SB3's own unpickler (docs/reliability.md)."""

from __future__ import annotations

import argparse
import os

from objnav_env.core.limits import TRUST_CHECKPOINTS


def add_trust_option(parser: argparse.ArgumentParser) -> None:
    """The ``--trust-checkpoint`` flag; :func:`apply_trust` acts on it."""
    parser.add_argument(
        "--trust-checkpoint",
        action="store_true",
        help="load PPO checkpoints whose pickles hold more than data with SB3's own unpickler, "
        f"which runs what they hold (sets {TRUST_CHECKPOINTS}=1, so workers see it too); "
        "only for checkpoints from authors you trust",
    )


def apply_trust(args: argparse.Namespace) -> None:
    """With ``--trust-checkpoint``, trust checkpoints in this process and the workers it starts."""
    if getattr(args, "trust_checkpoint", False):
        os.environ[TRUST_CHECKPOINTS] = "1"
