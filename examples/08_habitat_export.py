"""Export a split as Habitat ObjectNav-v1 episodes (JSON.gz) with its apartments as meshes,
and read the episodes back.

Positions and rotations are converted to Habitat's frame (y up, agents facing -z); the
episodes, goals, view points and distances can then be compared with Habitat tooling. Each
apartment is written as a .glb mesh with its semantic objects (HM3D's layout, under
``<out>/scene_datasets``), and each episode's ``scene_id`` names its mesh.

    python examples/08_habitat_export.py --split val --out runs/examples/habitat
"""

from __future__ import annotations

import argparse
import gzip
import json
from pathlib import Path

from objnav_env.scene.dataset.habitat import export_habitat, import_habitat
from objnav_env.scene.dataset.library import load_split


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--split", default="val")
    parser.add_argument("--out", type=Path, default=Path("runs/examples/habitat"))
    args = parser.parse_args()

    ours = load_split(args.split)
    written = export_habitat(ours, args.out)
    scenes = len(ours.goals)
    print(
        f"wrote {1 + scenes} episode files under {args.out / args.split} (split + content per scene)"
    )
    print(f"wrote {len(written) - 1 - scenes} scene files under {args.out / 'scene_datasets'}")
    with gzip.open(written[1], "rt") as stream:
        episode = json.load(stream)["episodes"][0]
    print(
        "first Habitat episode:",
        json.dumps(
            {
                k: episode[k]
                for k in (
                    "episode_id",
                    "scene_id",
                    "start_position",
                    "start_rotation",
                    "object_category",
                    "info",
                )
            }
        ),
    )

    back = import_habitat(written[0])
    same = [(e.episode_id, e.target, e.goal_ids) for e in back.episodes] == [
        (e.episode_id, e.target, e.goal_ids) for e in ours.episodes
    ]
    print(f"read back {len(back.episodes)} episodes; ids, targets and goals unchanged: {same}")


if __name__ == "__main__":
    main()
