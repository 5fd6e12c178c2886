"""A method's search space lives on its params dataclass, and the tuner reads it there."""

from __future__ import annotations

from dataclasses import dataclass, replace

import pytest

from objnav_env.mapping.methods.base import METHODS, search_space_of, tunable
from objnav_env.mapping.methods.configs import MethodConfig
from objnav_env.pipelines.tune_methods import search_space


@pytest.mark.parametrize("name", METHODS.names())
def test_every_bound_of_a_search_space_is_a_valid_value(name):
    params_type = METHODS.get(name).params_type
    default = params_type()
    for field, (kind, low, high) in search_space_of(params_type).items():
        assert kind in ("int", "float") and low < high and low <= getattr(default, field) <= high
        for bound in (low, high):
            replace(default, **{field: int(bound) if kind == "int" else float(bound)})  # validates


def test_the_tuner_reads_the_params_and_drops_switched_off_parameters():
    assert search_space(MethodConfig.parse("hits_views"))["min_views"] == ("int", 1, 15)
    assert search_space(MethodConfig.parse("log_odds"))["max_uncertainty"] == ("float", 0.01, 0.95)
    assert search_space(MethodConfig.parse("averaging/no_uncertainty_found")) == {}

    @dataclass(frozen=True)
    class NewParams:
        radius: float = tunable(1.0, 0.5, 2.0)
        steps: int = tunable(3, 1, 9)
        fixed: float = 0.1

    assert search_space_of(NewParams) == {"radius": ("float", 0.5, 2.0), "steps": ("int", 1, 9)}
    assert NewParams().radius == 1.0


def test_a_damaged_profile_names_the_command_that_rebuilds_it_by_profile(tmp_path):
    """The mapping layer names the tuning profile, not the agent that tunes it (the pipeline
    knows that: tune_methods.TUNED_WITH)."""
    import pytest

    from objnav_env.mapping.methods.configs import MethodConfig, tuned_params
    from objnav_env.pipelines.tune_methods import TUNED_WITH

    (tmp_path / "seg_rgbd.search.json").write_text("{oops")
    with pytest.raises(ValueError) as error:
        tuned_params("seg_rgbd", MethodConfig("averaging"), folder=tmp_path, tuning="search")
    message = str(error.value)
    assert "tune_methods --perception seg_rgbd --tuning search --update-shipped" in message
    assert "--policy" not in message
    assert TUNED_WITH["search"] == ("frontier_verify", None)
