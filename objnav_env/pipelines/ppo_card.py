"""Ship a trained run as a named checkpoint with its training card.

Copies ``RUN/<which>.zip`` to ``OUT/<name>.zip`` with the run's settings (``<name>.json``), draws
the learning curve (``<name>_curve.png``: PPO's validation curve from ``RUN/curve.json``, else the
imitation's losses from ``RUN/<which>.losses.json``) and writes the card (``<name>.md``): recipe,
steps, wall time, machine, final val metrics. ``OUT`` is ``--out`` (default ``RUN/card``);
``--update-shipped`` ships into ``agents/ppo/checkpoints/`` instead.

The recipe and cost sections come from ``--history``, a JSON written by hand for the run
(``{"stages": [text, ...], "cost": {what: how long}}``; ``curve_title`` and ``trained_with``
are optional): no command writes it, since it tells the story of the whole recipe. The shipped
checkpoints keep theirs beside them (``agents/ppo/checkpoints/<name>.history.json``).

Example:
    python -m objnav_env.pipelines.ppo_card runs/ppo/hint --name ppo_gt \
        --history agents/ppo/checkpoints/ppo_gt.history.json --update-shipped
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import zipfile
from pathlib import Path
from typing import Any

from objnav_env.agents.ppo.policy import CHECKPOINT_DIR
from objnav_env.pipelines._outputs import add_update_shipped, output_path
from objnav_env.pipelines._parser import CommandParser
from objnav_env.training.curves import plot_curve


def plot_imitation_curve(losses: dict[str, Any], path: Path, title: str) -> None:
    """The imitation's learning curve: per-epoch mean action and value MSE on the teacher data
    (``ppo_imitation pretrain``'s ``<out>.losses.json``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = [e["epoch"] for e in losses["epochs"]]
    fig, action_ax = plt.subplots(figsize=(5, 3))
    action_ax.plot(
        epochs,
        [e["action_mse"] for e in losses["epochs"]],
        marker="o",
        color="tab:blue",
        label="action MSE",
    )
    action_ax.set_xlabel("imitation epoch")
    action_ax.set_ylabel("action MSE", color="tab:blue")
    value_ax = action_ax.twinx()
    value_ax.plot(
        epochs,
        [e["value_mse"] for e in losses["epochs"]],
        marker="s",
        color="tab:orange",
        label="value MSE",
    )
    value_ax.set_ylabel("value MSE", color="tab:orange")
    action_ax.set_title(f"{title}: imitation on {losses['samples']} teacher samples", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def machine() -> str:
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {platform.system()} (no GPU)"


#: The member of an SB3 checkpoint zip that holds the optimizer's state (Adam's moments).
OPTIMIZER_MEMBER = "policy.optimizer.pth"


def copy_without_optimizer_moments(source: Path, target: Path) -> None:
    """Copy an SB3 checkpoint, keeping the optimizer's settings but not its per-parameter state.

    The policy's weights are copied byte for byte, so evaluation is unchanged. Adam's moments,
    twice the weights' size, are what make a 128-px checkpoint 8.7 MB instead of 3.4 MB.
    Fine-tuning from the copy (``train.py --init``) loads weights only, as before. A run
    resumed from it would restart Adam's moments from zero.
    """
    import io

    import torch

    with (
        zipfile.ZipFile(source) as original,
        zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED) as stripped,
    ):
        for member in original.infolist():
            data = original.read(member)
            if member.filename == OPTIMIZER_MEMBER:
                state = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
                buffer = io.BytesIO()
                torch.save({**state, "state": {}}, buffer)
                data = buffer.getvalue()
            stripped.writestr(member, data)


def write_card(
    run: Path,
    name: str,
    which: str,
    history: dict[str, Any],
    final: dict[str, Any] | None,
    folder: Path | None = None,
    optimizer_state: bool = True,
) -> Path:
    """Ship ``run``'s checkpoint ``which`` as ``name`` into ``folder`` with its card.

    Args:
        run: a ``train.py --out`` folder (``settings.json``, ``<which>.zip``).
        name: the checkpoint's name.
        which: the run's checkpoint to ship (``best``, ``latest``, ``bc0``, ...).
        history: the recipe text (``stages``, ``cost``; optional ``curve_title``, ``trained_with``).
        final: the final evaluation's row (with ``rows`` and ``command``), or None.
        folder: where to write (default: the shipped ``agents/ppo/checkpoints/``).
        optimizer_state: keep the optimizer's moments in the shipped zip; False ships the
            weights alone (:func:`copy_without_optimizer_moments`).

    Returns:
        The card's path.
    """
    folder = CHECKPOINT_DIR if folder is None else folder
    folder.mkdir(parents=True, exist_ok=True)
    if optimizer_state:
        shutil.copy(run / f"{which}.zip", folder / f"{name}.zip")
    else:
        copy_without_optimizer_moments(run / f"{which}.zip", folder / f"{name}.zip")
    shutil.copy(run / "settings.json", folder / f"{name}.json")
    curve = json.loads((run / "curve.json").read_text()) if (run / "curve.json").is_file() else []
    if curve:
        title = history.get("curve_title", f"{name}: PPO fine-tuning on ground truth")
        plot_curve(curve, folder / f"{name}_curve.png", title)
    losses_path = run / f"{which}.losses.json"
    losses = json.loads(losses_path.read_text()) if losses_path.is_file() and not curve else None
    if losses:
        plot_imitation_curve(losses, folder / f"{name}_curve.png", history.get("curve_title", name))
    settings = json.loads((run / "settings.json").read_text())
    ego_maps = settings.get("env_options", {}).get("ego_maps", {})
    hint = bool(ego_maps.get("frontier_hint"))
    lines = [
        f"# PPO checkpoint `{name}`",
        "",
        'Search policy over ego-centric map crops (`observation="ego_maps"`'
        + (
            ", showing the method's belief: accepted / candidate / rejected target cells and uncertainty"
            if ego_maps.get("belief")
            else ""
        )
        + (", with the frontier planner's waypoint as a hint in the task vector" if hint else "")
        + "), trained with",
        history.get(
            "trained_with",
            'ground-truth semantics (`perception="gt"`, `method="ground_truth"`)',
        )
        + ".",
        "",
        "## Recipe",
        "",
    ]
    for stage in history.get("stages", []):
        lines.append(f"- {stage}")
    lines += ["", "## Settings", "", "```json", json.dumps(settings, indent=1), "```", ""]
    lines += ["## Cost", "", f"- machine: {machine()}"]
    for key, value in history.get("cost", {}).items():
        lines.append(f"- {key}: {value}")
    if curve:
        episodes, limit = (
            settings.get("eval_episodes"),
            settings.get("env_options", {}).get("task", {}).get("max_steps", 1000),
        )
        lines += [
            "",
            f"## Learning curve (first {episodes} val episodes, step limit {limit})",
            "",
            f"![curve]({name}_curve.png)",
            "",
        ]
        # a point without "actions" predates sampled evaluation: its actions were the mean
        lines += ["| PPO steps | SR | SPL | actions |", "|---|---|---|---|"] + [
            f"| {p['steps']} | {p['SR']:.1f} | {p['SPL']:.1f} | {p.get('actions', 'mean')} |"
            for p in curve
        ]
    if losses:
        lines += [
            "",
            f"## Learning curve (imitation, {losses['samples']} samples, learning rate {losses['learning_rate']:g})",
            "",
            f"![curve]({name}_curve.png)",
            "",
        ]
        lines += ["| epoch | action MSE | value MSE |", "|---|---|---|"]
        lines += [
            f"| {e['epoch']} | {e['action_mse']:.4f} | {e['value_mse']:.2f} |"
            for e in losses["epochs"]
        ]
    if final:
        lines += [
            "",
            "## Final val metrics",
            "",
            "| perception | method | episodes | SR | FPR | FNR | SPL | SoftSPL |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for row in final.get("rows", [final]):
            values = (f"{row[k]:.1f}" for k in ("SR", "FPR", "FNR", "SPL", "SoftSPL"))
            lines.append(
                "| "
                + " | ".join(
                    [
                        row.get("perception", ""),
                        row.get("method", ""),
                        str(row["episodes"]),
                        *values,
                    ]
                )
                + " |"
            )
        if final.get("command"):
            lines.append(f"\nCommand: `{final['command']}`")
    card = folder / f"{name}.md"
    card.write_text("\n".join(lines) + "\n")
    return card


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="train.py --out folder")
    parser.add_argument("--name", required=True, help="checkpoint name")
    parser.add_argument(
        "--which",
        default="best",
        help="the run's checkpoint to ship: best, latest or an imitation output such as bc0",
    )
    parser.add_argument(
        "--history",
        type=Path,
        help="hand-written JSON with 'stages' (list of text) and 'cost' (dict), "
        "e.g. agents/ppo/checkpoints/ppo_gt.history.json",
    )
    parser.add_argument("--final", type=Path, help="evaluate.py --out JSON of the final evaluation")
    parser.add_argument("--out", type=Path, help="folder to write to (default RUN/card)")
    parser.add_argument(
        "--weights-only",
        action="store_true",
        help="ship the policy's weights without Adam's moments (a third of the size; "
        "evaluation is unchanged, a resumed run would restart the moments)",
    )
    add_update_shipped(parser, "checkpoint and card in agents/ppo/checkpoints/")
    args = parser.parse_args(argv)
    folder = output_path(
        parser, args.out, args.update_shipped, shipped=CHECKPOINT_DIR, default=args.run / "card"
    )
    if not (args.run / f"{args.which}.zip").is_file():
        parser.error(
            f"no checkpoint {args.run / f'{args.which}.zip'} (--which names a .zip in the run folder)"
        )
    for flag, path in (("--history", args.history), ("--final", args.final)):
        if path is not None and not path.is_file():
            parser.error(f"{flag}: no file {path}")
    history = json.loads(args.history.read_text()) if args.history else {}
    final = None
    if args.final:
        data = json.loads(args.final.read_text())
        final = {**data["rows"][0], "command": data.get("command", "")}
        if len(data["rows"]) > 1:
            final["rows"] = data["rows"]
    card = write_card(
        args.run, args.name, args.which, history, final, folder, not args.weights_only
    )
    print(f"wrote {card}")


if __name__ == "__main__":
    main()
