"""fit_stubborn: the released way of collecting Stubborn's samples (``--negatives observed``)."""

from __future__ import annotations

import numpy as np
import pytest

from objnav_env.mapping.aggregators.stubborn import GaussianNaiveBayes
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
