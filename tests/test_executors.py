"""Executors: a benchmark on a Dask cluster writes what it writes here; lost workers, lost
schedulers."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import pytest

from excit_cli.commands.benchmark import BenchmarkRequest, run_benchmark
from excit_cli.executors import DaskExecutor, Progress, SchedulerError


@pytest.fixture(scope="module")
def scheduler():
    """A local cluster of two worker processes on 127.0.0.1 (each with one thread)."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    yield cluster.scheduler_address
    cluster.close()


def test_a_quick_benchmark_through_a_scheduler_writes_the_same_csv_as_one_here(scheduler, tmp_path):
    """Two workers, runs finishing in any order: benchmark.csv byte for byte the same."""
    request = BenchmarkRequest("quick", runs=2, methods=("ours", "A1"), out=tmp_path / "here")
    here = run_benchmark(request)
    there = run_benchmark(
        BenchmarkRequest("quick", 2, ("ours", "A1"), scheduler=scheduler, out=tmp_path / "dask")
    )
    csv = (tmp_path / "here" / "benchmark.csv").read_text()
    assert (tmp_path / "dask" / "benchmark.csv").read_text() == csv
    assert there.report["processes"] == 2 and scheduler in there.report["executor"]
    assert here.report["executor"] == "1 process on this machine"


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


def test_an_unreachable_scheduler_is_refused_before_any_folder_is_made(tmp_path):
    """A closed port on 127.0.0.1: SchedulerError (exit 2) with the address, nothing written."""
    out = tmp_path / "out"
    request = BenchmarkRequest("quick", 1, ("ours",), scheduler="tcp://127.0.0.1:9", out=out)
    with pytest.raises(SchedulerError) as refused:
        run_benchmark(request)
    assert refused.value.exit_code == 2
    assert str(refused.value).startswith("--scheduler tcp://127.0.0.1:9: no Dask scheduler")
    assert "\n" not in str(refused.value)
    assert not out.exists()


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
