#!/usr/bin/env bash
# Create .venv (if missing) and install objnav_env with its test extra.
# torch is installed first as the CPU build: a bare `torch` requirement on a clean
# machine would otherwise pull a multi-GB CUDA build.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
. .venv/bin/activate
python -m pip install --quiet --upgrade pip >/dev/null 2>&1 || true
if ! python -c "import torch" >/dev/null 2>&1; then
    # Prefer the local CPU wheel (pip's configured find-links); else PyTorch's CPU index.
    python -m pip install --quiet "torch==2.13.0" \
        || python -m pip install --quiet torch --index-url https://download.pytorch.org/whl/cpu
fi
# Extras: the test tools, Ray (the suite checks the distributed runs on a local Ray) and the
# other RL libraries whose recipes the suite runs (torchrl, tianshou, rl_zoo3, RLlib).
python -m pip install --quiet -e ".[${EXTRAS:-test,ray,integrations,rllib}]"
