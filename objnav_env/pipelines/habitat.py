"""Command line: export a split to Habitat's ObjectNav-v1 format, or import a Habitat split file.

Usage::

    python -m objnav_env.pipelines.habitat export --split val --out data/objectnav_hab
    python -m objnav_env.pipelines.habitat export --split val --out data/objectnav_hab --no-meshes
    python -m objnav_env.pipelines.habitat import data/objectnav/val/val.json.gz --out my_scenes

The format and its frames are described in :mod:`objnav_env.scene.dataset.habitat`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from objnav_env.pipelines._parser import CommandParser
from objnav_env.scene.dataset.episodes import save_episodes
from objnav_env.scene.dataset.habitat import SCENES_DIR, export_habitat, import_habitat
from objnav_env.scene.dataset.library import SPLITS, load_split
from objnav_env.scene.spec import SceneError


def main(argv: list[str] | None = None) -> int:
    """Command line: ``export`` a split of ours, or ``import`` a Habitat split file."""
    parser = CommandParser(
        prog="python -m objnav_env.pipelines.habitat",
        description="Export episodes to / import them from Habitat's ObjectNav-v1 dataset format (json.gz).",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    export = commands.add_parser(
        "export",
        help="write <out>/<split>/<split>.json.gz, content/<scene>.json.gz and the scenes as "
        ".glb meshes",
    )
    export.add_argument("--split", choices=SPLITS, required=True, help="split to export")
    export.add_argument(
        "--dataset-dir",
        type=Path,
        default=None,
        help="dataset folder (default: the shipped scenes/)",
    )
    export.add_argument("--out", type=Path, required=True, help="output dataset root")
    export.add_argument(
        "--scenes-dir",
        type=Path,
        default=None,
        help="where the scene meshes go, the folder scene_id is relative to "
        "(default: <out>/scene_datasets)",
    )
    export.add_argument("--no-meshes", action="store_true", help="write the episode files only")
    load = commands.add_parser(
        "import", help="write <out>/<split>/episodes.json from a Habitat split file"
    )
    load.add_argument("file", type=Path, help="the split file, e.g. data/objectnav/val/val.json.gz")
    load.add_argument("--out", type=Path, required=True, help="output dataset root")
    load.add_argument("--split", default=None, help="split name (default: from the file name)")
    args = parser.parse_args(argv)
    try:
        if args.command == "export":
            episodes = load_split(args.split, str(args.dataset_dir) if args.dataset_dir else None)
            paths = export_habitat(
                episodes,
                args.out,
                dataset_dir=args.dataset_dir,
                scenes_dir=args.scenes_dir,
                meshes=not args.no_meshes,
            )
            for path in paths:
                print(f"wrote {path}")
            print(
                f"{len(episodes.episodes)} episodes of {len(episodes.goals)} scenes (split {episodes.split})"
            )
            if not args.no_meshes:
                scenes_dir = args.scenes_dir or args.out / SCENES_DIR
                print(f"scene_id is relative to {scenes_dir} (Habitat's dataset.scenes_dir)")
        else:
            episodes = import_habitat(args.file, args.split)
            folder = args.out / episodes.split
            folder.mkdir(parents=True, exist_ok=True)
            target = folder / "episodes.json"
            save_episodes(episodes, target)
            print(
                f"wrote {target}: {len(episodes.episodes)} episodes of {len(episodes.goals)} scenes"
            )
            print(
                f"scene files were not copied: the env needs <scene>.json in {folder} for each of "
                f"{', '.join(episodes.scenes)}"
            )
    except (SceneError, ValueError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
