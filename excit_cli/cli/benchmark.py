"""``excit benchmark`` on the command line. Thin: parse, call the library, print."""

from __future__ import annotations

from pathlib import Path

from excit_cli.cli import options as opt
from excit_cli.cli import views
from excit_cli.cli.console import ConsoleEvents, err_console, out_console, print_json, reported


def benchmark(
    scenario: opt.Scenario = "single-step",
    runs: opt.Runs = 20,
    methods: opt.Methods = "ours,cma-es,A1,A2,B1,B2,C1,C2",
    quick: opt.Quick = False,
    paper: opt.Paper = False,
    processes: opt.BenchmarkProcesses = 1,
    scheduler: opt.Scheduler = None,
    out: opt.Out = Path("excit-benchmark"),
    json_out: opt.Json = False,
) -> None:
    """Reproduce the paper's comparison (Tables III, XI, XIV), here or on a Dask cluster."""
    from excit_cli.benchmarks.comparison.command import BenchmarkRequest, run_benchmark
    from excit_cli.benchmarks.comparison.tables import parse_methods, table_rows
    from excit_cli.executors import Progress

    with reported():
        request = BenchmarkRequest(
            scenario="quick" if quick else scenario,
            runs=2 if quick and runs == 20 else runs,  # --quick's own default: 2 runs
            methods=parse_methods(methods),
            processes=processes,
            scheduler=scheduler,
            out=out,
        )
        runs_done = Progress(request.runs * len(request.methods))

        def ran(done: int, total: int, detail: str) -> None:  # a line per run, with the ETA
            told = runs_done.tick()
            if not json_out:
                err_console.print(f"{detail} ({told})", highlight=False)

        outcome = run_benchmark(request, ConsoleEvents(progress=ran))
    if json_out:
        print_json(outcome.document())
        return
    result = outcome.result
    out_console.print(views.benchmark_table(result, table_rows(result, paper), paper))
    out_console.print(f"written to {outcome.files[0].parent} ({result.wall_time_s:.1f} s)")
