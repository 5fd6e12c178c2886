"""The README's episode figure: two moments of one episode, each as the camera, its ground-truth
semantic frame and the aggregated bird's-eye semantic map, with the categories, the agent and
the goal in a legend.

usage: python scripts/figures/episode_figure.py [--out docs/episode.png] [--episode 10] [--steps 20,-1]

The shortest-path expert drives a val episode with ground-truth perception (the
``ground_truth`` method), reset by index as every evaluation is
(:func:`~objnav_env.evaluation.rollout.rollout`), so the figure is the same on every run.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Map colours (RGB, 0-1) of the cells without a category.
UNEXPLORED = (1.0, 1.0, 1.0)
EXPLORED = (0.86, 0.86, 0.86)
#: Marker colours of the agent, its path and the goal.
AGENT_COLOUR = "#00a2e8"
GOAL_COLOUR = "#ffd400"


@dataclass(frozen=True)
class Snapshot:
    """What the figure shows of one step of the episode.

    Attributes:
        step: steps taken so far (0: the reset).
        rgb: (H, W, 3) uint8 camera image.
        semantic: (H, W) ground-truth category indices of the camera image.
        labels: (rows, cols) aggregated category map (0: no category).
        explored: (rows, cols) bool explored cells.
        pose: world (x, y, yaw) of the agent, metres / radians.
        path: (N, 2) world x, y of the agent at every step so far, metres.
        done: the episode ended with this step.
        success: the episode succeeded (meaningful when ``done``).
    """

    step: int
    rgb: np.ndarray
    semantic: np.ndarray
    labels: np.ndarray
    explored: np.ndarray
    pose: tuple[float, float, float]
    path: np.ndarray
    done: bool
    success: bool


@dataclass(frozen=True)
class EpisodeContext:
    """What stays fixed over the episode.

    Attributes:
        episode: episode index in the split.
        scene: scene name.
        target: target category name.
        extent: world (x0, x1, y0, y1) of the map grid, metres.
        goal_mask: (rows, cols) bool map cells of the goal instances' footprints.
    """

    episode: int
    scene: str
    target: str
    extent: tuple[float, float, float, float]
    goal_mask: np.ndarray


def record_episode(
    episode: int, steps: list[int], width: int, height: int, split: str = "val"
) -> tuple[list[Snapshot], EpisodeContext]:
    """Run one episode of the shortest-path expert with ground-truth perception.

    Args:
        episode: episode index in ``split``.
        steps: the steps to keep; -1 (or a step past the episode's end) is its last step.
        width: camera width, pixels.
        height: camera height, pixels.
        split: the episode split.

    Returns:
        One snapshot per entry of ``steps`` (in that order), and the episode's context.
    """
    import gymnasium as gym

    import objnav_env  # noqa: F401 - registers the env IDs
    from objnav_env.agents import POLICIES
    from objnav_env.evaluation.rollout import rollout

    env = gym.make(
        "ObjNav-v0",
        split=split,
        perception="gt",
        method="ground_truth",
        width=width,
        height=height,
    )
    base = env.unwrapped
    policy = POLICIES.build("shortest_path", env=env)
    kept: dict[int, Snapshot] = {}
    path: list[tuple[float, float]] = []
    last: Snapshot | None = None
    try:
        for step in rollout(env, policy, episode):
            pose = base.pose
            path.append((pose.x, pose.y))
            if step.index in steps or step.done:
                frame = base.last_frame
                last = Snapshot(
                    step=step.index,
                    rgb=frame.rgb.copy(),
                    semantic=frame.semantic.copy(),
                    labels=base.method_map.labels().copy(),
                    explored=base.geometry.explored.copy(),
                    pose=(pose.x, pose.y, pose.yaw),
                    path=np.array(path),
                    done=step.done,
                    success=bool(step.info.get("success", False)),
                )
                kept[step.index] = last
        spec = base.episodes.episodes[episode]
        grid = base.map_grid
        nav = base.assets.grid
        goal_mask = np.zeros(grid.shape, dtype=bool)
        for instance in spec.goal_ids:
            cells = base.assets.footprints.get(instance)
            if cells is None or len(cells) == 0:
                continue
            xy = nav.cell_to_world(np.asarray(cells))
            col = np.floor((xy[:, 0] - grid.origin[0]) / grid.cell_size).astype(int)
            row = np.floor((xy[:, 1] - grid.origin[1]) / grid.cell_size).astype(int)
            inside = (row >= 0) & (row < grid.shape[0]) & (col >= 0) & (col < grid.shape[1])
            goal_mask[row[inside], col[inside]] = True
        x0, y0 = grid.origin
        context = EpisodeContext(
            episode=episode,
            scene=spec.scene,
            target=spec.target,
            extent=(
                x0,
                x0 + grid.shape[1] * grid.cell_size,
                y0,
                y0 + grid.shape[0] * grid.cell_size,
            ),
            goal_mask=goal_mask,
        )
    finally:
        env.close()
    assert last is not None, "the rollout yielded no step"
    return [kept.get(s, last) if s >= 0 else last for s in steps], context


def map_image(snapshot: Snapshot, palette: np.ndarray) -> np.ndarray:
    """(rows, cols, 3) float RGB of the aggregated map: categories in their palette colour,
    explored cells without one light grey, unexplored cells white (row 0 at the bottom)."""
    image = np.empty((*snapshot.labels.shape, 3))
    image[:] = UNEXPLORED
    image[snapshot.explored] = EXPLORED
    mapped = snapshot.labels > 0
    image[mapped] = palette[snapshot.labels[mapped]] / 255.0
    return image


def map_window(
    snapshots: list[Snapshot], context: EpisodeContext, margin: float = 0.5
) -> tuple[float, float, float, float]:
    """World (x0, x1, y0, y1) of the map cells the figure shows: the explored cells, the path
    and the goal of every snapshot, ``margin`` metres around them, within the map grid."""
    x0, x1, y0, y1 = context.extent
    rows, cols = context.goal_mask.shape
    shown = context.goal_mask.copy()
    for snapshot in snapshots:
        shown |= snapshot.explored
    cell = (x1 - x0) / cols
    r, c = np.nonzero(shown)
    if r.size == 0:
        return context.extent
    points = np.concatenate(
        [np.stack([x0 + (c + 0.5) * cell, y0 + (r + 0.5) * cell], axis=1)]
        + [s.path for s in snapshots]
    )
    lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
    return (max(x0, lo[0]), min(x1, hi[0]), max(y0, lo[1]), min(y1, hi[1]))


def draw_figure(
    snapshots: list[Snapshot], context: EpisodeContext, out: Path, dpi: int = 100
) -> None:
    """Draw one row per snapshot (camera | semantics | map) and the legends to ``out``.

    Args:
        snapshots: the moments to draw, top to bottom.
        context: the episode they belong to.
        out: PNG path.
        dpi: pixels per inch of the PNG (the figure is 10 inches wide).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from objnav_env.core.categories import CATEGORIES
    from objnav_env.envs.rendering import PALETTE, colorize

    window = map_window(snapshots, context)
    camera_aspect = snapshots[0].rgb.shape[1] / snapshots[0].rgb.shape[0]
    map_aspect = (window[1] - window[0]) / (window[3] - window[2])
    fig, axes = plt.subplots(
        len(snapshots),
        3,
        figsize=(10, 1.9 + 2.9 * len(snapshots)),
        width_ratios=[camera_aspect, camera_aspect, max(map_aspect, 1.0)],
        squeeze=False,
        layout="constrained",
    )
    x0, x1, y0, y1 = context.extent
    rows, cols = context.goal_mask.shape
    centres_x = x0 + (np.arange(cols) + 0.5) * (x1 - x0) / cols
    centres_y = y0 + (np.arange(rows) + 0.5) * (y1 - y0) / rows
    for row, snapshot in zip(axes, snapshots):
        moment = f"step {snapshot.step}"
        if snapshot.done:
            moment += "\n(end: success)" if snapshot.success else "\n(end: failure)"
        row[0].imshow(snapshot.rgb, interpolation="nearest")
        row[0].set_title("camera (RGB)", fontsize=10)
        row[0].set_ylabel(moment, fontsize=11, fontweight="bold")
        row[1].imshow(colorize(snapshot.semantic), interpolation="nearest")
        row[1].set_title("semantics (ground truth)", fontsize=10)
        for ax in row[:2]:
            ax.set_xticks([])
            ax.set_yticks([])
        ax = row[2]
        ax.imshow(
            map_image(snapshot, PALETTE),
            origin="lower",
            extent=context.extent,
            interpolation="nearest",
        )
        if context.goal_mask.any():
            ax.contour(
                centres_x,
                centres_y,
                context.goal_mask.astype(float),
                levels=[0.5],
                colors=GOAL_COLOUR,
                linewidths=2.0,
            )
        ax.plot(*snapshot.path.T, color=AGENT_COLOUR, linewidth=1.5)
        x, y, yaw = snapshot.pose
        ax.annotate(
            "",
            xy=(x + 0.9 * np.cos(yaw), y + 0.9 * np.sin(yaw)),
            xytext=(x, y),
            arrowprops={"arrowstyle": "-|>", "color": "black", "linewidth": 1.5},
        )
        ax.plot(x, y, "o", color=AGENT_COLOUR, markersize=8, markeredgecolor="black")
        ax.set_xlim(window[0], window[1])
        ax.set_ylim(window[2], window[3])
        ax.set_title("semantic map (bird's-eye)", fontsize=10)
        ax.set_xlabel("x (m)", fontsize=9)
        ax.set_ylabel("y (m)", fontsize=9)
        ax.tick_params(labelsize=8)
    seen: set[int] = set()
    for snapshot in snapshots:
        seen |= set(np.unique(snapshot.semantic).tolist())
        seen |= set(np.unique(snapshot.labels[snapshot.explored]).tolist())
    if not any((s.semantic == 0).any() for s in snapshots):
        seen.discard(0)  # a map cell without a category is drawn as explored or not
    categories = [
        Patch(
            facecolor=PALETTE[index] / 255.0,
            edgecolor="black",
            label="nothing hit (void)" if index == 0 else CATEGORIES[index].replace("_", " "),
        )
        for index in sorted(seen)
    ]
    marks = [
        Line2D(
            [],
            [],
            marker="o",
            linestyle="none",
            color=AGENT_COLOUR,
            markeredgecolor="black",
            label="agent (arrow: heading)",
        ),
        Line2D([], [], color=AGENT_COLOUR, linewidth=1.5, label="agent's path so far"),
        Patch(
            facecolor="none",
            edgecolor=GOAL_COLOUR,
            linewidth=2.0,
            label=f"goal: every {context.target.replace('_', ' ')}",
        ),
        Patch(facecolor=EXPLORED, edgecolor="black", label="explored, no category"),
        Patch(facecolor=UNEXPLORED, edgecolor="black", label="unexplored"),
    ]
    fig.suptitle(
        f"One episode (val episode {context.episode}, scene {context.scene}): find a "
        f"{context.target.replace('_', ' ')}\nshortest-path expert, ground-truth perception",
        fontsize=11,
    )
    legend = {"fontsize": 9, "title_fontsize": 9, "frameon": False}
    fig.legend(
        handles=categories,
        title="categories (semantics and map colours)",
        loc="outside lower left",
        ncol=4,
        **legend,
    )
    fig.legend(handles=marks, title="map marks", loc="outside lower right", ncol=2, **legend)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)


def parse_steps(text: str) -> list[int]:
    """``"20,-1"`` → ``[20, -1]``; -1 is the episode's last step."""
    try:
        steps = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"steps must be comma-separated ints, got {text!r}"
        ) from None
    if not steps or any(s < -1 for s in steps):
        raise argparse.ArgumentTypeError(f"steps must be >= 0 or -1 (the last), got {text!r}")
    return steps


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("docs/episode.png"), help="PNG to write")
    parser.add_argument("--episode", type=int, default=10, help="val episode index (default 10)")
    parser.add_argument(
        "--steps",
        type=parse_steps,
        default=[20, -1],
        help="comma-separated steps, one row each; -1 is the last (default 20,-1)",
    )
    parser.add_argument("--width", type=int, default=320, help="camera width, pixels")
    parser.add_argument("--height", type=int, default=240, help="camera height, pixels")
    parser.add_argument("--dpi", type=int, default=100, help="PNG pixels per inch (10 in wide)")
    args = parser.parse_args(argv)
    snapshots, context = record_episode(args.episode, args.steps, args.width, args.height)
    draw_figure(snapshots, context, args.out, args.dpi)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
