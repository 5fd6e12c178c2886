"""Compare two evaluation results files episode by episode (e.g. a table re-run on another renderer).

``python scripts/compare_records.py OLD.json NEW.json`` prints, per method, how many episodes
have identical records, how many differ (and in which fields), and the rows' metrics side by
side. It exits 1 where any record differs, so it can guard a refactor that must not move
results. Only the episodes both files hold are compared.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

METRICS = ("SR", "FPR", "FNR", "FP", "FN", "SPL")


def _load(path: Path) -> tuple[dict[str, list[dict]], dict[str, dict]]:
    content = json.loads(path.read_text())
    rows = {f"{row['policy']}/{row['perception']}/{row['method']}": row for row in content["rows"]}
    return content["episodes"], rows


def compare(old: Path, new: Path) -> int:
    """Print the comparison; returns the number of differing episode records."""
    old_records, old_rows = _load(old)
    new_records, new_rows = _load(new)
    differing = 0
    print(f"{'method':52s} {'same':>5s} {'differ':>6s}  " + "  ".join(f"{m:>13s}" for m in METRICS))
    for key in old_records:
        if key not in new_records:
            print(f"{key:52s} only in {old}")
            continue
        pairs = list(zip(old_records[key], new_records[key]))
        changed = [(a, b) for a, b in pairs if a != b]
        fields = sorted({f for a, b in changed for f in set(a) | set(b) if a.get(f) != b.get(f)})
        differing += len(changed)
        metrics = "  ".join(
            f"{old_rows[key].get(m, float('nan')):6.2f}>{new_rows[key].get(m, float('nan')):6.2f}"
            for m in METRICS
        )
        print(
            f"{key:52s} {len(pairs) - len(changed):5d} {len(changed):6d}  {metrics}"
            + (f"  ({', '.join(fields)})" if fields else "")
        )
    return differing


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    args = parser.parse_args(argv)
    differing = compare(args.old, args.new)
    print("identical" if differing == 0 else f"{differing} episode records differ")
    sys.exit(1 if differing else 0)


if __name__ == "__main__":
    main()
