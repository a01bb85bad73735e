"""Figures drawn by a child Python that imported matplotlib while this process worked.

Importing matplotlib takes about 0.4 s and drawing trajectory.png about 0.5 s: in a short run
(a payload trajectory optimised on site, a single-step run in a CI pipeline) that is most of the
run. So a command that will draw starts a child process first; the child imports matplotlib
while this process loads the robot and searches, is then handed the figures (pickled over its
stdin: this process's own objects, never a file's), draws them into the staging folder, and
exits. The command waits for it before the outputs are committed, so a figure that failed
still means nothing written. Where matplotlib is already imported (a test session, a notebook)
there is no import to hide and the figures are drawn here.

    python -m excit_cli.plots.process [MODULE]   # a child by hand: the jobs on stdin
"""

from __future__ import annotations

import atexit
import contextlib
import importlib
import os
import pickle
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any, NamedTuple, Protocol

# The modules whose functions a job may name (the child imports nothing else on request).
MODULES = ("excit_cli.plots.optimize", "excit_cli.plots.identify")


class PlotJob(NamedTuple):
    """One figure: a function of one of :data:`MODULES` and its arguments.

    Attributes:
        function: the function's name ('plot_trajectory', 'plot_identify_torques').
        args: its positional arguments (the last one is the PNG's path).
        module: the module holding it (default :mod:`excit_cli.plots.optimize`).
    """

    function: str
    args: tuple[Any, ...]
    module: str = MODULES[0]


class Pending(Protocol):
    """Figures handed to a plotter: :meth:`wait` until they are drawn, or :meth:`cancel`."""

    def wait(self) -> None: ...

    def cancel(self) -> None: ...


# Hands the jobs over; what it returns waits for them (or cancels them).
Plotter = Callable[[Sequence[PlotJob]], Pending]


class _Drawn:
    """Figures already drawn: nothing to wait for or cancel."""

    def wait(self) -> None:
        pass

    def cancel(self) -> None:
        pass


def draw_here(jobs: Sequence[PlotJob]) -> Pending:
    """Draw the figures in this process, now.

    Args:
        jobs: the figures.

    Returns:
        A :class:`Pending` with nothing left to do.

    Raises:
        ValueError: a job names a module that is not one of :data:`MODULES` (a bug).
    """
    for job in jobs:
        if job.module not in MODULES:
            raise ValueError(f"internal error: {job.module} is not a module of figures")
        getattr(importlib.import_module(job.module), job.function)(*job.args)
    return _Drawn()


@contextlib.contextmanager
def drawing(plotter: Plotter, jobs: Sequence[PlotJob]) -> Iterator[None]:
    """Hand ``jobs`` to ``plotter`` (none: nothing to do); the block runs while they are drawn.

    The block's end waits for them; an error in it cancels them first, so that no child is
    still writing into a staging folder its caller is about to remove.
    """
    pending = plotter(jobs) if jobs else _Drawn()
    try:
        yield
    except BaseException:
        pending.cancel()
        raise
    pending.wait()


# The child's program: this module's main, with the current folder left off its import path
# (``-m`` would put it first: a matplotlib.py or numpy.py where the user works would run).
_CHILD = (
    "import sys\n"
    "if sys.path and sys.path[0] == '':\n"
    "    del sys.path[0]\n"
    "from excit_cli.plots.process import main\n"
    "main()\n"
)
# A child that has not drawn its figures by then is ended, and they are drawn here [s].
WAIT_S = 120.0


class PlotProcess:
    """A child Python importing matplotlib from the moment it is made; :meth:`draw` hands it
    the figures and returns what waits for them. :meth:`close` ends a child never handed
    any (or not waited for).

    Args:
        module: the module of :data:`MODULES` whose ``warm_up()`` the child runs while it
            waits (identify's also makes and draws a torque figure, whose axes its first
            torque figure reuses: see :func:`excit_cli.plots.identify.warm_up`).
    """

    def __init__(self, module: str = MODULES[0]) -> None:
        self._child = subprocess.Popen(
            [sys.executable, "-c", _CHILD, module],
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )

    def draw(self, jobs: Sequence[PlotJob]) -> Pending:
        """Hand ``jobs`` to the child (it reads them while it imports, so this hardly waits).

        A child that cannot draw them (gone, stuck past :data:`WAIT_S`, or this package not
        importable from it) costs time, never the figures: they are then drawn here, where a
        bug in them raises.
        """
        stdin = self._child.stdin
        assert stdin is not None  # made with stdin=PIPE
        try:
            stdin.write(pickle.dumps(list(jobs)))
            stdin.close()
        except BrokenPipeError:  # the child has exited already
            return draw_here(jobs)
        return _Handed(self, jobs)

    def wait(self, jobs: Sequence[PlotJob]) -> None:
        """Wait for the child; if it failed or is stuck, draw ``jobs`` here."""
        try:
            code = self._child.wait(timeout=WAIT_S)
        except subprocess.TimeoutExpired:
            self.close()
            code = None
        if code != 0:
            draw_here(jobs)

    def close(self) -> None:
        """End the child (if it still runs) and release its pipe."""
        if self._child.poll() is None:
            self._child.kill()
        self._child.wait()
        if self._child.stdin is not None:
            self._child.stdin.close()


class _Handed(NamedTuple):
    """Jobs handed to a :class:`PlotProcess`."""

    process: PlotProcess
    jobs: Sequence[PlotJob]

    def wait(self) -> None:
        self.process.wait(self.jobs)

    def cancel(self) -> None:
        self.process.close()


# The commands that draw, and the module of their figures.
DRAWING_COMMANDS = {"optimize": MODULES[0], "identify": MODULES[1], "calibrate": MODULES[1]}
_early: dict[str, PlotProcess] = {}


def start_early(argv: Sequence[str]) -> None:
    """Start a command's child before the command line is imported and parsed (0.2 s more
    for matplotlib's import to overlap), when ``argv`` names a command that draws and does
    not say ``--no-plots`` or ask for help.

    A guess from the words alone, before Typer has parsed them: :func:`plotter` takes the
    child if the command gets that far, and a child nobody took is ended at exit.
    """
    command = next((arg for arg in argv if not arg.startswith("-")), None)
    module = DRAWING_COMMANDS.get(command or "")
    if module is None or {"--no-plots", "-h", "--help", "--version"} & set(argv):
        return
    if not sys.executable:
        return
    with contextlib.suppress(OSError):  # no Python to start: the figures are drawn here
        child = _early[module] = PlotProcess(module)
        atexit.register(child.close)


@contextlib.contextmanager
def plotter(enabled: bool, module: str = MODULES[0]) -> Iterator[Plotter | None]:
    """The command's plotter: None when it draws nothing, else a child process (the one
    :func:`start_early` started, or one started now, warming ``module`` up) or, where
    matplotlib is already imported or no child can start, :func:`draw_here`."""
    early = _early.pop(module, None)
    if not enabled:
        if early is not None:
            early.close()
        yield None
        return
    if early is None and ("matplotlib" in sys.modules or not sys.executable):
        yield draw_here
        return
    try:
        child = early or PlotProcess(module)
    except OSError:  # no Python to start: draw here (slower, the same figures)
        yield draw_here
        return
    try:
        yield child.draw
    finally:
        child.close()


def _serve(module: str) -> int:
    """The child: warm ``module`` up, then draw the jobs read from stdin (none: exit 0).

    Stdin is read by a thread from the start: jobs larger than the pipe (identify's torques as
    a display envelope, 0.8 MB a figure of 6 joints) are taken while matplotlib is imported,
    so the command does not wait to hand them over.
    """
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(sys.stdin.buffer.read()), daemon=True)
    reader.start()
    if module not in MODULES:
        raise SystemExit(f"internal error: {module} is not a module of figures")
    importlib.import_module(module).warm_up()
    reader.join()
    data = received[0] if received else b""
    if data:
        draw_here(pickle.loads(data))
    return 0


def main() -> None:
    """The child's entry: serve the module named on the command line, then exit at once."""
    code = _serve(sys.argv[1] if len(sys.argv) > 1 else MODULES[0])
    sys.stderr.flush()
    os._exit(code)  # no teardown of matplotlib and numpy (0.1 s): the PNGs are closed


if __name__ == "__main__":
    main()
