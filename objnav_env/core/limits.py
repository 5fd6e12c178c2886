"""Caps on what the suite reads from files others share, and the one error that refuses them.

A checkpoint, an episode file, a scene manifest or a mesh someone sends you is read within
fixed bounds: its size after decompression, its count of meshes and triangles. Each bound is a
:class:`Limit` with a documented default (:data:`LIMITS`) and one override, an environment
variable (``OBJNAV_MAX_...``) read when the file is read, so a command, a library call and a
worker process all see the same value. Going over a bound raises :class:`UnsafeInputError`,
whose one-line message names the file, the bound and the variable that raises it, e.g.
``data/x.json.gz: decompresses to more than 256 MiB (limit OBJNAV_MAX_JSON_MB=256; set it
higher to read this file)``.

:func:`read_bounded` is the one reader of (optionally gzip-compressed) documents: it stops
decompressing at the cap, so a gzip bomb costs at most the cap in memory and time.
"""

from __future__ import annotations

import gzip
import os
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

GZIP_MAGIC = b"\x1f\x8b"
_MIB = 1 << 20
_CHUNK = 1 << 20


#: Set to 1 (``--trust-checkpoint`` on the commands) to load PPO checkpoints with SB3's own
#: unpickler: for a checkpoint whose pickles hold more than data, from an author you trust.
TRUST_CHECKPOINTS = "OBJNAV_TRUST_CHECKPOINTS"

#: What a refused checkpoint's message tells to do when its author is trusted.
TRUST_HINT = (
    f"if you trust its author, pass --trust-checkpoint (or set {TRUST_CHECKPOINTS}=1), "
    "which unpickles it and so runs what it holds"
)


def checkpoints_trusted() -> bool:
    """Whether PPO checkpoints load with SB3's own unpickler (:data:`TRUST_CHECKPOINTS` is 1)."""
    return os.environ.get(TRUST_CHECKPOINTS, "").strip() == "1"


class UnsafeInputError(ValueError):
    """A file is refused because reading it would break a cap or run foreign code.

    A ``ValueError``, so the commands' one-line error handling covers it.

    Attributes:
        path: the refused file (as given).
        limit: the :class:`Limit` it breaks, or None (a refusal with no cap, e.g. code in a
            pickle or a path out of its folder).
    """

    def __init__(self, path: str | Path, message: str, limit: Limit | None = None) -> None:
        self.path = str(path)
        self.limit = limit
        super().__init__(f"{self.path}: {message}")


@dataclass(frozen=True)
class Limit:
    """One cap: its default and the environment variable that overrides it.

    Attributes:
        env_var: the override, e.g. ``OBJNAV_MAX_JSON_MB``.
        default: the value without the override.
        unit: ``"MiB"`` for a size (the value counts mebibytes), else what is counted.
        what: what it bounds, for the docs.
    """

    env_var: str
    default: int
    unit: str
    what: str

    @property
    def value(self) -> int:
        """The cap in force: the environment variable if set, else :attr:`default`.

        Raises:
            ValueError: the variable is set but not a positive integer (names it).
        """
        text = os.environ.get(self.env_var)
        if text is None or not text.strip():
            return self.default
        try:
            value = int(text)
        except ValueError:
            value = 0
        if value < 1:
            raise ValueError(
                f"{self.env_var} must be a positive integer ({self.unit}), got {text!r}"
            )
        return value

    @property
    def bytes(self) -> int:
        """The cap in bytes (for a size limit)."""
        return self.value * _MIB if self.unit == "MiB" else self.value

    def hint(self) -> str:
        """``"limit OBJNAV_X=N; set it higher to read this file"``: the override, for a message."""
        return f"limit {self.env_var}={self.value}; set it higher to read this file"

    def refuse(self, path: str | Path, what: str) -> UnsafeInputError:
        """The error for ``path`` going over this cap: ``"<path>: <what> (<hint>)"``."""
        return UnsafeInputError(path, f"{what} ({self.hint()})", self)

    def check(self, path: str | Path, amount: int, what: str) -> None:
        """Refuse ``amount`` (bytes for a size cap) over the cap: ``"<what> is <amount> ..."``.

        Raises:
            UnsafeInputError: ``amount`` exceeds the cap.
        """
        if amount > self.bytes:
            shown = f"{amount / _MIB:.1f} MiB" if self.unit == "MiB" else f"{amount:,}"
            raise self.refuse(path, f"{what} is {shown}, over {self.value:,} {self.unit}")


CHECKPOINT_MB = Limit(
    "OBJNAV_MAX_CHECKPOINT_MB",
    256,
    "MiB",
    "a PPO checkpoint (.zip): its file and its members' total size after decompression",
)
JSON_MB = Limit(
    "OBJNAV_MAX_JSON_MB",
    256,
    "MiB",
    "a JSON document (episode, scene, manifest, Habitat file) after gzip decompression",
)
MESH_MB = Limit(
    "OBJNAV_MAX_MESH_MB",
    256,
    "MiB",
    "a mesh file (.glb, .gltf with its buffers, .obj, .ply, .stl)",
)
MESH_TRIANGLES = Limit(
    "OBJNAV_MAX_MESH_TRIANGLES",
    5_000_000,
    "triangles",
    "the triangles of one mesh file, all its nodes together",
)
MESH_NODES = Limit(
    "OBJNAV_MAX_MESH_NODES",
    10_000,
    "nodes",
    "the geometry nodes of one .glb/.gltf file",
)
MANIFEST_MESHES = Limit(
    "OBJNAV_MAX_MANIFEST_MESHES",
    10_000,
    "meshes",
    "the entries of a mesh manifest's 'meshes' list",
)

#: Every cap, by its environment variable (docs/reliability.md lists them).
LIMITS: dict[str, Limit] = {
    limit.env_var: limit
    for limit in (CHECKPOINT_MB, JSON_MB, MESH_MB, MESH_TRIANGLES, MESH_NODES, MANIFEST_MESHES)
}


def read_bounded(path: str | Path, limit: Limit = JSON_MB) -> bytes:
    """A file's bytes, gunzipped if it starts with the gzip magic, never more than the cap.

    Decompression runs in 1 MiB steps and stops one byte past the cap, so a gzip bomb is
    refused after at most ``limit`` bytes of output, whatever its ratio, holding one step's
    bytes (a first pass counts, a second one keeps a file within the cap). Concatenated gzip
    members are read as ``gzip.decompress`` reads them.

    Args:
        path: the file.
        limit: the size cap (the file itself when plain, its decompressed bytes when gzip).

    Raises:
        UnsafeInputError: the file or its decompressed content is over the cap.
        OSError: the file cannot be read.
        gzip.BadGzipFile, EOFError, zlib.error: a corrupt gzip stream.
    """
    path = Path(path)
    cap = limit.bytes
    with path.open("rb") as stream:
        head = stream.read(2)
        stream.seek(0)
        if head != GZIP_MAGIC:
            data = stream.read(cap + 1)
            if len(data) > cap:
                raise limit.refuse(path, f"is larger than {limit.value:,} {limit.unit}")
            return data
        return _gunzip_bounded(stream, path, limit)


def _gunzip_bounded(stream: BinaryIO, path: Path, limit: Limit) -> bytes:
    """Decompress a gzip stream (all its members) up to ``limit``; see :func:`read_bounded`.

    A first pass only counts the decompressed bytes, 1 MiB at a time, so that a bomb is refused
    holding one chunk, not the cap's worth; a file within the cap is then decompressed again."""
    cap = limit.bytes
    total = 0
    with gzip.GzipFile(fileobj=stream, mode="rb") as unzipped:
        while True:
            chunk = unzipped.read(min(_CHUNK, cap + 1 - total))
            if not chunk:
                break
            total += len(chunk)
            if total > cap:
                raise limit.refuse(path, f"decompresses to more than {limit.value:,} {limit.unit}")
    stream.seek(0)
    with gzip.GzipFile(fileobj=stream, mode="rb") as unzipped:
        return unzipped.read(total + 1)[:total]


#: What a corrupt gzip stream raises (for callers that name the file instead).
GZIP_ERRORS: tuple[type[BaseException], ...] = (gzip.BadGzipFile, EOFError, zlib.error)


def contained(path: str | Path, root: str | Path, *, source: str | Path) -> Path:
    """``path`` resolved (symlinks followed), refused unless it lies inside ``root`` resolved.

    Args:
        path: the file a document names (absolute or relative to ``root``).
        root: the folder it must stay in (a manifest's folder).
        source: the document that names it, for the message.

    Returns:
        The resolved path.

    Raises:
        UnsafeInputError: the path (or a symlink on it) leads out of ``root``, or cannot be
            resolved (a NUL byte, a symlink loop).
    """
    base = Path(root).resolve()
    try:
        target = (Path(root) / path).resolve()
    except (ValueError, OSError) as error:  # a NUL byte, a symlink loop
        raise UnsafeInputError(source, f"{str(path)!r} is not a usable path ({error})") from None
    if target != base and base not in target.parents:
        raise UnsafeInputError(
            source,
            f"{str(path)!r} resolves to {target}, outside the document's folder {base} "
            "(copy the file into that folder)",
        )
    return target
