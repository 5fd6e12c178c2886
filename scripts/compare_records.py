"""Compare two evaluation results files episode by episode (e.g. a table re-run on another renderer).

``python scripts/compare_records.py OLD.json NEW.json`` prints, per method, how many episodes
have identical records, how many differ (and in which fields), and the rows' metrics side by
side. It exits 1 where any record differs, so it can guard a refactor that must not move
results. Only the episodes both files hold are compared.

``--existing-keys`` compares only the keys OLD's records hold (a change that adds keys, such
as the telemetry, must leave the old ones identical); ``--atol`` lets floats differ by that
much (e.g. 1e-6 for path lengths summed in another order on another CPU).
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


def _same(a: object, b: object, atol: float) -> bool:
    if isinstance(a, float) and isinstance(b, float) and atol > 0:
        return a == b or abs(a - b) <= atol
    return a == b


def compare(old: Path, new: Path, existing_keys: bool = False, atol: float = 0.0) -> int:
    """Print the comparison; returns the number of differing episode records.

    Args:
        existing_keys: compare only the keys each OLD record holds.
        atol: absolute tolerance for float values.
    """
    old_records, old_rows = _load(old)
    new_records, new_rows = _load(new)
    differing = 0
    print(f"{'method':52s} {'same':>5s} {'differ':>6s}  " + "  ".join(f"{m:>13s}" for m in METRICS))
    for key in old_records:
        if key not in new_records:
            print(f"{key:52s} only in {old}")
            continue
        pairs = list(zip(old_records[key], new_records[key]))

        def differs(a: dict, b: dict) -> list[str]:
            keys = set(a) if existing_keys else set(a) | set(b)
            return [f for f in keys if f not in a or f not in b or not _same(a[f], b[f], atol)]

        changed = [(a, b) for a, b in pairs if differs(a, b)]
        fields = sorted({f for a, b in changed for f in differs(a, b)})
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
    parser.add_argument(
        "--existing-keys", action="store_true", help="compare only the keys OLD's records hold"
    )
    parser.add_argument("--atol", type=float, default=0.0, help="absolute tolerance for floats")
    args = parser.parse_args(argv)
    differing = compare(args.old, args.new, args.existing_keys, args.atol)
    print("identical" if differing == 0 else f"{differing} episode records differ")
    sys.exit(1 if differing else 0)


if __name__ == "__main__":
    main()
