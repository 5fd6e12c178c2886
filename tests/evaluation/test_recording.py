"""Rerun recordings: read back through Rerun's own reader, and nothing they change."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("rerun")

from rerun.chunk import RrdReader  # noqa: E402

from objnav_env.agents import POLICIES  # noqa: E402
from objnav_env.evaluation.failures import failure_class  # noqa: E402
from objnav_env.evaluation.recording import RecordEpisodes  # noqa: E402
from objnav_env.evaluation.rollout import Capture, episode_record, rollout  # noqa: E402

CAMERA = ("/camera/rgb", "/camera/depth", "/camera/truth", "/camera/labels", "/camera/confidence")
MAP = ("/map/explored", "/map/agent", "/map/path", "/map/goals", "/episode")


def read(path):
    """{entity path: [record batch as a dict, ...]} of a recording."""
    entities: dict[str, list[dict]] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        entities.setdefault(chunk.entity_path, []).append(chunk.to_record_batch().to_pydict())
    return entities


def steps_of(batches):
    return sorted({step for batch in batches for step in batch.get("step", [])})


def texts(batches):
    return [text[0] for batch in batches for text in batch.get("TextLog:text", [])]


def make_env(**options):
    return gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        perception="seg_rgbd",
        task={"max_steps": 30},
        **options,
    )


def test_the_wrapper_records_every_step_and_the_decision_with_its_class(tmp_path):
    env = RecordEpisodes(make_env(method="latest"), tmp_path, map_every=4)
    policy = POLICIES.build("shortest_path", env=env)
    for step in rollout(env, policy, 0):  # noqa: B007 - the last step is read below
        pass
    env.close()
    record = episode_record(step.info)
    assert step.terminated, "episode 0 with latest decides within 30 steps (a false target)"
    (path,) = env.paths
    assert path.name == f"{record['episode_id']}.rrd"
    entities = read(path)
    for entity in (*CAMERA, *MAP, "/methods/latest/labels", "/methods/latest/belief"):
        assert entity in entities, entity
    last = step.index
    assert steps_of(entities["/camera/rgb"]) == list(range(last + 1))
    assert steps_of(entities["/map/agent"]) == list(range(last + 1))
    # maps every 4 steps, and at the decision (the last step)
    assert steps_of(entities["/methods/latest/belief"]) == [*range(0, last + 1, 4), last]
    messages = texts(entities["/methods/latest/decision"])
    outcome = "success" if record["success"] else "FALSE target"
    assert messages[0] == (
        f"found at step {last}: {outcome} (accepted {record['accepted_category']})"
    )
    assert messages[1].endswith(f"class {failure_class(record)}")
    depth = entities["/camera/depth"][0]
    assert depth["DepthImage:meter"][0] == [1000.0]  # millimetres


def test_a_recorded_episode_is_the_same_episode(tmp_path):
    infos = []
    for env in (
        make_env(method="weighted_averaging"),
        RecordEpisodes(make_env(method="weighted_averaging"), tmp_path),
    ):
        policy = POLICIES.build("shortest_path", env=env)
        infos.append([step.info["metrics"] for step in rollout(env, policy, 1)])
        env.close()
    assert infos[0] == infos[1]
    (path,) = tmp_path.glob("*.rrd")
    entities = read(path)
    for layer in ("uncertainty", "goal_probability", "weight"):
        assert f"/methods/weighted_averaging/{layer}" in entities


def test_evaluate_records_every_method_of_a_shared_trajectory(tmp_path):
    from objnav_env.pipelines import evaluate

    common = [
        "--perception",
        "seg_rgbd",
        "--methods",
        "latest,hits_views",
        "--split",
        "val",
        "--episodes",
        "2",
        "--max-steps",
        "30",
        "--no-progress",
    ]
    evaluate.main([*common, "--out", str(tmp_path / "plain.json")])
    evaluate.main(
        [
            *common,
            "--out",
            str(tmp_path / "recorded.json"),
            "--record",
            str(tmp_path / "rrd"),
            "--record-episodes",
            "1",
            "--record-map-every",
            "10",
        ]
    )
    plain, recorded = (
        json.loads((tmp_path / f"{name}.json").read_text())["episodes"]
        for name in ("plain", "recorded")
    )
    assert plain == recorded
    assert sorted(p.name for p in (tmp_path / "rrd").iterdir()) == ["episode_0000.rrd"]
    entities = read(tmp_path / "rrd" / "episode_0000.rrd")
    for key in ("latest", "hits_views"):
        assert f"/methods/{key}/belief" in entities
        record = recorded[f"shortest_path/seg_rgbd/{key}"][0]
        assert texts(entities[f"/methods/{key}/decision"])[-1].endswith(
            f"class {failure_class(record)}"
        )
    for layer in ("hits", "views"):
        assert f"/methods/hits_views/{layer}" in entities
    (text,) = entities["/episode"][0]["TextDocument:text"][0]
    assert '"target"' in text and "hits_views" in text


def test_capture_and_the_recording_flags_refuse_nonsense(tmp_path, capsys):
    from objnav_env.pipelines import evaluate

    with pytest.raises(ValueError, match="record_episodes must be >= 1"):
        Capture(record_dir=tmp_path, record_episodes=0)
    with pytest.raises(SystemExit):
        evaluate.main(["--record", str(tmp_path), "--record-map-every", "0"])
    assert "--record-map-every must be >= 1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        evaluate.main(["--record", str(tmp_path), "--ray"])
    assert "run them without --ray" in capsys.readouterr().err
    with pytest.raises(TypeError, match="records ObjNav envs"):
        RecordEpisodes(gym.make("CartPole-v1"), tmp_path)


def test_the_evidence_layers_follow_the_map():
    """hits / views and the fused goal probability: what the recording shows per method."""
    from objnav_env.mapping.grid import MapGrid
    from objnav_env.mapping.methods import METHODS
    from objnav_env.mapping.projection import CellObservation

    grid = MapGrid((0.0, 0.0), 0.5, (2, 2))
    cells = np.array([0, 1, 3])
    probabilities = np.array([[0.9, 0.1], [0.2, 0.8], [0.5, 0.5]], dtype=np.float32)
    observation = CellObservation(
        cells=cells,
        labels=np.array([2, 1, 2], dtype=np.uint8),
        probabilities=probabilities,
        uncertainty=np.full(3, 0.5, dtype=np.float32),
        class_to_category=np.array([2, 1]),
        height=np.zeros(3, dtype=np.float32),
        distance=np.ones(3, dtype=np.float32),
        pixel=np.arange(3),
    )
    averaging = METHODS.build("averaging")
    averaging.reset(grid, target=2)
    assert not averaging.evidence()["goal_probability"].any()  # nothing fused yet
    averaging.update(observation)
    np.testing.assert_allclose(
        averaging.evidence()["goal_probability"].ravel(), [0.9, 0.2, 0.0, 0.5], atol=1e-6
    )
    votes = METHODS.build("hits_views")
    votes.reset(grid, target=2)
    votes.update(observation)
    assert votes.evidence()["hits"].ravel().tolist() == [1, 0, 0, 1]
    assert votes.evidence()["views"].ravel().tolist() == [1, 1, 0, 1]
    latest = METHODS.build("latest")
    latest.reset(grid, target=2)
    assert latest.evidence() == {}


@pytest.mark.slow
def test_a_recording_opens_in_the_web_viewer(tmp_path):
    """Rerun's web viewer under headless Chromium shows the recording: the screenshot is not
    blank, nor the viewer's loading screen (white with a logo)."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    import cv2

    if shutil.which("chromium") is None:
        pytest.skip("no chromium (Debian: apt-get install chromium)")
    env = RecordEpisodes(make_env(method="weighted_averaging"), tmp_path)
    for step in rollout(env, POLICIES.build("shortest_path", env=env), 0):  # noqa: B007
        pass
    env.close()
    (recording,) = env.paths
    script = Path(__file__).parents[2] / "scripts" / "screenshot_recording.py"
    shot = tmp_path / "shot.png"
    subprocess.run([sys.executable, str(script), str(recording), str(shot)], check=True)
    left = [
        proc.name
        for proc in Path("/proc").iterdir()
        if proc.name.isdigit() and str(recording).encode() in _cmdline(proc)
    ]
    assert not left, f"the viewer's server outlived the screenshot: pids {left}"
    image = cv2.imread(str(shot))
    background = np.median(image.reshape(-1, 3), axis=0)
    differs = np.abs(image.astype(int) - background).sum(axis=2) > 30
    assert differs.mean() > 0.1, f"only {differs.mean():.1%} of the screenshot is drawn"
    colours = {tuple(p) for p in image.reshape(-1, 3)[::31].tolist()}
    assert len(colours) > 200, f"{len(colours)} colours: the viewer did not draw the episode"


def _cmdline(proc) -> bytes:
    try:
        return (proc / "cmdline").read_bytes()
    except OSError:  # the process ended meanwhile
        return b""
