"""Compare two evaluation results files episode by episode (e.g. a table re-run on another renderer).

``python scripts/compare_records.py OLD.json NEW.json`` prints, per method, how many episodes
have identical records, how many differ (and in which fields), and the rows' metrics side by
side. It exits 1 where any record differs, so it can guard a refactor that must not move
results. Only the episodes both files hold are compared.

``--existing-keys`` compares only the keys OLD's records hold (a change that adds keys, such
as the telemetry, must leave the old ones identical); ``--atol`` lets floats differ by that
much (e.g. 1e-6 for path lengths summed in another order on another CPU).

``--paired`` compares two *agents* on the same episodes instead (e.g. two checkpoints'
rows): per method, the episodes only OLD succeeds in, those only NEW succeeds in, and the
exact two-sided sign test's p-value of that split (McNemar's exact test).
"""

from __future__ import annotations

import argparse
import json
import math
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


def sign_test(only_old: int, only_new: int) -> float:
    """Exact two-sided sign test of a split of discordant pairs (1.0 when there are none)."""
    n, k = only_old + only_new, min(only_old, only_new)
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2**n
    return min(1.0, 2 * tail)


def paired(old: Path, new: Path) -> None:
    """Print, per method both files hold, the successes only one side has on the same episodes."""
    old_records, old_rows = _load(old)
    new_records, new_rows = _load(new)
    print(
        f"{'method':52s} {'episodes':>8s} {'SR old':>7s} {'SR new':>7s} {'only old':>8s} "
        f"{'only new':>8s} {'p':>6s}"
    )
    for key in old_records:
        if key not in new_records:
            continue
        theirs = {r["episode_id"]: r["success"] for r in new_records[key]}
        both = [
            (r["success"], theirs[r["episode_id"]])
            for r in old_records[key]
            if r["episode_id"] in theirs
        ]
        only_old = sum(1 for a, b in both if a and not b)
        only_new = sum(1 for a, b in both if b and not a)
        sr_old = 100.0 * sum(a for a, _ in both) / max(len(both), 1)
        sr_new = 100.0 * sum(b for _, b in both) / max(len(both), 1)
        print(
            f"{key:52s} {len(both):8d} {sr_old:7.1f} {sr_new:7.1f} {only_old:8d} {only_new:8d} "
            f"{sign_test(only_old, only_new):6.3f}"
        )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    parser.add_argument(
        "--existing-keys", action="store_true", help="compare only the keys OLD's records hold"
    )
    parser.add_argument("--atol", type=float, default=0.0, help="absolute tolerance for floats")
    parser.add_argument(
        "--paired",
        action="store_true",
        help="compare two agents' successes on the same episodes (McNemar's exact test)",
    )
    args = parser.parse_args(argv)
    if args.paired:
        paired(args.old, args.new)
        return
    differing = compare(args.old, args.new, args.existing_keys, args.atol)
    print("identical" if differing == 0 else f"{differing} episode records differ")
    sys.exit(1 if differing else 0)


if __name__ == "__main__":
    main()
