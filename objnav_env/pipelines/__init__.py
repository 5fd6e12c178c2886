"""Offline commands: datasets, perception training and calibration, tuning, Stubborn fitting,
PPO imitation and training, Habitat export.

The top layer: each module is a thin ``python -m objnav_env.pipelines.<name>`` over the
library below (``python -m objnav_env.pipelines`` lists them). Nothing below imports it.
"""
