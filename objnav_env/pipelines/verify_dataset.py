"""Check every scene file and episode of a dataset against each other.

Usage::

    python -m objnav_env.pipelines.verify_dataset                 # the shipped dataset, every split
    python -m objnav_env.pipelines.verify_dataset --dataset-dir my_scenes --split val

Exit status 1 when a split fails (the first problem of each is printed).
"""

from __future__ import annotations

from pathlib import Path

from objnav_env.core.limits import UnsafeInputError
from objnav_env.pipelines._parser import CommandParser
from objnav_env.scene.dataset.library import SPLITS, dataset_dir, split_dir
from objnav_env.scene.dataset.verify import check_split
from objnav_env.scene.spec import SceneError


def main(argv: list[str] | None = None) -> int:
    parser = CommandParser(
        prog="python -m objnav_env.pipelines.verify_dataset", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--dataset-dir",
        type=Path,
        default=None,
        help="dataset folder (default: the shipped scenes/)",
    )
    parser.add_argument(
        "--split", choices=SPLITS, action="append", help="split to check (repeatable; default: all)"
    )
    args = parser.parse_args(argv)
    root = args.dataset_dir
    failures = 0
    for split in args.split or SPLITS:
        if not (split_dir(split, root) / "episodes.json").exists() and args.split is None:
            continue
        try:
            count = check_split(split, root, progress=True)
        except (SceneError, UnsafeInputError) as error:
            print(f"FAILED {split}: {error}")
            failures += 1
        else:
            print(f"ok {split}: {count} episodes in {root or dataset_dir()}")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
