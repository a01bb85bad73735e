"""The simulated log's file, made ready before the simulation and renamed into place after it.

``excit simulate`` checks every input first, then :func:`log_file` makes the log's missing
parent folders and opens its temporary file, ``.<name>.excit-<pid>.tmp`` beside the log (the
permissions of a normal file: the umask applies); only then does the work start. A folder
that cannot be made or written is thus refused before the work, with the same one line as
before; when the work or the writing fails, the temporary file and the folders this run made
are removed, so nothing is left half-written. Temporary files of killed runs (their pid gone)
are removed by the next run writing the same log.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO

from excit_cli.budgets import write_failure
from excit_cli.errors import OutputError
from excit_cli.signals_held import note_written, signals_held


def _cannot(path: Path, exc: OSError) -> OutputError:
    return OutputError(f"{path}: cannot write the log ({write_failure(exc, path.parent)})")


@contextmanager
def log_file(path: Path) -> Iterator[TextIO]:
    """The log's temporary file, open for writing; renamed to ``path`` when the body ends.

    Raises:
        OutputError: the folder cannot be made, ``path`` is a folder, or the file cannot be
            written (raised before the body runs, except for errors while writing).
    """
    try:
        created = _make_parents(path.parent)
    except OSError as exc:
        raise _cannot(path, exc) from exc
    tmp = path.parent / f".{path.name}.excit-{os.getpid()}.tmp"
    try:
        try:
            if path.is_dir():
                raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
            _remove_stale(path)
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        except OSError as exc:
            raise _cannot(path, exc) from exc
        try:
            with os.fdopen(fd, "w") as f:
                yield f
            with signals_held():  # a signal at the rename comes after the log is noted
                os.replace(tmp, path)
                note_written(path)
        except BaseException as exc:
            with contextlib.suppress(OSError):
                tmp.unlink()
            if isinstance(exc, OSError):
                raise _cannot(path, exc) from exc
            raise
    except BaseException:
        for folder in reversed(created):
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise


def _make_parents(folder: Path) -> list[Path]:
    """Make ``folder`` and its missing parents; return those made, outermost first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    created = []
    try:
        for made in reversed(missing):
            made.mkdir(exist_ok=True)
            created.append(made)
        target = missing[0] if missing else folder
        if not target.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(target))
    except OSError:
        for made in reversed(created):
            with contextlib.suppress(OSError):
                made.rmdir()
        raise
    return created


def _remove_stale(path: Path) -> None:
    """Remove the temporary files of runs that wrote ``path`` and were killed."""
    for left in path.parent.glob(f".{glob.escape(path.name)}.excit-*.tmp"):
        pid = left.name[len(path.name) + 8 : -4]
        if pid.isdigit() and not _alive(int(pid)):
            with contextlib.suppress(OSError):
                left.unlink()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True
