"""Perception metadata read from the registry without building a model."""

from __future__ import annotations

import pytest

from objnav_env.perception import PERCEPTIONS, provides_probabilities


@pytest.mark.parametrize("name", PERCEPTIONS.names())
def test_provides_probabilities_is_read_without_building_and_matches_the_model(name, monkeypatch):
    import objnav_env.perception.learned as learned

    built = PERCEPTIONS.build(name).provides_probabilities

    def no_weights(*args, **kwargs):
        raise AssertionError("provides_probabilities loaded weights")

    monkeypatch.setattr(learned, "load_model", no_weights)
    assert provides_probabilities(name) is built


def test_an_unknown_name_is_refused_with_the_known_ones():
    with pytest.raises(ValueError, match="seg_rgbd"):
        provides_probabilities("seg_rgdb")


def test_the_old_registry_name_is_gone():
    """``PERCEPTION`` became ``PERCEPTIONS`` (like ``POLICIES`` and ``METHODS``) in 0.1; the old
    name went in 0.2 (CHANGELOG.md)."""
    import objnav_env.perception as perception
    import objnav_env.perception.base as base

    for module in (perception, base):
        with pytest.raises(AttributeError):
            module.PERCEPTION  # noqa: B018
