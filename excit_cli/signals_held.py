"""Holding Ctrl-C (SIGINT) and SIGTERM over a block of code, delivering them just after.

Blocking a signal in this thread (``pthread_sigmask``) does not hold it when the process has
other threads (rich's refresh thread, BLAS threads): the kernel hands a signal sent to the
process to one of them, its C handler marks the signal, and Python runs the handler in the
main thread at its next bytecode, inside the block all the same. Raised inside a fork
handler (``os.register_at_fork``: logging registers two), the KeyboardInterrupt is printed as
"Exception ignored" and the signal is lost; raised midway through a switch of output files,
it cuts the switch. So the block also swaps the Python handlers for ones that only note the
signal, and the noted signal is sent again once the real handlers are back.

A KeyboardInterrupt can also be lost outside any such block: raised in code that C calls
and whose errors it drops (a ``__del__``, or a Cython module's start-up, which registers its
types with ``collections.abc`` and ignores any failure: numpy.random and lxml, imported
mid-run). So the command line's handler (:func:`interrupt`) also records the signal, and
:func:`raise_if_interrupted` raises it again before anything is committed.

A signal held over the switch is delivered once the new set is in place (after the commit): the
command then ends as an interrupted one (exit 130) with its files complete. The writers note
what they committed (:func:`note_written`), and the command line's :func:`interrupt_reported`
says in its one line which of the two it was: nothing written, or the files complete.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any

HELD = (signal.SIGINT, signal.SIGTERM)

_received: list[int] = []  # the signals :func:`interrupt` has taken in this process
_written: list[Path] = []  # the outputs committed in this process (:func:`note_written`)
_said: list[str] = []  # the interrupt lines :func:`interrupt_reported` printed
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports a run ended by Ctrl-C


def interrupt(signum: int, frame: FrameType | None) -> None:
    """SIGINT's and SIGTERM's handler: record the signal, raise KeyboardInterrupt.

    Raises:
        KeyboardInterrupt: always (the exit code 130 of an interrupted run).
    """
    _received.append(signum)
    raise KeyboardInterrupt


def raise_if_interrupted() -> None:
    """Raise KeyboardInterrupt if :func:`interrupt` ran, even if its raise was dropped.

    Raises:
        KeyboardInterrupt: a SIGINT or SIGTERM has come since the handler was installed.
    """
    if _received:
        raise KeyboardInterrupt


def install() -> None:
    """Make :func:`interrupt` the handler of SIGTERM, and of SIGINT unless it is ignored.

    A SIGINT ignored from the start (a shell's background job) stays ignored.
    """
    _received.clear()
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, interrupt)
    signal.signal(signal.SIGTERM, interrupt)


@contextmanager
def signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends, then deliver any that came meanwhile.

    Outside the main thread only the mask is set: Python runs its handlers in the main
    thread, which is not inside this block.
    """
    noted: list[int] = []

    def note(signum: int, frame: FrameType | None) -> None:
        noted.append(signum)

    swapped: dict[signal.Signals, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for signum in HELD:
            swapped[signum] = signal.signal(signum, note)
    # The mask keeps a signal sent to this thread pending (a forked worker starts with it and
    # unblocks it once it has set its own handlers); the swap alone holds it where it is not.
    masks = hasattr(signal, "pthread_sigmask")
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, HELD) if masks else set()
    try:
        yield
    finally:
        # The handlers go back before the mask does: a signal still pending in the kernel
        # then reaches the real handler once it is unblocked.
        for signum, handler in swapped.items():
            # None: a handler set from C, not by Python; the default is the nearest to it.
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)
        if masks:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)
        if noted:
            signal.raise_signal(noted[0])  # the real handler now, in this thread


def note_written(path: Path) -> None:
    """Record that ``path`` (an output folder's set, or a file) was committed whole."""
    _written.append(path)


def interrupt_line(first: int = 0) -> str:
    """What an interrupt left, in one line: nothing written, or the outputs committed since
    the ``first`` noted one (:func:`note_written`), complete."""
    done = _written[first:]
    if not done:
        return "interrupted; nothing was written (the previous files are kept)"
    shown = ", ".join(str(path) for path in done)
    verb = "was" if len(done) == 1 else "were"
    return f"interrupted after {shown} {verb} written: its files are this run's complete set"


@contextmanager
def interrupt_reported(say: Callable[[str], None]) -> Iterator[None]:
    """Around a command: an interrupt (Ctrl-C, SIGTERM) says in one line, through ``say``,
    whether the command's outputs were committed before it came (:func:`interrupt_line`), then
    goes on (exit 130).

    Raises:
        KeyboardInterrupt: the interrupt, again.
    """
    first = len(_written)
    try:
        yield
    except KeyboardInterrupt:
        _said.append(interrupt_line(first))
        say(_said[-1])
        raise


def unsaid_interrupt() -> str:
    """The line of an interrupt that came outside :func:`interrupt_reported` (after a
    command's body: as it prints its tables), '' once one was said."""
    return "" if _said else interrupt_line()
