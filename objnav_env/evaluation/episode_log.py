"""A per-run log of finished episodes, so that a killed evaluation loses at most the episode it
was running.

``evaluate.py --out results/x.json`` appends one JSON line per finished episode to
``results/x.episodes.jsonl``, flushed and synced to disk each time. Its first line is a header
naming the evaluation (settings, policy, tuning, methods); every further line is
``{"index": i, "records": {method key: record}}``. A line cut short by a kill is ignored.
``evaluate.py --resume`` reads the log back and runs only the episodes it lacks; since each
episode is deterministic, the final file equals that of a run never interrupted.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any, TextIO

from objnav_env.evaluation.identity import differences, settings_differences

#: Suffix of the log beside a results JSON.
LOG_SUFFIX = ".episodes.jsonl"


def log_path(results: Path) -> Path:
    """The episode log of a results JSON: ``x.json`` → ``x.episodes.jsonl``."""
    return results.with_name(results.stem + LOG_SUFFIX)


def logged_episodes(path: Path) -> int:
    """How many episode lines a log holds (0 when there is none): its lines but the header."""
    return max(len(path.read_text().splitlines()) - 1, 0) if path.is_file() else 0


def read_log(path: Path) -> tuple[dict[str, Any] | None, dict[str, dict[int, dict[str, Any]]]]:
    """(header, ``{method key: {episode index: record}}``) of a log; (None, {}) if there is none.

    A last line a kill cut short is ignored. A damaged line elsewhere is skipped with a warning
    naming it (its episode runs again); every good line is kept.

    Raises:
        ValueError: the file is not an episode log.
    """
    if not path.is_file():
        return None, {}
    header: dict[str, Any] | None = None
    records: dict[str, dict[int, dict[str, Any]]] = {}
    lines = path.read_text(errors="replace").split("\n")
    lines.pop()  # "" when the file ends with a newline, else the line a kill cut short
    for number, line in enumerate(lines, start=1):
        try:
            entry = json.loads(line)
            if number == 1:
                header = entry["header"]
                continue
            index = int(entry["index"])
            logged = {str(key): dict(record) for key, record in entry["records"].items()}
        except (ValueError, KeyError, TypeError, AttributeError) as error:
            if number == 1:
                raise ValueError(
                    f"{path} is not an episode log (its first line is not a header); move it away "
                    "or pass --force to start afresh"
                ) from None
            warnings.warn(
                f"{path}, line {number}, is damaged ({type(error).__name__}: {error}); skipped, so its "
                "episode runs again",
                stacklevel=2,
            )
            continue
        for key, record in logged.items():
            records.setdefault(key, {})[index] = record
    return header, records


class EpisodeLog:
    """Appends finished episodes to a log, one synced line each.

    Args:
        path: the log file.
        header: what identifies the evaluation (checked by :meth:`check_header` on resume).
        append: keep the episodes already in the file (a resumed run); else start it afresh.
    """

    def __init__(self, path: Path, header: dict[str, Any], append: bool = False) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        if append and path.is_file():
            _drop_cut_line(path)
            self._stream: TextIO = path.open("a")
        else:
            self._stream = path.open("w")
            self._write({"header": header})

    def __call__(self, index: int, records: dict[str, dict[str, Any]]) -> None:
        """Log episode ``index``'s records (the evaluation's ``on_records`` callback)."""
        self._write({"index": int(index), "records": records})

    def _write(self, entry: dict[str, Any]) -> None:
        self._stream.write(json.dumps(entry) + "\n")
        self._stream.flush()
        os.fsync(self._stream.fileno())

    def close(self) -> None:
        self._stream.close()

    def __enter__(self) -> EpisodeLog:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def check_header(path: Path, header: dict[str, Any] | None, expected: dict[str, Any]) -> None:
    """Refuse a log written by another evaluation.

    Raises:
        ValueError: naming every field that differs, with both values.
    """
    if header is None:
        return
    theirs = json.loads(json.dumps(header))
    mine = json.loads(json.dumps(expected))
    changed = differences(
        {k: v for k, v in theirs.items() if k != "settings"},
        {k: v for k, v in mine.items() if k != "settings"},
    )
    changed += [
        f"settings.{line}"
        for line in settings_differences(theirs.get("settings", {}), mine.get("settings", {}))
    ]
    if changed:
        raise ValueError(f"{path} logs another evaluation: it differs in " + "; ".join(changed))


def _drop_cut_line(path: Path) -> None:
    """Truncate a last line a kill cut short, so that appended lines start on a fresh line."""
    content = path.read_bytes()
    if content and not content.endswith(b"\n"):
        path.write_bytes(content[: content.rfind(b"\n") + 1])
