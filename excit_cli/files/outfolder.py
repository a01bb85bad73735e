"""Output folders that always hold one run's complete set of files.

A run claims its folder with an exclusive lock (``fcntl.flock`` on ``DIR/.excit-lock``, which
holds the run's pid) from before its long computation until its files are in place; a second
run into the same folder stops at once (exit 2) and names the first one's pid. Files are
written into ``DIR/.excit-stage-<pid>/`` and switched in at the end: every file of the command's
kind already in the folder is moved aside into ``DIR/.excit-aside-<pid>/``, the new files are
moved in, and the aside folder is renamed ``.excit-trash-<pid>`` (the commit) and removed.
A failure before the commit moves the previous set back. SIGINT and SIGTERM are held during
the switch (:mod:`excit_cli.signals_held`), so a signal ends the run before it or after it.
A run killed outright (SIGKILL, power loss) leaves its staging folder, and during the switch
(a few renames) a partial switch; the next run into the folder, holding the lock, removes the
former and rolls the latter back.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from excit_cli.budgets import write_failure
from excit_cli.errors import OutputError
from excit_cli.signals_held import note_written, raise_if_interrupted, signals_held

LOCK_NAME = ".excit-lock"
STAGE, ASIDE, TRASH = ".excit-stage-", ".excit-aside-", ".excit-trash-"
# The names of the moves the aside folder records: what a killed switch had moved in.
INCOMING = ".excit-incoming"

_claimed: dict[Path, int] = {}  # folders this process holds the lock of -> lock fd


def _cannot(out: Path, exc: OSError) -> OutputError:
    return OutputError(f"{out}: cannot write the output directory ({write_failure(exc, out)})")


def _make_dirs(out: Path) -> list[Path]:
    """Create ``out`` and its missing parents; return those this call created, deepest last."""
    missing = []
    folder = out
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    created = []
    for folder in reversed(missing):
        try:
            folder.mkdir()
            created.append(folder)
        except FileExistsError:
            if not folder.is_dir():
                raise
    if not out.is_dir():
        raise FileExistsError(17, "File exists", str(out))
    return created


def _lock(out: Path) -> int:
    """Take the folder's lock; raise OutputError naming the holder's pid if it is taken."""
    path = out / LOCK_NAME
    for _ in range(10):  # another run may remove the file between our open and our lock
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            who = f" (pid {holder})" if holder.isdigit() else ""
            raise OutputError(
                f"{out}: another excit run{who} is writing this folder; wait for it to end "
                "or choose another --out"
            ) from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd
        os.close(fd)  # we locked a file its holder had just removed: try the new one
    raise OutputError(f"{out}: the output directory's lock keeps changing; try again")


def _holder(fd: int) -> str:
    """The pid the holder wrote in the lock file (it writes it just after locking)."""
    for _ in range(50):
        text = os.pread(fd, 32, 0).decode(errors="replace").strip()
        if text:
            return text
        time.sleep(0.01)
    return ""


def _unlock(out: Path, fd: int) -> None:
    # Removed while still held: a run that opened it meanwhile sees another inode and retries.
    with contextlib.suppress(OSError):
        os.unlink(out / LOCK_NAME)
    os.close(fd)


@contextmanager
def claim_output_dir(out: Path) -> Iterator[Path]:
    """Create ``out`` (and missing parents), lock it, clean up after killed runs; yield it.

    On an exception the folders this call created are removed again (if still empty), so a
    failed run leaves the file system as it was.

    Raises:
        OutputError: the folder cannot be created or written, or another run holds it.
    """
    key = out.resolve()
    if key in _claimed:  # already ours (a command that claims early, then writes)
        yield out
        return
    try:
        created = _make_dirs(out)
    except OSError as exc:
        raise _cannot(out, exc) from exc
    try:
        try:
            fd = _lock(out)
        except OSError as exc:
            raise _cannot(out, exc) from exc
        _claimed[key] = fd
        try:
            try:
                recover(out)
            except OSError as exc:
                raise _cannot(out, exc) from exc
            yield out
        finally:
            del _claimed[key]
            _unlock(out, fd)
    except BaseException:
        for folder in reversed(created):
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise


def recover(out: Path) -> None:
    """Undo what killed runs left in ``out`` (call with its lock held: their owners are gone).

    An aside folder means a switch was cut short: the files it had moved in are removed and
    the previous set is moved back. Staging and trash folders are removed. Each step can be
    repeated: a recovery cut short itself is finished by the next one without loss (the list of
    moved-in names goes before the first old file comes back, so no old file is taken for a new
    one), and signals are held while it runs.
    """
    with signals_held():
        for aside in sorted(out.glob(ASIDE + "*")):
            _roll_back(out, aside)
        _remove_leftovers(out)


def _roll_back(out: Path, aside: Path) -> None:
    """Undo one cut-short switch: remove what it moved in, move the previous set back."""
    incoming = aside / INCOMING
    stage = out / (STAGE + aside.name[len(ASIDE) :])
    names = incoming.read_text().split("\n") if incoming.is_file() else []
    for name in filter(None, names):
        if not (stage / name).exists():  # it had been moved in
            with contextlib.suppress(FileNotFoundError):
                (out / name).unlink()
    incoming.unlink(missing_ok=True)
    for item in aside.iterdir():
        os.replace(item, out / item.name)
    shutil.rmtree(aside)


def _remove_leftovers(out: Path) -> None:
    """Remove the staging, trash and probe files of runs that are gone."""
    for pattern in (STAGE + "*", TRASH + "*", ".excit-probe-*"):
        for left in out.glob(pattern):
            if left.is_dir():
                shutil.rmtree(left, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    left.unlink()


@contextmanager
def atomic_outputs(
    out: Path, managed: Iterable[str] = (), shown: Path | None = None
) -> Iterator[Path]:
    """Yield a staging folder; on success switch its files into ``out`` as one set.

    Claims ``out`` (see :func:`claim_output_dir`) unless the caller already did.

    Args:
        managed: every file name the command can write; those of them in ``out`` are replaced
            by this run's set (the ones this run did not write are removed), so no file of an
            earlier run (an approach move to an older trajectory's start, say) is left beside
            the new ones. Other files in ``out`` are left alone.
        shown: what messages name (export's one file); default ``out``.

    Raises:
        OutputError: the files cannot be written or switched in (the previous set stays).
    """
    with claim_output_dir(out):
        stage = out / f"{STAGE}{os.getpid()}"
        try:
            stage.mkdir()
            yield stage
            written = sorted(item.name for item in stage.iterdir())
            old = sorted(
                name
                for name in set(managed) | set(written)
                if (out / name).is_symlink() or (out / name).is_file()
            )
            with signals_held():
                raise_if_interrupted()  # a signal whose KeyboardInterrupt was dropped
                _switch(out, stage, written, old)
                note_written(out if shown is None else shown)  # before a held signal comes
        except OSError as exc:
            reason = write_failure(exc, out)
            what = out if shown is None else shown
            raise OutputError(f"{what}: cannot write the outputs ({reason})") from exc
        finally:
            shutil.rmtree(stage, ignore_errors=True)


def _switch(out: Path, stage: Path, written: list[str], old: list[str]) -> None:
    """Move ``old`` aside, ``written`` in, then commit; on a failure put everything back."""
    aside = out / f"{ASIDE}{os.getpid()}"
    aside.mkdir()
    (aside / INCOMING).write_text("\n".join(written) + "\n")
    moved_aside: list[str] = []
    moved_in: list[str] = []
    try:
        for name in old:
            os.replace(out / name, aside / name)
            moved_aside.append(name)
        for name in written:
            os.replace(stage / name, out / name)
            moved_in.append(name)
    except BaseException:
        for name in reversed(moved_in):
            os.replace(out / name, stage / name)
        for name in reversed(moved_aside):
            os.replace(aside / name, out / name)
        shutil.rmtree(aside, ignore_errors=True)
        raise
    trash = out / f"{TRASH}{os.getpid()}"
    os.replace(aside, trash)  # the commit: from here on the new set stands
    shutil.rmtree(trash, ignore_errors=True)
