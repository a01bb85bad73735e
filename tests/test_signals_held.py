"""A SIGINT sent to the process while signals are held is neither lost nor raised inside.

The main thread blocks SIGINT around a fork and a switch of output files, but the process has
other threads (rich's refresh thread on a terminal, BLAS threads), so the kernel hands the
signal to one of those and Python raises it in the main thread anyway: inside a fork handler
(where it was printed as "Exception ignored" and lost: the run wrote its files, exit 0) or
midway through the switch. Each test sends SIGINT to its own process, with a sleeping thread
beside the main one, at one chosen point inside a held block and waits (on the wakeup fd, not
a timer) until the signal has been taken by the C handler: no timing, the same each run.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from excit_cli.excitation.parallel import available_cores, can_fork
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.files.outfolder import STAGE, TRASH
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.inputs import resolve_inputs
from excit_cli.signals_held import signals_held

# A thread beside the main one, as rich's refresh thread; deliver() sends SIGINT to the
# process (as `kill -INT PID`) and returns once the C handler has run (in the other thread,
# the main one has it blocked), so Python raises it at the next line that checks.
PRELUDE = """import os, select, signal, sys, threading, time
threading.Thread(target=time.sleep, args=(120,), daemon=True).start()
_r, _w = os.pipe()
os.set_blocking(_w, False)
signal.set_wakeup_fd(_w)
def deliver():
    os.write(2, b"delivering\\n")
    os.kill(os.getpid(), signal.SIGINT)
    select.select([_r], [], [])
    os.read(_r, 64)
"""
# At the first fork made with SIGINT held in this thread: the pool's worker.
AT_FORK = """_fired = []
def _before_fork():
    if not _fired and signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []):
        _fired.append(1)
        deliver()
os.register_at_fork(before=_before_fork)
"""
# Just after the commit of the switch (the aside folder renamed to the trash).
AT_COMMIT = f"""_replace = os.replace
def _replace_then_deliver(src, dst, **kw):
    _replace(src, dst, **kw)
    if os.path.basename(dst).startswith({TRASH!r}):
        deliver()
os.replace = _replace_then_deliver
"""
# After the command's body, as it prints where its files went (outside any held block).
AT_THE_TABLES = """import excit_cli.cli.views as _views
_written_to = _views.written_to
def _written_to_then_deliver(folder):
    deliver()
    return _written_to(folder)
_views.written_to = _written_to_then_deliver
"""
# Just after simulate's temporary file is renamed over the log.
AT_RENAME = """_replace = os.replace
def _replace_then_deliver(src, dst, **kw):
    _replace(src, dst, **kw)
    if str(src).endswith(".tmp"):
        deliver()
os.replace = _replace_then_deliver
"""
# Inside a __del__ (whose exceptions Python prints and drops, as a Cython module's start-up
# drops them) as the staging folder is made: no signal is held there.
IN_A_DEL = f"""class _Dropper:
    def __del__(self):
        deliver()
_fired = []
def _audit(event, args):
    if event == "os.mkdir" and {STAGE!r} in str(args[0]) and not _fired:
        _fired.append(1)
        _Dropper()
sys.addaudithook(_audit)
"""
MAIN = "from excit_cli.cli.app import main\nmain()\n"
NOTHING_WRITTEN = "excit: interrupted; nothing was written (the previous files are kept)"


def _run(
    hook: str, out: Path, *args: str, command: str = "optimize", signum: str = "SIGINT"
) -> subprocess.CompletedProcess[str]:
    prelude = PRELUDE.replace("signal.SIGINT)", f"signal.{signum})")
    return subprocess.run(
        [sys.executable, "-c", prelude + hook + MAIN, command, *args, "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
    )


@pytest.mark.skipif(not can_fork() or available_cores() < 2, reason="needs fork and two cores")
def test_sigint_while_a_worker_is_forked_ends_the_run_with_nothing_written(tmp_path):
    """The default run (two processes): exit 130, no folder, no "Exception ignored"."""
    out = tmp_path / "out"
    done = _run(AT_FORK, out)
    assert "delivering" in done.stderr, done.stderr  # the signal came inside the fork window
    assert done.returncode == 130, done.stderr
    assert "Exception ignored" not in done.stderr
    assert done.stderr.strip().splitlines()[-1] == NOTHING_WRITTEN
    assert not out.exists()


@pytest.mark.parametrize("signum", ["SIGINT", "SIGTERM"])
def test_a_signal_at_the_commit_of_the_switch_ends_the_run_saying_its_files_are_complete(
    tmp_path, signum
):
    """Exit 130 once the switch is done, one line saying so: the new set in place, no trash
    or staging left."""
    out = tmp_path / "out"
    small = ("--model", "payload", "--population", "2", "--iterations", "1", "--no-plots")
    done = _run(AT_COMMIT, out, *small, signum=signum)
    assert "delivering" in done.stderr, done.stderr
    assert done.returncode == 130, done.stderr
    assert done.stderr.strip().splitlines()[-1] == (
        f"excit: interrupted after {out} was written: its files are this run's complete set"
    )
    assert not [p.name for p in out.iterdir() if p.name.startswith(".excit-")]
    assert {"report.json", "trajectory.csv"} <= {p.name for p in out.iterdir()}


def test_a_signal_as_the_tables_are_printed_says_the_files_are_complete(tmp_path):
    """After the command's body (the set in place, its tables being printed): exit 130 and the
    same line, said by the command line's main."""
    out = tmp_path / "out"
    small = ("--model", "payload", "--population", "2", "--iterations", "1", "--no-plots")
    done = _run(AT_THE_TABLES, out, *small)
    assert "delivering" in done.stderr, done.stderr
    assert done.returncode == 130, done.stderr
    assert done.stderr.strip().splitlines()[-1] == (
        f"excit: interrupted after {out} was written: its files are this run's complete set"
    )
    assert {"report.json", "trajectory.csv"} <= {p.name for p in out.iterdir()}


def test_sigint_whose_keyboard_interrupt_was_dropped_still_ends_the_run_unwritten(tmp_path):
    """The interrupt raised (and dropped) in a __del__ mid-run: exit 130, no folder."""
    out = tmp_path / "out"
    small = ("--model", "payload", "--population", "2", "--iterations", "1", "--no-plots")
    done = _run(IN_A_DEL, out, *small)
    assert "delivering" in done.stderr, done.stderr
    assert "Exception ignored" in done.stderr  # dropped where it was raised
    assert done.returncode == 130, done.stderr
    assert done.stderr.strip().splitlines()[-1] == NOTHING_WRITTEN
    assert not out.exists()


def test_a_signal_as_a_simulated_log_is_renamed_into_place_says_the_log_is_complete(tmp_path):
    """simulate's one file, renamed over the log with the signals held: exit 130 after it,
    the log whole, one line naming it."""
    robot, limits = resolve_inputs("scara4", None, None)
    problem = build_problem(robot, limits, ExcitationSettings())
    x = np.random.default_rng(3).uniform(-3, 3, problem.n_vars)
    coefficients = tmp_path / "c.yaml"
    coefficients.write_text(coefficients_yaml(problem.decode(problem.correct(x)), limits))
    log = tmp_path / "run.csv"
    args = (
        "--coefficients",
        str(coefficients),
        "--robot",
        "scara4",
        "--periods",
        "2",
        "--rate",
        "125",
    )
    done = _run(AT_RENAME, log, *args, command="simulate")
    assert "delivering" in done.stderr, done.stderr
    assert done.returncode == 130, done.stderr
    assert done.stderr.strip().splitlines()[-1] == (
        f"excit: interrupted after {log} was written: its files are this run's complete set"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml", "run.csv"]
    assert len(log.read_text().splitlines()) == 1 + 2 * 6 * 125  # header, 2 periods at 125 Hz


@pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(), reason="handlers: main thread"
)
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_taken_inside_the_block_is_raised_at_its_end_by_the_real_handler(signum):
    """Inside, Python's handler only notes it (no raise); at the end the real one raises."""

    def interrupt(sig: int, frame: object) -> None:
        raise KeyboardInterrupt

    before = signal.signal(signum, interrupt)
    try:
        reached = False
        with pytest.raises(KeyboardInterrupt), signals_held():  # raised as the block ends
            inside = signal.getsignal(signum)
            assert callable(inside) and inside is not interrupt
            inside(signum, None)  # as Python runs it for a signal another thread took
            reached = True
        assert reached
        assert signal.getsignal(signum) is interrupt
        assert signum not in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    finally:
        signal.signal(signum, before)


@pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(), reason="handlers: main thread"
)
def test_an_ignored_signal_stays_ignored_after_the_block():
    """SIG_IGN before: the noted signal is sent again and ignored, nothing raised."""
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with signals_held():
            signal.getsignal(signal.SIGINT)(signal.SIGINT, None)  # type: ignore[operator]
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)
