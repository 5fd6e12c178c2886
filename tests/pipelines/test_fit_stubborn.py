"""fit_stubborn: the released way of collecting Stubborn's samples (``--negatives observed``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from objnav_env.core.categories import CATEGORY_INDEX
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods.stubborn import GaussianNaiveBayes
from objnav_env.pipelines.fit_stubborn import collect


def test_observed_negatives_are_cells_seen_in_steps_without_the_target():
    observed = collect("noisy", episodes=3, progress=False, negatives="observed")
    for features, real in observed.values():
        assert features.shape == (len(real), 4) and real.any()
        assert np.all(features[:, 0] >= 1)  # every sample is a cell its step observed
    # The bed episode sees its target at every step, so, as in the released code, it keeps
    # no false samples; the plant episode's false samples are floor and walls, by the
    # thousand, not a few false detections.
    assert observed["bed"][1].all()
    features, real = observed["plant"]
    assert (~real).sum() > 10 * real.sum()
    model = GaussianNaiveBayes.fit(features, real)
    p = model.probability_real(features)
    assert p[real].mean() > p[~real].mean()


def test_unknown_negatives_are_refused():
    with pytest.raises(ValueError, match="unknown negatives 'all'.*detections, observed"):
        collect("noisy", episodes=1, progress=False, negatives="all")


def test_the_command_writes_a_classifier_that_stubborn_released_reads(tmp_path):
    from objnav_env.mapping.methods import METHODS
    from objnav_env.pipelines.fit_stubborn import main

    out = tmp_path / "stubborn_observed_noisy.json"
    main(["--perception", "noisy", "--episodes", "3", "--negatives", "observed", "--out", str(out)])
    written = json.loads(out.read_text())
    assert written["negatives"] == "observed" and "plant" in written["categories"]
    method_map = METHODS.build("stubborn_released", classifier=str(out))
    method_map.reset(MapGrid((0.0, 0.0), 0.05, (40, 40)), CATEGORY_INDEX["plant"])
