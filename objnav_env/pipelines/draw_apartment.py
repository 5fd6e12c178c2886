"""Draw the top-down layout of one generated apartment to a PNG.

Usage::

    python -m objnav_env.pipelines.draw_apartment --seed 3 --out apt.png [--free]
"""

from __future__ import annotations

import cv2

from objnav_env.pipelines._parser import CommandParser
from objnav_env.scene.generation.config import GeneratorConfig
from objnav_env.scene.generation.generator import generate_apartment
from objnav_env.scene.topdown import draw_topdown


def main(argv: list[str] | None = None) -> None:
    """CLI: draw the top-down layout of one apartment to a PNG."""
    parser = CommandParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="apt.png")
    parser.add_argument("--px-per-m", type=float, default=60.0)
    parser.add_argument("--free", action="store_true", help="overlay the walkable grid")
    args = parser.parse_args(argv)
    scene = generate_apartment(args.seed)
    cv2.imwrite(
        args.out,
        draw_topdown(
            scene, args.px_per_m, show_free=args.free, robot_radius=GeneratorConfig().robot_radius
        ),
    )
    n_rooms, n_obj = len(scene.rooms), sum(o.category != "door_frame" for o in scene.objects)
    print(
        f"{scene.name}: {scene.area:.1f} m^2, {n_rooms} rooms, {len(scene.doorways)} doorways, {n_obj} furniture -> {args.out}"
    )


if __name__ == "__main__":
    main()
