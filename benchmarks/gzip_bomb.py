"""How a gzip bomb given as an episode file is refused: time and peak memory, in fresh processes.

``python benchmarks/gzip_bomb.py`` writes a bomb of ``--gib`` GiB of zeros (a few MB on disk)
and loads it as an episode split in a fresh process with the suite's bounded reader
(``objnav_env.scene.dataset.episodes.load_episodes``, the default ``OBJNAV_MAX_JSON_MB`` cap),
then in another with the plain ``gzip.decompress`` the Habitat importer used before it
(``--plain-gib`` GiB, smaller: it holds everything). Prints seconds and the peak resident
memory's growth of each, and their ratios. ``--quick`` makes small bombs (a smoke test).
"""

from __future__ import annotations

import argparse
import gzip
import subprocess
import sys
import tempfile
from pathlib import Path

PROGRAM = """
import gzip, resource, sys, time
from pathlib import Path
from objnav_env.scene.dataset.episodes import load_episodes  # imported before measuring
path, which = Path(sys.argv[1]), sys.argv[2]
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
started = time.perf_counter()
outcome = "loaded"
try:
    if which == "bounded":
        load_episodes(path)
    else:
        gzip.decompress(path.read_bytes())
except Exception as error:  # the refusal is the point
    outcome = f"{type(error).__name__}: {error}"
grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
print(f"{time.perf_counter() - started:.3f} {grown:.1f} {outcome[:160]}")
"""


def bomb(path: Path, gib: float) -> Path:
    """``gib`` GiB of zeros as concatenated gzip members of 1 MiB each."""
    member = gzip.compress(bytes(1 << 20), compresslevel=9, mtime=0)
    path.write_bytes(member * max(int(gib * 1024), 1))
    return path


def measure(path: Path, which: str) -> tuple[float, float, str]:
    """(seconds, peak RSS growth MiB, outcome) of loading ``path`` in a fresh process."""
    done = subprocess.run(
        [sys.executable, "-c", PROGRAM, str(path), which],
        capture_output=True,
        text=True,
        check=True,
    )
    seconds, grown, outcome = done.stdout.strip().split(" ", 2)
    return float(seconds), float(grown), outcome


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gib", type=float, default=4.0, help="the bounded reader's bomb (GiB)")
    parser.add_argument("--plain-gib", type=float, default=1.0, help="gzip.decompress's bomb (GiB)")
    parser.add_argument("--quick", action="store_true", help="small bombs (a smoke test)")
    args = parser.parse_args()
    sizes = (0.02, 0.01) if args.quick else (args.gib, args.plain_gib)
    with tempfile.TemporaryDirectory() as folder:
        rows = []
        for which, gib in zip(("bounded", "plain"), sizes):
            path = bomb(Path(folder) / f"{which}.json", gib)
            seconds, grown, outcome = measure(path, which)
            rows.append((which, gib, path.stat().st_size / 1e6, seconds, grown, outcome))
    print(
        f"{'reader':8s} {'GiB':>6s} {'MB on disk':>10s} {'seconds':>8s} {'peak RSS +MiB':>14s}  outcome"
    )
    for which, gib, disk, seconds, grown, outcome in rows:
        print(f"{which:8s} {gib:6.2f} {disk:10.1f} {seconds:8.2f} {grown:14.1f}  {outcome}")
    (_, gib_b, _, s_b, m_b, _), (_, gib_p, _, s_p, m_p, _) = rows
    print(
        f"\nper GiB of bomb: the bounded reader takes {s_b / gib_b / max(s_p / gib_p, 1e-9):.3f}x "
        f"the time and {m_b / max(m_p, 1e-9):.4f}x the memory of gzip.decompress"
    )


if __name__ == "__main__":
    main()
