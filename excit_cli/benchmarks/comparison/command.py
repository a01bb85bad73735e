"""``excit benchmark`` as a library call: the paper's comparison run, judged and written.

The computation is :func:`~excit_cli.benchmarks.comparison.tables.compare_methods`; this
module gives it the shape of every command: a request in, an outcome out, its files written
(all or nothing).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from excit_cli.benchmarks.comparison.runs import check_processes
from excit_cli.benchmarks.comparison.tables import (
    ALL_METHODS,
    BenchmarkResult,
    benchmark_document,
    benchmark_scenario,
    compare_methods,
    write_benchmark,
)
from excit_cli.errors import SettingsError
from excit_cli.events import NO_EVENTS, Events
from excit_cli.executors import executor_for
from excit_cli.files.outfolder import claim_output_dir


@dataclass(frozen=True)
class BenchmarkRequest:
    """Everything ``excit benchmark`` is asked to do.

    Attributes:
        scenario: one of :data:`excit_cli.benchmarks.comparison.tables.SCENARIOS`, or 'quick' (every
            method on a small problem, for a first look).
        runs: runs per method, from seeds 0..runs-1.
        methods: the methods compared (:data:`excit_cli.benchmarks.comparison.tables.ALL_METHODS`),
            each once.
        processes: runs at a time on this machine; the results do not depend on it, except
            where a time budget stops a run.
        scheduler: address of a running dask.distributed scheduler (e.g.
            'tcp://10.0.0.5:8786'): every run is one task there, instead of ``processes``
            here; the same results (needs the ``cluster`` extra).
        out: output directory (benchmark.md, .csv, .json, .png, margins_<method>.csv).
    """

    scenario: str = "single-step"
    runs: int = 20
    methods: tuple[str, ...] = ALL_METHODS
    processes: int = 1
    scheduler: str | None = None
    out: Path = Path("excit-benchmark")


@dataclass(frozen=True)
class BenchmarkOutcome:
    """What a benchmark measured and wrote.

    Attributes:
        result: every method's runs, judged.
        files: paths written.
    """

    result: BenchmarkResult
    files: tuple[Path, ...]

    def document(self) -> dict[str, Any]:
        """benchmark.json's contents (schema excit.benchmark/1), as ``--json`` prints them."""
        return benchmark_document(self.result)


def run_benchmark(request: BenchmarkRequest, events: Events | None = None) -> BenchmarkOutcome:
    """Check the request, run every method ``request.runs`` times and write the files.

    Args:
        events: told the progress after every run, in the order they finish (runs done of
            runs x methods; ``detail``: 'METHOD seed SEED: feasible BOOL, cond COND', the
            continuous-time success and cond(H_b)).

    Raises:
        UnknownChoiceError: an unknown scenario or method.
        SettingsError: runs < 1, no method or a method twice, processes < 1, or processes
            with a scheduler.
        SchedulerError: the scheduler does not answer (before any run).
        OutputError: ``request.out`` cannot be written (before any run).
    """
    benchmark_scenario(request.scenario, request.runs, request.methods)
    check_processes(request.processes)
    if request.scheduler is not None and request.processes != 1:
        raise SettingsError(
            "--processes and --scheduler: give one (with --scheduler its workers decide how "
            "many runs go at a time)"
        )
    told = NO_EVENTS if events is None else events
    total, done = request.runs * len(request.methods), 0

    def ran(method: str, seed: int, feasible: bool, cond: float) -> None:
        nonlocal done
        done += 1
        told.progress(done, total, f"{method} seed {seed}: feasible {feasible}, cond {cond:.4g}")

    executor = executor_for(request.processes, request.scheduler)
    # connected first, and the folder claimed: either failing stops it before any run
    with executor, claim_output_dir(request.out):
        result = compare_methods(
            request.scenario, request.runs, request.methods, ran, executor=executor
        )
        files = write_benchmark(result, request.out)
    return BenchmarkOutcome(result, tuple(files))
