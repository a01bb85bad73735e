"""Inputs are regular files: a FIFO, a device or a socket is refused before it is opened.

Opening a FIFO for reading waits for a writer, forever if none comes; a device such as
/dev/zero never ends; and several inputs are read more than once (a log is read, then hashed
for the report; a bag's storage is opened by sqlite3 or mcap). So every input boundary (YAML
files, URDFs, logs, bags, trajectory CSVs) calls :func:`require_regular` first. A missing
path or a folder passes: the caller says so in its own words (a bag is a folder).
:func:`file_sha256` is an input's hash for the reports, read in blocks.
"""

from __future__ import annotations

import hashlib
import os
import stat
from collections.abc import Callable
from pathlib import Path
from typing import Any

from excit_cli.errors import ExcitError

_KINDS = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def special_kind(path: str | Path) -> str | None:
    """What ``path`` is when it is neither a regular file nor a folder ('a FIFO (named
    pipe)', ...); None otherwise (a missing path too). Symbolic links are followed."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):  # missing, unreadable, or a NUL in the name
        return None
    return next((kind for test, kind in _KINDS if test(mode)), None)


def require_regular(path: str | Path, error: Callable[[Path, str], ExcitError]) -> None:
    """Refuse a path that is a FIFO, a device or a socket, before anything opens it.

    Args:
        error: the caller's error type, built as ``error(path, message)`` (ConfigError,
            LogError, UrdfError).

    Raises:
        ExcitError: of type ``error``, naming what the path is.
    """
    kind = special_kind(path)
    if kind is not None:
        raise error(
            Path(path),
            f"is {kind}, not a regular file; excit reads its inputs from regular files only "
            "(reading this could wait forever)",
        )


def hash_file(digest: Any, path: Path) -> None:
    """Feed a file's bytes to ``digest`` (a hashlib object) in blocks: a file may be larger
    than the memory the process may use (a 6 GB --urdf was a MemoryError read whole)."""
    with path.open("rb") as f:
        while block := f.read(1 << 20):
            digest.update(block)


def file_sha256(path: Path) -> str:
    """The sha256 (hex) of a file's bytes."""
    digest = hashlib.sha256()
    hash_file(digest, path)
    return digest.hexdigest()
