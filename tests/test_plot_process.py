"""The figures drawn by a child process: the same files, failures reported, nothing left behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from excit_cli.commands.optimize import OptimizeRequest, run_optimize
from excit_cli.excitation.search import search_settings
from excit_cli.plots import process as plot_process
from excit_cli.plots.optimize import ConvergenceCurve
from excit_cli.plots.process import (
    MODULES,
    PlotJob,
    PlotProcess,
    draw_here,
    drawing,
    plotter,
    start_early,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _curve_job(path: Path) -> PlotJob:
    curve = ConvergenceCurve("TLBO", np.array([10, 20, 30]), np.array([9.0, 4.0, 3.5]))
    return PlotJob("plot_convergence", ([curve], "cond", path))


def test_a_plot_process_draws_the_figures_it_is_handed(tmp_path):
    """The child writes the PNG of every job before the returned wait comes back."""
    child = PlotProcess()
    try:
        child.draw([_curve_job(tmp_path / "a.png"), _curve_job(tmp_path / "b.png")]).wait()
    finally:
        child.close()
    for name in ("a.png", "b.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG_SIGNATURE


def test_a_figure_the_child_fails_on_is_drawn_here_where_its_bug_raises(tmp_path):
    """The child only saves time: its failure is retried in this process, with the real error."""
    child = PlotProcess()
    try:
        pending = child.draw([PlotJob("plot_nothing", (tmp_path / "x.png",))])
        with pytest.raises(AttributeError) as caught:
            pending.wait()
    finally:
        child.close()
    assert str(caught.value) == "module 'excit_cli.plots.optimize' has no attribute 'plot_nothing'"
    assert not (tmp_path / "x.png").exists()


def test_figures_handed_to_a_child_that_is_gone_are_drawn_here(tmp_path):
    """A child that died before the jobs came (it could not start) costs no figure."""
    child = PlotProcess()
    child._child.kill()
    child._child.wait()
    try:
        child.draw([_curve_job(tmp_path / "c.png")]).wait()
    finally:
        child.close()
    assert (tmp_path / "c.png").read_bytes()[:8] == PNG_SIGNATURE


def test_a_plot_process_never_handed_a_job_is_ended_by_close():
    """A command that fails before drawing leaves no child running: close kills and reaps it."""
    child = PlotProcess()
    pid = child._child.pid
    child.close()
    # killed, not left to finish its import and exit by itself
    assert child._child.returncode == -signal.SIGKILL
    with pytest.raises(ChildProcessError):  # reaped: no such process left, not even a zombie
        os.waitpid(pid, os.WNOHANG)
    assert child._child.stdin is not None and child._child.stdin.closed


def test_the_child_with_nothing_on_stdin_exits_cleanly():
    """Stdin closed without jobs (the parent gave up): exit 0 and no output."""
    done = subprocess.run(
        [sys.executable, "-m", "excit_cli.plots.process"],
        input=b"",
        capture_output=True,
        timeout=60,
    )
    assert (done.returncode, done.stdout, done.stderr) == (0, b"", b"")


def test_no_plots_means_no_plotter_and_a_loaded_matplotlib_means_drawing_here():
    """The child exists to hide matplotlib's import: once imported, drawing here is cheaper."""
    import matplotlib  # noqa: F401

    with plotter(False) as none, plotter(True) as here:
        assert (none, here) == (None, draw_here)


def test_an_optimize_run_whose_figures_fail_writes_nothing(tmp_path):
    """The figures are part of the run's outputs: their failure leaves no output folder."""

    class Failing:
        def wait(self) -> None:
            raise RuntimeError("internal error: drawing failed")

        def cancel(self) -> None:
            pass

    def failing(jobs: object) -> Failing:
        return Failing()

    out = tmp_path / "run"
    request = OptimizeRequest(out=out, search=search_settings("tlbo", 2, 1, None, 3.0))
    with pytest.raises(RuntimeError, match="drawing failed"):
        run_optimize(request, plotter=failing)
    assert not out.exists()


def test_the_command_line_draws_through_the_child_the_same_pngs(tmp_path):
    """A fresh ``excit optimize`` (matplotlib not yet imported) writes both figures."""
    out = tmp_path / "run"
    argv = [sys.executable, "-m", "excit_cli", "optimize", "--population", "2"]
    done = subprocess.run(
        [*argv, "--iterations", "1", "--out", str(out)], capture_output=True, timeout=120
    )
    assert done.returncode == 0, done.stderr.decode()
    for name in ("trajectory.png", "convergence.png"):
        assert (out / name).read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.parametrize(
    "argv",
    [["optimize", "--no-plots"], ["optimize", "-h"], ["check", "c.yaml"], ["--version"], []],
)
def test_no_child_is_started_early_for_a_command_that_will_not_draw(argv):
    """--no-plots, help, a command without figures, no command: nothing started."""
    start_early(argv)
    assert plot_process._early == {}


def test_the_child_started_early_is_the_one_the_command_draws_with():
    """``excit --debug optimize ...``: started before parsing, taken by the plotter, ended."""
    start_early(["--debug", "optimize", "--out", "x"])
    child = plot_process._early[MODULES[0]]
    with plotter(True) as drawing:
        assert drawing == child.draw
    assert plot_process._early == {} and child._child.returncode is not None


def test_a_child_started_early_for_a_run_that_then_draws_nothing_is_ended():
    """The guess was wrong (the options turned plotting off): the child is closed at once."""
    start_early(["identify", "log.csv"])
    child = plot_process._early[MODULES[1]]
    with plotter(False, MODULES[1]) as drawing:
        assert drawing is None
    assert child._child.returncode is not None


def test_the_child_does_not_import_modules_from_the_current_folder(tmp_path, monkeypatch):
    """A matplotlib.py where the user works is not what the child imports (no -m path)."""
    (tmp_path / "matplotlib.py").write_text(
        f"open({str(tmp_path / 'imported')!r}, 'w').close()\nraise ImportError('shadow')\n"
    )
    monkeypatch.chdir(tmp_path)
    child = PlotProcess()
    try:
        child.draw([_curve_job(tmp_path / "d.png")]).wait()
    finally:
        child.close()
    assert (tmp_path / "d.png").read_bytes()[:8] == PNG_SIGNATURE
    assert not (tmp_path / "imported").exists()


def test_an_error_while_the_figures_are_drawn_ends_the_child_before_the_block_is_left(tmp_path):
    """drawing(): a failing write cancels the child, so nothing writes into a removed stage."""
    child = PlotProcess()
    with pytest.raises(OSError), drawing(child.draw, [_curve_job(tmp_path / "e.png")]):
        raise OSError("disk full")
    assert child._child.returncode is not None
