"""Every impossible or inconsistent configuration is refused at ``gymnasium.make`` with a
message that says what is allowed."""

from __future__ import annotations

import math

import gymnasium as gym
import pytest

import objnav_env  # noqa: F401

SMALL = {"split": "val", "width": 32, "height": 24}

# (case id, make kwargs, a regex the message must match)
BAD_CONFIGS: list[tuple[str, dict, str]] = [
    ("option_typo", {"perceptoin": "gt"}, "did you mean 'perception'.*known: split, perception"),
    (
        "unknown_perception",
        {"perception": "segformer"},
        "known: detector, detector_indomain, gt, noisy, noisy_random, seg_rgb, seg_rgb_indomain, seg_rgbd, seg_rgbd_fov58, seg_rgbd_indomain",
    ),
    ("perception_not_string", {"perception": 3}, "known: detector, detector_indomain, gt"),
    (
        "unknown_method",
        {"method": "median"},
        "known: averaging, ground_truth, hits_views, hits_views_released, latest",
    ),
    ("method_typo", {"method": "log_odd"}, "did you mean 'log_odds'"),
    (
        "unknown_observation",
        {"observation": "maps"},
        "did you mean 'ego_maps'.*known: camera, .*ego_maps",
    ),
    ("unknown_action_type", {"action_type": "joystick"}, "known: continuous, discrete"),
    ("unknown_split", {"split": "holdout"}, "known: train, val, test"),
    ("unknown_renderer", {"renderer": "opengl"}, "known: auto, gl, tiny, egl"),
    ("tiny_resolution", {"width": 2}, "resolution"),
    ("huge_resolution", {"width": 10_000}, "resolution"),
    ("fractional_width", {"width": 64.5}, "width must be an integer"),
    ("string_height", {"height": "48"}, "height must be an integer"),
    ("zero_cell_size", {"cell_size": 0.0}, r"cell_size must be in \[0.005, 0.5\]"),
    ("nan_cell_size", {"cell_size": math.nan}, r"cell_size must be in \[0.005, 0.5\]"),
    ("string_cell_size", {"cell_size": "5cm"}, "cell_size must be a number of metres"),
    ("huge_nav_cell_size", {"nav_cell_size": 1.0}, r"nav_cell_size must be in \[0.01, 0.2\]"),
    ("calibrated_not_bool", {"calibrated": "yes"}, "calibrated must be True or False"),
    ("culling_not_bool", {"culling": 1}, "culling must be True or False"),
    ("unknown_height_cut", {"projection": {"height_cut": "pixels"}}, "known: points, cells"),
    ("projection_typo", {"projection": {"height": "cells"}}, "unknown projection option 'height'"),
    (
        "probabilities_for_label_only_perception",
        {"perception": "detector", "method": "averaging"},
        "needs class probabilities.*label-only methods: hits_views, hits_views_released, latest, skill_fusion, skill_fusion_released",
    ),
    (
        "uncertainty_switch_on_a_method_without_it",
        {"method": "latest", "uncertainty_found": True},
        "uncertainty_found",
    ),
    (
        "unknown_method_parameter",
        {"perception": "noisy", "method": "averaging", "method_params": {"treshold": 0.5}},
        "known",
    ),
    (
        "out_of_range_method_parameter",
        {"method": "hits_views", "method_params": {"min_ratio": 7.0}},
        "min_ratio",
    ),
    (
        "method_params_not_dict",
        {"method_params": [0.5]},
        "method_params must be a dict",
    ),
    (
        "unknown_tuning",
        {"tuning": "greedy"},
        "unknown tuning 'greedy'; known: shortest_path, search",
    ),
    (
        "belief_with_uncertainty",
        {"observation": "ego_maps", "ego_maps": {"belief": True, "uncertainty": True}},
        "belief maps always carry the uncertainty",
    ),
    (
        "unknown_target_layer",
        {"observation": "ego_maps", "ego_maps": {"target_layer": "confident"}},
        r"target_layer must be one of \('mapped', 'accepted'\), got 'confident'",
    ),
    (
        "belief_with_target_layer",
        {"observation": "ego_maps", "ego_maps": {"belief": True, "target_layer": "accepted"}},
        "leave target_layer='mapped'",
    ),
    ("unknown_task_option", {"task": {"max_step": 10}}, "unknown task option.*max_steps"),
    ("zero_max_steps", {"task": {"max_steps": 0}}, "max_steps"),
    ("task_not_dict", {"task": "fast"}, "task must be a TaskConfig or a dict"),
    ("unknown_camera_option", {"camera": {"fov": 90}}, "unknown camera option.*hfov_deg"),
    ("negative_robot_radius", {"robot": {"radius": -0.1}}, "radius"),
    ("unknown_ego_maps_option", {"ego_maps": {"crop": 3}}, "unknown ego_maps option"),
    ("missing_dataset_dir", {"dataset_dir": "/nonexistent/scenes"}, "episode file not found"),
    ("unknown_render_mode", {"render_mode": "human3d"}, "render_mode"),
    # Wrong types deep in the nested options: the option, what it expects and what it got.
    (
        "string_max_steps",
        {"task": {"max_steps": "100"}},
        r"TaskConfig.max_steps must be an int >= 1, got '100'",
    ),
    (
        "float_max_steps",
        {"task": {"max_steps": 10.5}},
        r"TaskConfig.max_steps must be an int >= 1, got 10.5",
    ),
    (
        "string_found_radius",
        {"task": {"found_radius": "1m"}},
        r"TaskConfig.found_radius must be a number of metres in \[0.01, 5.0\], got '1m'",
    ),
    (
        "none_success_distance",
        {"task": {"success_distance": None}},
        r"TaskConfig.success_distance must be a number",
    ),
    (
        "end_on_found_not_bool",
        {"task": {"end_on_found": "no"}},
        "TaskConfig.end_on_found must be True or False",
    ),
    (
        "string_robot_radius",
        {"robot": {"radius": "wide"}},
        r"RobotConfig.radius must be a number in \[1e-06",
    ),
    (
        "infinite_robot_speed",
        {"robot": {"max_linear_speed": math.inf}},
        r"RobotConfig.max_linear_speed must be in",
    ),
    (
        "fractional_crop_pixels",
        {"ego_maps": {"pixels": 32.5}},
        r"EgoMapConfig.pixels must be an int in \[8, 256\]",
    ),
    (
        "string_crop_size",
        {"ego_maps": {"local_size": "3"}},
        r"EgoMapConfig.local_size must be a number of metres",
    ),
    (
        "belief_not_bool",
        {"ego_maps": {"belief": "yes"}},
        "EgoMapConfig.belief must be True or False",
    ),
    (
        "three_direction_bins",
        {"ego_maps": {"direction_bins": 3}},
        r"direction_bins \(0 for none\) must be an int in \[4, 72\]",
    ),
    (
        "zero_scene_repeat",
        {"scene_repeat": 0},
        r"scene_repeat must be an int in \[1, 10000\], got 0",
    ),
    (
        "bool_torch_threads",
        {"torch_threads": True},
        r"torch_threads must be an int in \[1, 256\], got True",
    ),
    (
        "unknown_perception_parameter",
        {"perception": "noisy", "perception_params": {"confusoin": 0.2}},
        r"perception 'noisy': unknown perception_params \['confusoin'\]; known: .*confusion",
    ),
    (
        "perception_parameter_out_of_range",
        {"perception": "noisy", "perception_params": {"confusion": 2.0}},
        r"NoiseConfig.confusion must be in \[0.0, 1.0\], got 2.0",
    ),
    (
        "parameters_for_a_model_without_any",
        {"perception": "gt", "perception_params": {"confusion": 0.1}},
        "perception 'gt' takes no perception_params",
    ),
    ("perception_params_not_dict", {"perception_params": 0.3}, "perception_params must be a dict"),
    (
        "string_method_parameter",
        {"method": "hits_views", "method_params": {"min_ratio": "high"}},
        r"method 'hits_views': min_ratio must be a number in .*got 'high'",
    ),
]


@pytest.mark.filterwarnings(
    "ignore:.*not in the possible render_modes"
)  # gymnasium warns, then we refuse
@pytest.mark.parametrize(
    ("kwargs", "message"), [c[1:] for c in BAD_CONFIGS], ids=[c[0] for c in BAD_CONFIGS]
)
def test_bad_config_is_rejected_at_make(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make("objnav_env:ObjNav-v0", **{**SMALL, **kwargs})


def test_bad_config_cases_are_many():
    assert len(BAD_CONFIGS) >= 25
    assert len({c[0] for c in BAD_CONFIGS}) == len(BAD_CONFIGS)


def test_the_env_signature_lists_every_option_with_its_default():
    """``inspect.signature(ObjNavEnv)`` used to show ``**kwargs`` only."""
    import inspect
    from dataclasses import fields

    from objnav_env.envs.config import EnvConfig
    from objnav_env.envs.objnav_env import ObjNavEnv

    parameters = inspect.signature(ObjNavEnv).parameters
    options = [p for p in parameters.values() if p.kind is inspect.Parameter.KEYWORD_ONLY]
    assert [p.name for p in options] == [f.name for f in fields(EnvConfig)]
    defaults = EnvConfig()
    assert all(p.default == getattr(defaults, p.name) for p in options)
    assert list(parameters)[0] == "render_mode" and list(parameters)[-1] == "unknown"


def test_the_docs_show_the_current_option_table():
    from pathlib import Path

    from objnav_env.envs.config import options_markdown

    page = Path(__file__).resolve().parents[2] / "docs" / "env.md"
    assert options_markdown() in page.read_text(), (
        "docs/env.md's option table is stale: paste objnav_env.envs.config.options_markdown()"
    )


def test_the_old_method_option_names_are_refused_naming_the_new_ones():
    """``aggregator=`` / ``aggregator_params=`` became ``method=`` / ``method_params=`` in 0.1;
    the old names went in 0.2 (CHANGELOG.md): an unknown option lists the known ones."""
    from objnav_env.envs.config import EnvConfig

    for old in ("aggregator", "aggregator_params"):
        with pytest.raises(TypeError, match="known: .*method"):
            EnvConfig.from_kwargs(**{old: "latest"})
    from objnav_env.envs.objnav_env import ObjNavEnv

    assert not hasattr(ObjNavEnv, "aggregator")
