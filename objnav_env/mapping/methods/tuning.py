"""Where the methods' data lives: tuned parameters and Stubborn classifiers (``tuned/``).

The files are written by the offline pipelines (``python -m objnav_env.pipelines.tune_methods``,
``python -m objnav_env.pipelines.fit_stubborn``, each with ``--update-shipped``) and read by the
method specs
(:mod:`objnav_env.mapping.methods.configs`) and the Stubborn method.
"""

from __future__ import annotations

from pathlib import Path

#: The folder of shipped tuned parameters and Stubborn classifiers.
TUNED_DIR = Path(__file__).parent / "tuned"

#: Tuning profiles: which policy's success the parameters were tuned for. ``shortest_path``
#: (the paper's: the expert, released arrival protocol) in ``<perception>.json``;
#: ``search`` (the uncertainty-aware frontier explorer, which searches the whole
#: apartment and so passes many more look-alikes) in ``<perception>.search.json``;
#: ``agent`` (the ground-truth-trained PPO agent ``ppo_scratch``, with the methods it is
#: evaluated with) in ``<perception>.agent.json``. A method without a row in a profile takes
#: its ``shortest_path`` row.
TUNINGS = ("shortest_path", "search", "agent")


def tuned_path(perception: str, folder: Path | None = None, tuning: str = "shortest_path") -> Path:
    """The tuned-parameter file of a perception model for a tuning profile."""
    if tuning not in TUNINGS:
        raise ValueError(f"unknown tuning {tuning!r}; known: {', '.join(TUNINGS)}")
    suffix = "" if tuning == "shortest_path" else f".{tuning}"
    return (folder or TUNED_DIR) / f"{perception}{suffix}.json"


def classifier_path(name: str) -> Path:
    """Resolve a classifier file name: absolute paths as given, bare names in :data:`TUNED_DIR`."""
    path = Path(name)
    return path if path.is_absolute() or path.parent != Path(".") else TUNED_DIR / path
