import sys
from pathlib import Path

# Make tests/helpers.py importable as `helpers` from every test folder.
sys.path.insert(0, str(Path(__file__).parent))

import pytest  # noqa: E402 - after the sys.path line above, like the test modules' helpers import


@pytest.fixture(scope="module")
def local_ray():
    """A local two-CPU Ray for one test module (skipped where Ray is not installed)."""
    ray = pytest.importorskip("ray")
    from objnav_env.evaluation.distributed import init_ray

    init_ray(num_cpus=2)
    yield ray
    ray.shutdown()
