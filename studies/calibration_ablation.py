"""The paper's calibration ablation with one fixed threshold for both calibrations.

The shipped tables tune ``max_uncertainty`` (ξ) separately for ``averaging`` and
``averaging/uncalibrated``, which lets the threshold absorb the temperature. This runs both
at the *same* ξ for a list of thresholds, every configuration as one more map on one shared
shortest-path rollout per episode (arrival protocol), and writes SR/FPR/FNR with standard
errors per (ξ, calibration).

Example:
    python -m studies.calibration_ablation --perception seg_rgbd --episodes 100 \\
        --out docs/results/calibration_fixed_threshold_seg_rgbd.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from objnav_env.agents import POLICIES
from objnav_env.core.metrics import summarize
from objnav_env.evaluation.shared import evaluate_shared, shared_env
from objnav_env.mapping.methods.configs import MethodConfig
from objnav_env.mapping.pipeline import TrackedMethod
from objnav_env.pipelines._parser import CommandParser


def ablation(
    perception: str,
    thresholds: list[float],
    episodes: int,
    method: str = "averaging",
    progress: bool = True,
) -> dict[str, dict]:
    """``{"<method>/<cal|uncal>@<ξ>": summary row}`` on the first ``episodes`` val episodes."""
    env = shared_env(split="val", perception=perception)
    policy = POLICIES.build("shortest_path", env=env)
    rows = [
        TrackedMethod.build(
            MethodConfig(method, calibrated=calibrated),
            perception,
            {"max_uncertainty": xi},
            key=f"{method}/{'cal' if calibrated else 'uncal'}@{xi:g}",
        )
        for xi in thresholds
        for calibrated in (True, False)
    ]
    records = evaluate_shared(
        env,
        policy,
        rows,
        list(range(episodes)),
        progress,
        "fixed-threshold ablation",
        protocol="arrival",
    )
    env.close()
    return {row.key: summarize(records[row.key]) for row in rows}


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--perception", required=True, help="a perception model with a fitted temperature"
    )
    parser.add_argument(
        "--method", default="averaging", help="an uncertainty-found method (default averaging)"
    )
    parser.add_argument(
        "--thresholds", default="0.3,0.4,0.5,0.6,0.7", help="comma-separated ξ values"
    )
    parser.add_argument(
        "--episodes", type=int, default=100, help="first N val episodes (default 100)"
    )
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    thresholds = [float(v) for v in args.thresholds.split(",")]
    if not all(0.0 <= xi <= 1.0 for xi in thresholds):
        parser.error(f"thresholds must lie in [0, 1], got {thresholds}")
    rows = ablation(args.perception, thresholds, args.episodes, args.method, not args.no_progress)
    for key, row in rows.items():
        print(
            f"{key:28s} SR {row['SR']:6.2f} ± {row['SR_se']:.2f}  FPR {row['FPR']:6.2f}  FNR {row['FNR']:6.2f}"
        )
    command = "python -m studies.calibration_ablation " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(
        json.dumps(
            {
                "perception": args.perception,
                "episodes": args.episodes,
                "command": command,
                "rows": rows,
            },
            indent=1,
        )
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
