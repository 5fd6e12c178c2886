"""native_output_silenced drops what is written inside it and nothing around it."""

from __future__ import annotations

import subprocess
import sys


def test_output_around_the_block_survives_in_order():
    code = (
        "import os, sys\n"
        "from objnav_env.sim.quiet import native_output_silenced\n"
        "print('before', flush=False)\n"
        "with native_output_silenced((1, 2)):\n"
        "    os.write(1, b'native out\\n'); os.write(2, b'native err\\n'); print('python inside')\n"
        "print('after'); sys.stderr.write('err after\\n')\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert done.stdout == "before\nafter\n"
    assert done.stderr == "err after\n"


def test_an_exception_inside_is_reported_after_the_block():
    code = (
        "from objnav_env.sim.quiet import native_output_silenced\n"
        "with native_output_silenced((1, 2)):\n"
        "    raise RuntimeError('visible')\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=False, timeout=60
    )
    assert done.returncode != 0 and "RuntimeError: visible" in done.stderr
