"""Plot results: success rate and false-positive rate per method, from an evaluation JSON.

python examples/05_plot.py runs/examples/results.json --out runs/examples/results.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "results", type=Path, help="a JSON written by evaluate.py --out or 04_evaluate.py"
    )
    parser.add_argument("--out", type=Path, default=Path("runs/examples/results.png"))
    args = parser.parse_args()

    rows = json.loads(args.results.read_text())["rows"]
    labels = [f"{row['perception']}\n{row['method']}" for row in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * len(rows), 3.2))
    for offset, metric in ((-0.2, "SR"), (0.2, "FPR")):
        bars = ax.bar(x + offset, [row[metric] for row in rows], 0.4, label=metric)
        ax.bar_label(bars, fmt="%.0f", fontsize=7)
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_ylabel("%")
    ax.set_ylim(0, 110)
    ax.legend(frameon=False, fontsize=8)
    ax.set_title(f"{rows[0]['policy']}: {rows[0]['episodes']} episodes per method", fontsize=9)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
