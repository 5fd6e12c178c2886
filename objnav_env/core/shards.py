"""Per-episode shards, so that a killed data collection keeps every episode it finished.

A collection writes each finished episode's arrays to ``<folder>/episode_<index>.npz`` (to a
temporary name, then renamed: a shard is complete or absent) and, when every episode is done,
joins them into its output. Run again after a kill, it loads the shards it has and collects
only the others; since each episode is collected from its own seed, the joined output equals
that of a run never interrupted. ``<folder>/settings.json`` records what is collected, and a
folder of another collection is refused.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np


class EpisodeShards:
    """The shard folder of one collection.

    Args:
        folder: where the shards live (created if needed).
        settings: what identifies the collection (JSON-ready); must match a folder's earlier ones.

    Raises:
        ValueError: ``folder`` holds shards of a collection with other settings.
    """

    def __init__(self, folder: Path, settings: dict[str, Any]) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        recorded = self.folder / "settings.json"
        settings = json.loads(json.dumps(settings))
        if recorded.is_file():
            earlier = json.loads(recorded.read_text())
            if earlier != settings:
                raise ValueError(
                    f"{self.folder} holds shards of another collection ({earlier}); this one is {settings}: "
                    "delete the folder or give another output"
                )
        else:
            recorded.write_text(json.dumps(settings, indent=1))

    def path(self, index: int) -> Path:
        return self.folder / f"episode_{int(index):06d}.npz"

    def has(self, index: int) -> bool:
        return self.path(index).is_file()

    def save(self, index: int, arrays: dict[str, np.ndarray]) -> None:
        """Keep episode ``index``'s arrays (atomically)."""
        temporary = self.folder / f".episode_{int(index):06d}.partial.npz"
        np.savez(temporary, **arrays)
        os.replace(temporary, self.path(index))

    def load(self, index: int) -> dict[str, np.ndarray]:
        with np.load(self.path(index)) as data:
            return {key: data[key] for key in data.files}
