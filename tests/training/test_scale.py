"""The from-scratch recipe (direction head and curriculum) trains the same way on every vec env a
bigger run uses: SB3 workers in subprocesses on one machine, or Ray actors on a cluster."""

from __future__ import annotations

import json

import pytest

from objnav_env.agents.ppo.settings import PPOSettings

TINY_SCRATCH = {
    "n_envs": 2,
    "total_steps": 128,
    "n_steps": 32,
    "batch_size": 32,
    "n_epochs": 1,
    "checkpoint_every": 64,
    "eval_every": 1000,
    "env_options": {
        "perception": "gt",
        "aggregator": "ground_truth",
        "ego_maps": {"pixels": 16, "direction_bins": 12},
        "task": {"max_steps": 12},
        "width": 32,
        "height": 24,
        "scene_repeat": 2,
    },
    "aux_coef": 0.1,
    "direction_curriculum": {"min_episodes": 1, "min_episodes_between": 1, "success_rate": 0.0},
}


@pytest.fixture
def vec_env_kind(request):
    """The vec env under test; Ray gets a local two-CPU cluster for the test's length."""
    kind = request.param
    if kind != "ray":
        yield kind
        return
    ray = pytest.importorskip("ray")
    from objnav_env.evaluation.distributed import init_ray

    init_ray(num_cpus=2)
    yield kind
    ray.shutdown()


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
