"""Documents others share are read within a cap: a gzip bomb or an oversized JSON file as an
episode, scene or Habitat file is refused after at most ``OBJNAV_MAX_JSON_MB`` of output, in
about the time that much takes, naming the file and the override. ``BOUNDED_READS`` is counted
in docs/reliability.md's table."""

from __future__ import annotations

import gzip
import json
import subprocess
import sys
from pathlib import Path

import pytest

from objnav_env.core.limits import JSON_MB, UnsafeInputError, read_bounded
from objnav_env.scene.dataset.episodes import load_episodes
from objnav_env.scene.dataset.habitat.importer import import_habitat
from objnav_env.scene.io.scenes import load_scene

ROOT = Path(__file__).resolve().parents[2]
_MIB = 1 << 20


def gzip_bomb(path: Path, gib: int = 1) -> Path:
    """``gib`` GiB of zeros as ~1 KB gzip members of 1 MiB each (``gzip.decompress`` reads
    them all back): a file of about ``gib`` MB."""
    member = gzip.compress(bytes(_MIB), compresslevel=9, mtime=0)
    path.write_bytes(member * (gib * 1024))
    return path


def _single_member_bomb(path: Path, mib: int) -> Path:
    """One gzip member of ``mib`` MiB of zeros (what a plain ``gzip`` of a big file gives)."""
    with gzip.open(path, "wb", compresslevel=1) as stream:
        for _ in range(mib):
            stream.write(bytes(_MIB))
    return path


#: (case, file name, writer taking the path, loader, cap override in MiB or None).
BOUNDED_READS = (
    ("episode file: 1 GiB gzip bomb", "episodes.json", gzip_bomb, load_episodes, None),
    ("Habitat split: 1 GiB gzip bomb, cap 32 MiB", "val.json.gz", gzip_bomb, import_habitat, 32),
    ("scene file: 1 GiB gzip bomb, cap 32 MiB", "apt.json", gzip_bomb, load_scene, 32),
    (
        "episode file: one 24 MiB gzip member, cap 8 MiB",
        "episodes.json",
        lambda path: _single_member_bomb(path, 24),
        load_episodes,
        8,
    ),
    (
        "episode file: 3 MiB of plain JSON, cap 2 MiB",
        "episodes.json",
        lambda path: path.write_text(json.dumps([0] * (1 << 20))) and path,
        load_episodes,
        2,
    ),
    (
        "Habitat split: 3 MiB of plain JSON, cap 2 MiB",
        "val.json",
        lambda path: path.write_text(json.dumps({"episodes": [0] * (1 << 20)})) and path,
        import_habitat,
        2,
    ),
)


@pytest.mark.parametrize("case", BOUNDED_READS, ids=[case[0] for case in BOUNDED_READS])
def test_an_oversized_document_is_refused_naming_the_file_and_the_override(
    case, tmp_path, monkeypatch
):
    _, name, write, load, cap = case
    if cap is not None:
        monkeypatch.setenv(JSON_MB.env_var, str(cap))
    path = tmp_path / name
    write(path)
    with pytest.raises(UnsafeInputError) as refusal:
        load(path)
    message = str(refusal.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    assert f"{JSON_MB.env_var}={cap or JSON_MB.default}; set it higher" in message


def test_a_gzip_bomb_is_refused_holding_one_chunk_not_the_cap(tmp_path):
    """In a fresh process: a 4 GiB bomb (4 MB on disk) refused at the default 256 MiB cap grows
    the peak resident memory by well under 100 MiB (``gzip.decompress`` would take 4 GiB); its
    time is ``benchmarks/gzip_bomb.py``'s."""
    bomb = gzip_bomb(tmp_path / "episodes.json", gib=4)
    program = f"""
import resource
from objnav_env.core.limits import UnsafeInputError
from objnav_env.scene.dataset.episodes import load_episodes
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
try:
    load_episodes({str(bomb)!r})
except UnsafeInputError as error:
    message = str(error)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before)
print(message)
"""
    env = {"PATH": "", "PYTHONPATH": ":".join(sys.path)}
    done = subprocess.run(
        [sys.executable, "-c", program], capture_output=True, text=True, env=env, check=True
    )
    grown_kib = float(done.stdout.splitlines()[0])
    assert f"decompresses to more than {JSON_MB.default} MiB" in done.stdout
    assert grown_kib < 100 * 1024, f"peak RSS grew {grown_kib / 1024:.0f} MiB"


def test_the_cap_lets_a_legal_file_through_and_reads_what_gzip_reads(tmp_path, monkeypatch):
    shipped = ROOT / "scenes" / "val" / "episodes.json"
    packed = tmp_path / "episodes.json"
    text = shipped.read_bytes()
    half = len(text) // 2
    packed.write_bytes(gzip.compress(text[:half]) + gzip.compress(text[half:]))  # two members
    assert read_bounded(packed) == text
    assert load_episodes(packed) == load_episodes(shipped)
    monkeypatch.setenv(JSON_MB.env_var, "1")  # the shipped val episodes are under 1 MiB
    assert len(load_episodes(packed).episodes) == len(load_episodes(shipped).episodes)


def test_a_bomb_is_refused_by_the_verify_command_in_one_line(tmp_path, capsys, monkeypatch):
    from objnav_env.pipelines.verify_dataset import main

    monkeypatch.setenv(JSON_MB.env_var, "4")
    (tmp_path / "val").mkdir()
    gzip_bomb(tmp_path / "val" / "episodes.json")
    assert main(["--dataset-dir", str(tmp_path), "--split", "val"]) == 1
    printed = capsys.readouterr().out
    assert "FAILED val:" in printed and "OBJNAV_MAX_JSON_MB=4" in printed
