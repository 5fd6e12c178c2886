import pytest

from objnav_env.core.metrics import EpisodeTracker, summarize


def test_spl_and_soft_spl():
    tracker = EpisodeTracker(shortest_path=4.0, path_length=5.0, found=True, success=True)
    metrics = tracker.metrics(distance_to_goal=0.0)
    assert metrics["spl"] == pytest.approx(0.8)
    assert metrics["soft_spl"] == pytest.approx(0.8)
    assert metrics["found_false_positive"] == 0 and metrics["found_false_negative"] == 0


def test_false_positive_and_negative():
    wrong = EpisodeTracker(4.0, 2.0, found=True, success=False).metrics(3.0)
    assert wrong["found_false_positive"] == 1 and wrong["spl"] == 0
    assert wrong["soft_spl"] == pytest.approx(0.25)
    missed = EpisodeTracker(4.0, 9.0).metrics(float("inf"))
    assert missed["found_false_negative"] == 1 and missed["soft_spl"] == 0


def test_summarize_percent():
    records = [
        EpisodeTracker(2.0, 2.0, True, True).metrics(0.0),
        EpisodeTracker(2.0, 2.0).metrics(1.0),
    ]
    row = summarize(records)
    assert row["episodes"] == 2 and row["SR"] == 50.0 and row["FNR"] == 50.0 and row["FPR"] == 0.0
    assert row["SPL"] == 50.0 and row["DTG"] == 0.5
