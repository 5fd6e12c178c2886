"""The published numbers of the paper this suite reproduces, shipped with the package.

``paper_results.json`` (beside this module) holds the tables of *Perception Matters: Enhancing
Embodied AI with Uncertainty-Aware Semantic Segmentation* (Prasanna, Honerkamp, Sirohi,
Welschehold, Burgard and Valada; ISRR 2024), copied from the paper: its ``citation`` field names
the paper, ``columns`` the fields of each row, and ``shortest_path`` / ``rl_policy`` the rows per
perception model (``emsanet``, ``segformer``, ``maskrcnn``) with the shortest-path expert and
with the paper's PPO agent. Rates are percent; FP / FN are detections per episode.

``scripts/compare_with_paper.py`` and ``scripts/rl_table_md.py`` print our tables beside it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from objnav_env.mapping.methods.configs import method_name

#: The shipped file (package data of ``objnav_env.evaluation``).
PAPER_RESULTS = Path(__file__).with_name("paper_results.json")

#: Our perception models and the paper's closest counterparts.
COUNTERPARTS = {
    "seg_rgbd": "emsanet",
    "seg_rgb": "segformer",
    "detector": "maskrcnn",
    "seg_rgbd_indomain": "emsanet",
    "seg_rgbd_fov58": "emsanet",
    "seg_rgb_indomain": "segformer",
    "detector_indomain": "maskrcnn",
    "noisy": "emsanet",
    "standin_emsanet": "emsanet",
    "standin_segformer": "segformer",
}

#: A results row's key in the paper's tables: (method name, calibrated, uncertainty found).
PaperKey = tuple[str, bool, bool]


def load_paper_results(path: Path | None = None) -> dict[str, Any]:
    """Read the paper's published results.

    Args:
        path: another file in the same format (default: the shipped :data:`PAPER_RESULTS`).

    Returns:
        The document: ``citation``, ``columns``, ``shortest_path``, ``rl_policy`` and
        ``calibration`` (another file may hold only some of the tables).

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValueError: the file is not a JSON object with ``columns`` and at least one table.
    """
    path = PAPER_RESULTS if path is None else Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"paper results file {path} not found")
    try:
        document = json.loads(path.read_text())
    except ValueError as error:
        raise ValueError(f"paper results file {path} is not JSON ({error})") from None
    if (
        not isinstance(document, dict)
        or "columns" not in document
        or not ("shortest_path" in document or "rl_policy" in document)
    ):
        raise ValueError(
            f"paper results file {path} needs 'columns' and a 'shortest_path' or 'rl_policy' table"
        )
    return document


def paper_rows(paper: dict[str, Any], table: str, model: str) -> dict[PaperKey, dict[str, Any]]:
    """The paper's rows of ``table`` ("shortest_path" or "rl_policy") for ``model``, keyed like
    :func:`paper_key`."""
    columns = paper["columns"]
    rows = paper.get(table, {}).get(model, [])
    return {(r[0], bool(r[1]), bool(r[2])): dict(zip(columns, r)) for r in rows}


def paper_key(row: dict[str, Any]) -> PaperKey | None:
    """The paper's key of one of our result rows: (method name, calibrated, uncertainty found
    decision); None for our own variants the paper has no row for."""
    if row["method"] == "weighted_averaging/complement":
        return None
    return method_name(row["method"]), bool(row["calibrated"]), bool(row["uncertainty_found"])
