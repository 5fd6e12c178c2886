"""Every registered policy is a :class:`Policy` with documented hooks; evaluation reads them
without building the policy."""

from __future__ import annotations

import pytest

import evaluate
from objnav_env.agents import POLICIES, Policy


@pytest.mark.parametrize("name", POLICIES.names())
def test_every_registered_policy_has_the_documented_hooks(name):
    policy = POLICIES.get(name)
    assert isinstance(policy, type) and issubclass(policy, Policy)
    assert isinstance(policy.env_options(), dict)
    assert isinstance(policy.checkpoint_for("seg_rgbd", "weighted_averaging", "shortest_path"), str)
    assert policy.protocol in ("until_found", "arrival") and (
        policy.protocol != "arrival" or policy.knows_arrival
    )
    assert bool(policy.checkpoint_kind) == bool(
        policy.checkpoint_for("gt", "ground_truth", "shortest_path")
    )


def test_only_policy_subclasses_register():
    with pytest.raises(TypeError, match="subclass of objnav_env.agents.base.Policy"):
        POLICIES.register("_not_a_policy")(lambda env: None)
    assert "_not_a_policy" not in POLICIES


def test_the_defaults_of_a_minimal_policy():
    class Still(Policy):
        def act(self, observation):
            return None

    still = Still()
    assert (
        still.episode_summary() == {}
        and Still.env_options(checkpoint="x") == {}
        and still.reset() is None
    )
    with pytest.raises(NotImplementedError, match="arrived"):
        still.arrived()
    with pytest.raises(NotImplementedError, match="act"):
        Policy().act({})


def test_checkpoint_for_a_policy_without_one_names_those_that_take_one(capsys):
    with pytest.raises(SystemExit):
        evaluate.main(["--policy", "shortest_path", "--checkpoint", "x.zip", "--episodes", "1"])
    message = capsys.readouterr().err
    assert "--policy shortest_path takes no --checkpoint" in message
    assert "ppo (PPO checkpoint" in message and "frontier_found (found model" in message
