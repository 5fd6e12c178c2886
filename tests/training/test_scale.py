"""The from-scratch recipe (direction head and curriculum) trains the same way on every vec env a
bigger run uses: SB3 workers in subprocesses on one machine, or Ray actors on a cluster."""

from __future__ import annotations

import json

import pytest

from helpers import DIRECTION_OPTIONS, TINY_DIRECTION
from objnav_env.agents.ppo.settings import PPOSettings

# Two workers and episodes of 12 steps, so that every worker ends episodes in 128 steps.
TINY_SCRATCH = {
    **TINY_DIRECTION,
    "n_envs": 2,
    "n_steps": 32,
    "eval_every": 1000,
    "env_options": {
        **DIRECTION_OPTIONS,
        "method": "ground_truth",
        "task": {"max_steps": 12},
        "width": 32,
        "height": 24,
        "scene_repeat": 2,
    },
}


@pytest.fixture
def vec_env_kind(request):
    """The vec env under test; the Ray case starts the local two-CPU cluster (`local_ray`)."""
    if request.param == "ray":
        request.getfixturevalue("local_ray")
    return request.param


@pytest.mark.parametrize(
    "vec_env_kind",
    # inline (the default) runs its second env in a worker process too; the other two cost ~1 min
    [
        "inline",
        pytest.param("subproc", marks=pytest.mark.slow),
        pytest.param("ray", marks=pytest.mark.slow),
    ],
    indirect=True,
)
def test_the_scratch_recipe_trains_on_every_vec_env(vec_env_kind, tmp_path):
    from objnav_env.training.ppo import train

    settings = PPOSettings.from_dict({**TINY_SCRATCH, "vec_env": vec_env_kind})
    model = train(settings, tmp_path, progress=False, evaluate=False)
    assert type(model).__name__ == "DirectionPPO" and model.num_timesteps == 128
    assert model.get_env().num_envs == 2
    state = json.loads((tmp_path / "latest.state.json").read_text())
    # episodes of 12 steps end in every worker, so the curriculum saw them all
    assert state["steps"] == 128 and len(state["direction"]["successes"]) >= 128 // 12 - 2
    assert json.loads((tmp_path / "settings.json").read_text())["vec_env"] == vec_env_kind
