"""Systematic vs one-frame false target detections."""

from __future__ import annotations

from collections import Counter

from studies.error_analysis import false_target_views, systematic_share


def test_shares_on_hand_built_counts():
    # Episode 1: instance 7 mislabelled in 4 frames (systematic), 9 in one; episode 2: 3 in 2 frames.
    report = systematic_share([Counter({7: 4, 9: 1}), Counter({3: 2})], views=3)
    assert report["false_target_frames"] == 7 and report["false_target_instances"] == 3
    assert report["systematic_frame_share"] == round(4 / 7, 4)
    assert report["systematic_instance_share"] == round(1 / 3, 4)
    assert report["one_frame_instance_share"] == round(1 / 3, 4)
    assert systematic_share([Counter()])["systematic_frame_share"] is None


def test_ground_truth_makes_no_false_target_detections():
    assert false_target_views("gt", 2, progress=False) == [Counter(), Counter()]
