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
# Extras: the test tools, Ray (the suite checks the distributed runs on a local Ray), the
# other RL libraries whose recipes the suite runs (torchrl, tianshou, rl_zoo3, RLlib) and
# Rerun (the recordings, read back by the tests).
# EXTRAS= (empty, as `make eval` sets it) installs the package alone: enough to evaluate.
EXTRAS=${EXTRAS-test,ray,integrations,rllib,viewer}
if [ -n "$EXTRAS" ]; then
    python -m pip install --quiet -e ".[$EXTRAS]"
else
    python -m pip install --quiet -e .
fi
# renderer="gl" needs an EGL driver (Mesa's llvmpipe renders on the CPU). Without one the envs
# fall back to TinyRenderer (about 4x slower); install it where we can, else say what is missing.
gl_problem() { python -c "from objnav_env.sim.gl_renderer import gl_problem; p = gl_problem(); print(p or '')"; }
problem=$(gl_problem)
if [ -n "$problem" ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: no OpenGL context yet; installing Mesa's EGL (libegl1 libegl-mesa0 libgl1-mesa-dri)"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri) >/dev/null 2>&1 || true
    problem=$(gl_problem)
fi
if [ -n "$problem" ]; then
    echo "setup: WARNING: renderer='gl' is unavailable, envs will use TinyRenderer: $problem" >&2
else
    python -c "import moderngl; c = moderngl.create_context(standalone=True, backend='egl'); print('setup: renderer gl on', c.info['GL_RENDERER'])"
fi
