"""Show what a perception model trains on and where it is deployed: the same frames in each domain.

``python studies/plot_domains.py data/frames data/frames_sys --out docs/domains.png`` draws,
for the first frame folder's training frames at a few indices, the frame in every folder
given (the folders must share poses, as ``render_frames`` outputs with the same ``--seed`` and
counts do), beside target-domain test frames. Each row is labelled with its folder's shift
(``summary.json``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def _label(folder: Path) -> str:
    shift = json.loads((folder / "summary.json").read_text()).get("shift", {})
    kind = "systematic" if shift.get("systematic") else "diverse"
    return f"{folder.name}: source, strength {shift.get('strength', 0):g}, {kind}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", type=Path, nargs="+", help="render_frames output folders")
    parser.add_argument("--out", type=Path, default=Path("docs/domains.png"))
    parser.add_argument("--frames", type=int, default=5, help="frames per row")
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    train_sets = [np.load(folder / "train.npz", mmap_mode="r")["rgb"] for folder in args.folders]
    test = np.load(args.folders[0] / "test.npz")["rgb"]
    picks = np.linspace(0, len(train_sets[0]) - 1, args.frames + 2).astype(int)[1:-1]
    rows = [(_label(f), rgb[picks]) for f, rgb in zip(args.folders, train_sets)]
    test_picks = np.linspace(0, len(test) - 1, args.frames + 2).astype(int)[1:-1]
    rows.append(("target domain (test frames, val apartments)", test[test_picks]))
    fig, axes = plt.subplots(len(rows), args.frames, figsize=(2.0 * args.frames, 1.7 * len(rows)))
    for r, (label, images) in enumerate(rows):
        for c, image in enumerate(images):
            axes[r, c].imshow(image)
            axes[r, c].set_xticks([])
            axes[r, c].set_yticks([])
        axes[r, 0].set_title(label, fontsize=8, loc="left")
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
