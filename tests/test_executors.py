"""Executors: a benchmark on a Dask cluster writes what it writes here; lost workers, lost
schedulers."""

from __future__ import annotations

import json
import logging
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from excit_cli import executors
from excit_cli.cli.app import app
from excit_cli.errors import WorkerError
from excit_cli.executors import (
    DaskExecutor,
    InOrder,
    LocalExecutor,
    Progress,
    SchedulerError,
    WorkerBuildError,
    check_workers_build,
    excit_build,
)

runner = CliRunner()


@pytest.fixture(scope="module")
def scheduler():
    """A local cluster of two worker processes on 127.0.0.1 (each with one thread)."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",  # its HTTP server on the loopback too
        worker_dashboard_address="127.0.0.1:0",
        silence_logs=logging.ERROR,
    )
    yield cluster.scheduler_address
    cluster.close()


def test_a_quick_benchmark_through_a_scheduler_writes_the_same_csv_as_one_here(scheduler, tmp_path):
    """Two workers, runs finishing in any order: benchmark.csv byte for byte the same."""
    args = ["benchmark", "--quick", "--methods", "ours,A1", "--json", "--out"]
    here = runner.invoke(app, [*args, str(tmp_path / "here")])
    there = runner.invoke(app, [*args, str(tmp_path / "dask"), "--scheduler", scheduler])
    assert here.exit_code == 0 and there.exit_code == 0, there.output
    csv = (tmp_path / "here" / "benchmark.csv").read_text()
    assert (tmp_path / "dask" / "benchmark.csv").read_text() == csv
    report = json.loads(there.stdout)
    assert report["processes"] == 2 and scheduler in report["executor"]
    assert json.loads(here.stdout)["executor"] == "1 process on this machine"


def test_a_worker_that_dies_loses_only_its_task_which_runs_again(scheduler, tmp_path):
    """The task that killed its worker is run again elsewhere; every result, in task order."""
    marker = str(tmp_path / "died")

    # defined here, it travels by value (the workers cannot import tests/)
    def square_once_killing_the_worker(marker: str, k: int) -> tuple[int, int]:
        if k == 1 and not os.path.exists(marker):
            Path(marker).write_text(str(os.getpid()))
            os._exit(1)  # the worker's process ends in the middle of its task
        return k * k, os.getpid()

    with DaskExecutor(scheduler) as executor:
        results = executor.run(square_once_killing_the_worker, [(marker, k) for k in range(4)])
    assert [value for value, _ in results] == [0, 1, 4, 9]
    assert results[1][1] != int(Path(marker).read_text())  # not the process that died


def _square_killing_its_process(folder: str, k: int, dying: tuple[int, ...], always: bool):
    """k squared and the pid that computed it; the runs in ``dying`` kill their process once
    (every time: ``always``), as the out-of-memory killer would."""
    marker = Path(folder) / f"died_{k}"
    if k in dying and (always or not marker.exists()):
        marker.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return k * k, os.getpid()


def test_a_forked_worker_that_dies_costs_only_the_runs_in_flight_which_run_again(tmp_path):
    """Two forked workers, one SIGKILLed in the middle of a run: every result, in task order."""
    tasks = [(str(tmp_path), k, (1,), False) for k in range(4)]
    results = LocalExecutor(2).run(_square_killing_its_process, tasks)
    assert [value for value, _ in results] == [0, 1, 4, 9]
    assert results[1][1] != int((tmp_path / "died_1").read_text())  # not the process that died


def test_deaths_spread_over_many_runs_never_add_up_to_giving_one_up(tmp_path):
    """Three runs each killing a worker once, more deaths than the retries: all ten done."""
    tasks = [(str(tmp_path), k, (2, 5, 8), False) for k in range(10)]
    results = LocalExecutor(2, retries=2).run(_square_killing_its_process, tasks)
    assert [value for value, _ in results] == [k * k for k in range(10)]


def test_the_run_that_kills_every_forked_worker_it_runs_on_is_the_one_given_up(tmp_path):
    """Run 7 of 8 always kills its worker: the WorkerError names it, not a run beside it."""
    tasks = [(str(tmp_path), k, (6,), True) for k in range(8)]
    with pytest.raises(WorkerError, match=r"^run 7 of 8 killed the worker .* alone 2 times"):
        LocalExecutor(2, retries=1).run(_square_killing_its_process, tasks)


def test_a_scheduler_without_workers_is_refused_before_any_run(monkeypatch):
    """A scheduler that answers but has no worker would hold the runs forever: refused."""
    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 0.5)
    cluster = distributed.LocalCluster(
        n_workers=0, host="127.0.0.1", dashboard_address=None, silence_logs=logging.ERROR
    )
    try:
        with pytest.raises(SchedulerError, match=r"the scheduler has no worker after 0\.5 s"):
            DaskExecutor(cluster.scheduler_address).__enter__()
    finally:
        cluster.close()


def test_workers_running_this_excit_pass_the_build_check(scheduler):
    """The cluster's workers import the same source: their build is this one's."""
    distributed = pytest.importorskip("distributed")
    with distributed.Client(scheduler, set_as_default=False) as client:
        check_workers_build(client, scheduler, excit_build())  # raises if not


def test_workers_running_another_excit_are_refused_naming_a_worker(scheduler):
    """Another build on the workers (here: this one's description altered): one line, exit 2."""
    distributed = pytest.importorskip("distributed")
    other = "excit 0.0.9 (source 0123456789ab)"
    client = distributed.Client(scheduler, set_as_default=False)
    with client, pytest.raises(WorkerBuildError) as refused:
        check_workers_build(client, scheduler, other)
    message = str(refused.value)
    assert message.startswith(f"--scheduler {scheduler}: worker tcp://127.0.0.1:")
    assert f"runs {excit_build()}, this is {other}; install this excit" in message
    assert refused.value.exit_code == 2 and "\n" not in message


def _closed_port() -> int:
    """A port on 127.0.0.1 nothing listens on (bound by the system, then let go)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_an_unreachable_scheduler_is_one_line_and_exit_2_before_any_folder(tmp_path):
    """A closed port on 127.0.0.1, as the console script runs: the address, no traceback."""
    out, address = tmp_path / "out", f"tcp://127.0.0.1:{_closed_port()}"
    excit = Path(sys.executable).with_name("excit")
    args = [excit, "benchmark", "--quick", "--scheduler", address, "--out", out]
    done = subprocess.run(args, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"error: --scheduler {address}: no Dask scheduler answered ([Errno 111] Connection "
        "refused); start one (`dask scheduler`, then `dask worker ADDRESS`) or leave "
        "--scheduler out to run on this machine"
    ]
    assert not out.exists()


def test_processes_and_a_scheduler_together_are_refused(tmp_path):
    """--processes 2 --scheduler: exit 2, one line (which of them would run is not guessed)."""
    args = ["benchmark", "--quick", "--processes", "2", "--scheduler", "tcp://127.0.0.1:9"]
    bad = runner.invoke(app, [*args, "--out", str(tmp_path / "out")])
    assert bad.exit_code == 2
    assert bad.stderr.strip() == (
        "error: --processes and --scheduler: give one (with --scheduler its workers decide how "
        "many runs go at a time)"
    )


def test_progress_tells_the_time_left_at_the_pace_so_far():
    """4 runs, 10 s each: after the first 30 s are left, after the last the total."""
    now = [0.0]
    progress = Progress(4, clock=lambda: now[0])
    now[0] = 10.0
    assert progress.tick() == "1/4, ETA 30 s"
    now[0] = 20.0
    progress.tick()
    now[0] = 130.0
    assert progress.tick() == "3/4, ETA 43 s"
    now[0] = 200.0
    assert progress.tick() == "4/4, 200 s"


def test_results_finishing_out_of_order_are_handed_on_in_task_order():
    """InOrder: 2 then 0 then 1 finish; 0 as soon as it is in, then 1 and 2."""
    taken = []
    ordered = InOrder(lambda k, result: taken.append((k, result)))
    ordered(2, "c")
    assert taken == []
    ordered(0, "a")
    assert taken == [(0, "a")]
    ordered(1, "b")
    assert taken == [(0, "a"), (1, "b"), (2, "c")]


def test_a_run_that_loads_scipy_on_the_way_has_one_blas_thread_from_its_start():
    """with_scipy: scipy's OpenBLAS too is at one thread in a fresh process (a run's first)."""
    probe = (
        "from excit_cli.blas import _loaded_openblas, one_blas_thread\n"
        "with one_blas_thread(with_scipy=True):\n"
        "    print([get() for _, get in _loaded_openblas()])\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["[1,", "1]"]  # numpy's and scipy's
