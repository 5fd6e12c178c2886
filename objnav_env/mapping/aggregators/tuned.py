"""Where the methods' data lives: tuned parameters and Stubborn classifiers (``tuned/``).

The files are written by the offline pipelines (``python -m objnav_env.pipelines.tune_methods``,
``python -m objnav_env.pipelines.fit_stubborn``) and read by the method specs
(:mod:`objnav_env.mapping.aggregators.methods`) and the Stubborn aggregator.
"""

from __future__ import annotations

from pathlib import Path

#: The folder of shipped tuned parameters and Stubborn classifiers.
TUNED_DIR = Path(__file__).parent / "tuned"


def tuned_path(perception: str, folder: Path | None = None) -> Path:
    """The tuned-parameter file of a perception model."""
    return (folder or TUNED_DIR) / f"{perception}.json"


def classifier_path(name: str) -> Path:
    """Resolve a classifier file name: absolute paths as given, bare names in :data:`TUNED_DIR`."""
    path = Path(name)
    return path if path.is_absolute() or path.parent != Path(".") else TUNED_DIR / path
