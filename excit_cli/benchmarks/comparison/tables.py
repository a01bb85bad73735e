"""``excit benchmark``: the paper's comparison (Tables III, XI, XIV) on this machine.

Every method runs ``runs`` times from seeds 0..runs-1; every result is judged twice, by the same
judges for every method (:mod:`~excit_cli.benchmarks.comparison.judge`): in continuous time
and, as the paper does, at the samples of H_b within fmincon's default ConstraintTolerance.
The table reports both success rates, function evaluations, the maximum optimisation cost and
the max / min / mean cond(H_b) among the results that pass the sampled judge, in the paper's
layout; with the paper's figures beside ours on request
(:mod:`~excit_cli.benchmarks.comparison.paper`).
"""

from __future__ import annotations

import csv
import io
import json
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.benchmarks.comparison.baselines import METHODS
from excit_cli.benchmarks.comparison.judge import CRITERIA, SAMPLED_TOL
from excit_cli.benchmarks.comparison.paper import PAPER, paper_cell, paper_note
from excit_cli.benchmarks.comparison.runs import (
    OPTIMIZER_OF,
    RunRecord,
    check_processes,
    scenario_problem,
    scenario_run,
)
from excit_cli.choices import Model
from excit_cli.domain.limits import JointLimits
from excit_cli.errors import SettingsError, UnknownChoiceError
from excit_cli.excitation.problem import ExcitationProblem
from excit_cli.executors import Executor, LocalExecutor
from excit_cli.files.outfolder import atomic_outputs
from excit_cli.files.outputs import finite_or_none, margins_csv
from excit_cli.options import empty_item
from excit_cli.plots.optimize import plot_conds
from excit_cli.trajectory.constraints import Margins
from excit_cli.version import __version__

# Every method --methods takes: each registered optimiser ('ours' is the default one) and
# the baselines of the paper.
ALL_METHODS = (*OPTIMIZER_OF, *METHODS)
# The comparison run when no method is named: the paper's, and CMA-ES (issue 15).
DEFAULT_METHODS = ("ours", "cma-es", *METHODS)


@dataclass(frozen=True)
class Scenario:
    """A comparison setting of the paper, as evaluation budgets.

    Attributes:
        model: 'body' (Table I limits) or 'payload' (Table XIII).
        population, iterations: our TLBO settings.
        evaluations: the baselines' MaxFunctionEvaluations (None: time budget only).
        time_budget: wall-clock budget of every method [s] (None: evaluations only); its
            results depend on the machine and its load.
        sample_period: dt of H_b [s].
    """

    model: Model
    population: int
    iterations: int
    evaluations: int | None
    time_budget: float | None = None
    sample_period: float = 0.008


SCENARIOS = {
    "single-step": Scenario("body", 2, 1, 6),
    "multistep": Scenario("body", 15, 10, 4200),
    "payload-1s": Scenario("payload", 6, 2, 30),
    "payload-5s": Scenario("payload", 30, 2, 140),
    # The paper's 20 s as evaluations (docs/performance.md, "Budgets that do not depend on the
    # machine"): its 1 s and 5 s budgets are 30 and 140-150 evaluations, 28-30 a second, so
    # 20 s is 4 x 140 = 560 for the baselines and N_iter 9 (30 x 19 = 570) for ours at its 5 s
    # N_pop.
    "payload-20s": Scenario("payload", 30, 9, 560),
    # The same on the wall clock, as in the paper: 20 s for every method, whatever it gets done.
    "payload-20s-wall": Scenario("payload", 30, 100000, None, 20.0),
}
# Small enough for the test suite, still every method: coarse samples, one iteration.
QUICK = Scenario("payload", 2, 1, 4, sample_period=0.05)


@dataclass(frozen=True)
class MethodRuns:
    """Every run of one method.

    Attributes:
        method: 'ours', 'A1', ..
        conds: (runs,) cond(H_b) of each result.
        feasible: (runs,) passes the continuous judge (:func:`continuous_margins`).
        sampled: (runs,) passes the sampled judge (the paper's, ``judge.SAMPLED_TOL``).
        evaluations: (runs,) objective evaluations.
        times: (runs,) optimisation wall time [s].
        cpu_times: (runs,) optimisation CPU time [s] (the cost the table shows).
        first_margins: margins of the first run (for the violation tables).
        worst: per run, None if it passes both judges, else its worst violation under each
            ({'continuous': .., 'sampled': ..}, see ``judge.Violation``).
    """

    method: str
    conds: FloatArray
    feasible: NDArray[np.bool_]
    sampled: NDArray[np.bool_]
    evaluations: NDArray[np.intp]
    times: FloatArray
    cpu_times: FloatArray
    first_margins: Margins
    worst: tuple[dict[str, Any] | None, ...]

    def row(self) -> dict[str, Any]:
        """The summary; cond statistics over the runs that pass the sampled judge."""
        ok = self.conds[self.sampled]
        return {
            "method": self.method,
            "runs": len(self.conds),
            "success_rate": float(self.feasible.mean()),
            "success_rate_sampled": float(self.sampled.mean()),
            "evaluations_mean": float(self.evaluations.mean()),
            "evaluations_max": int(self.evaluations.max()),
            "max_cost_s": float(self.times.max()),
            "max_cpu_s": float(self.cpu_times.max()),
            "max_cond_all_runs": finite_or_none(self.conds.max()),
            "max_cond": finite_or_none(ok.max()) if ok.size else None,
            "min_cond": finite_or_none(ok.min()) if ok.size else None,
            "mean_cond": finite_or_none(ok.mean()) if ok.size else None,
        }

    def run_records(self) -> list[dict[str, Any]]:
        """One record per run (seed order): judges, cond, cost and, if it fails, where."""
        return [
            {
                "seed": k,
                "cond": finite_or_none(self.conds[k]),
                "success_continuous": bool(self.feasible[k]),
                "success_sampled": bool(self.sampled[k]),
                "evaluations": int(self.evaluations[k]),
                "cost_s": float(self.times[k]),
                "cpu_s": float(self.cpu_times[k]),
                "worst_violation": self.worst[k],
            }
            for k in range(len(self.conds))
        ]


@dataclass(frozen=True)
class BenchmarkResult:
    """Everything a benchmark measured (see :func:`compare_methods`)."""

    scenario: str
    settings: Scenario
    methods: list[MethodRuns]
    wall_time_s: float
    limits: JointLimits
    processes: int = 1
    executor: str = "1 process on this machine"


def _problem(scenario: Scenario) -> ExcitationProblem:
    return scenario_problem(scenario)


def parse_methods(text: str) -> tuple[str, ...]:
    """``--methods ours,A1,...`` to method names, each once (see :func:`compare_methods`).

    Raises:
        SettingsError: no method, an empty item, or a method given twice.
        UnknownChoiceError: an unknown method.
    """
    methods = tuple(m.strip() for m in text.split(","))
    _check_methods(methods)
    return methods


def _check_methods(methods: tuple[str, ...]) -> None:
    if not any(methods):
        raise SettingsError(
            f"--methods: expected one or more of {', '.join(ALL_METHODS)}, separated by commas"
        )
    for k, method in enumerate(methods):
        if not method:
            raise empty_item("--methods", f"item {k + 1}")
        if method not in ALL_METHODS:
            raise UnknownChoiceError("method", method, ALL_METHODS)
        if method in methods[:k]:
            raise SettingsError(f"--methods: '{method}' is given twice")


def benchmark_scenario(name: str, runs: int, methods: tuple[str, ...]) -> Scenario:
    """The scenario of a benchmark request, checked (before any folder is made).

    Raises:
        UnknownChoiceError: an unknown scenario or method.
        SettingsError: runs < 1, no method or a method twice.
    """
    if name != "quick" and name not in SCENARIOS:
        raise UnknownChoiceError("scenario", name, [*SCENARIOS, "quick"])
    _check_methods(tuple(methods))
    if runs < 1:
        raise SettingsError(f"--runs must be at least 1, got {runs}")
    return QUICK if name == "quick" else SCENARIOS[name]


def compare_methods(
    name: str,
    runs: int,
    methods: tuple[str, ...] = DEFAULT_METHODS,
    on_run: Callable[[str, int, bool, float], None] | None = None,
    processes: int = 1,
    executor: Executor | None = None,
) -> BenchmarkResult:
    """Run a scenario (or 'quick') for the given methods on ``executor``.

    Every (scenario, method, seed) run is one task (``runs.scenario_run``); without an
    executor, ``processes`` runs at a time on this machine (``executors.LocalExecutor``); an
    executor given is entered already. ``on_run(method, seed, continuous success, cond)`` is
    called after every run (in the order they finish). The results do not depend on the
    executor or its workers, except where a time budget stops a run (payload-20s-wall).

    Raises:
        UnknownChoiceError: an unknown scenario or method.
        SettingsError: runs < 1, no method or a method twice, processes < 1.
    """
    scenario = benchmark_scenario(name, runs, methods)
    check_processes(processes)
    problem = _problem(scenario)  # here first: a forked worker inherits it
    runner = executor if executor is not None else LocalExecutor(processes)
    start = time.perf_counter()
    jobs = [(scenario, method, seed) for method in methods for seed in range(runs)]

    def done(_: int, record: RunRecord) -> None:
        if on_run is not None:
            on_run(record.method, record.seed, record.feasible, record.cond)

    records = runner.run(scenario_run, jobs, done)
    by_job = {(r.method, r.seed): r for r in records}
    collected = [_method_runs(m, [by_job[m, k] for k in range(runs)]) for m in methods]
    wall = time.perf_counter() - start
    return BenchmarkResult(
        name, scenario, collected, wall, problem.limits, runner.workers, runner.describe()
    )


def _method_runs(method: str, records: list[RunRecord]) -> MethodRuns:
    return MethodRuns(
        method,
        np.array([r.cond for r in records]),
        np.array([r.feasible for r in records]),
        np.array([r.sampled for r in records]),
        np.array([r.evaluations for r in records]),
        np.array([r.wall_s for r in records]),
        np.array([r.cpu_s for r in records]),
        records[0].margins,
        tuple(r.worst for r in records),
    )


def _fmt(value: float | None, digits: int = 2) -> str:
    if value is None:
        return "-"
    return f"{value:.{digits}f}" if abs(value) < 1e5 else f"{value:.2e}"


def table_rows(result: BenchmarkResult, paper: bool = False) -> list[tuple[str, list[str]]]:
    """The paper's layout: one row per item, one column per method.

    With ``paper``, a cell the paper has a figure for reads 'ours / paper' (see
    :data:`excit_cli.benchmarks.comparison.paper.PAPER`).
    """
    rows = [m.row() for m in result.methods]
    table = [
        ("succ.rate (continuous) [%]", [f"{100 * r['success_rate']:.0f}" for r in rows]),
        ("succ.rate (sampled) [%]", [f"{100 * r['success_rate_sampled']:.0f}" for r in rows]),
        (
            "func.eval (mean / max)",
            [f"{r['evaluations_mean']:.0f} / {r['evaluations_max']}" for r in rows],
        ),
        ("opti.cost max (CPU) [s]", [f"{r['max_cpu_s']:.3f}" for r in rows]),
        ("max.cond (all runs)", [_fmt(r["max_cond_all_runs"]) for r in rows]),
        ("max.cond", [_fmt(r["max_cond"]) for r in rows]),
        ("min.cond", [_fmt(r["min_cond"]) for r in rows]),
        ("mean.cond", [_fmt(r["mean_cond"]) for r in rows]),
    ]
    if not paper:
        return table
    # The paper prints one evaluation count: beside it, our maximum alone.
    table[2] = ("func.eval max", [str(r["evaluations_max"]) for r in rows])
    out = []
    for name, cells in table:
        theirs = [paper_cell(result.scenario, name, m.method) for m in result.methods]
        out.append(
            (name, [c if p is None else f"{c} / {p}" for c, p in zip(cells, theirs, strict=True)])
        )
    return out


def markdown(result: BenchmarkResult) -> str:
    head = [m.method for m in result.methods]
    settings = result.settings
    lines = [
        f"# excit benchmark: {result.scenario}",
        "",
        f"co605, {settings.model} model; ours: N_pop {settings.population}, "
        f"N_iter {settings.iterations}; baselines: MaxFunctionEvaluations "
        f"{settings.evaluations}, time budget {settings.time_budget} s; "
        f"{len(result.methods[0].conds)} runs per method (seeds 0..). Success is judged for "
        "every method by the same two judges: continuous (every bound at every t, to 1e-9 of "
        "the range or bound; qd(0), qdd(0) to 1e-12 of the bound) and sampled (the paper's: "
        f"every bound at the samples t_j = j dt of H_b, dt {settings.sample_period} s, and "
        f"qd(0) = qdd(0) = 0, each to {SAMPLED_TOL:g} in its SI unit, fmincon's default "
        "ConstraintTolerance). The cond statistics are over the runs that pass the sampled "
        "judge; 'max.cond (all runs)' over every run. Baseline bound constraints at the samples: "
        "SLSQP (A1, B1, C1) one per joint, bound and sample; trust-constr (A2, B2, C2) the "
        "extrema per joint (max q, -min q, max |qd|, max |qdd|). opti.cost is each run's CPU "
        "time (its process's, around the optimisation; one BLAS thread per run); its wall "
        f"time is in benchmark.json. Runs made {result.processes} at a time "
        f"({result.executor}).",
        f"Machine: {platform.machine()}, Python {platform.python_version()}, excit "
        f"{__version__}; total {result.wall_time_s:.1f} s.",
        "",
    ]
    tables = [("", False)]
    if result.scenario in PAPER:
        tables.append((paper_note(result.scenario), True))
    for note, paper in tables:
        if note:
            lines += [note, ""]
        lines += ["| item | " + " | ".join(head) + " |", "|---" * (len(head) + 1) + "|"]
        for name, cells in table_rows(result, paper):
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


# The timings: in benchmark.json and .md, not in benchmark.csv, which holds only what the
# seeds decide (the same for any executor and number of workers).
TIMES = ("max_cost_s", "max_cpu_s")


def csv_text(result: BenchmarkResult) -> str:
    rows = [{k: v for k, v in m.row().items() if k not in TIMES} for m in result.methods]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


# Every file a benchmark run can write: a rerun with fewer methods leaves no older margins file.
BENCHMARK_FILES = (
    "benchmark.md",
    "benchmark.csv",
    "benchmark.json",
    "benchmark.png",
    *(f"margins_{m}.csv" for m in ALL_METHODS),
)


def benchmark_document(result: BenchmarkResult) -> dict[str, Any]:
    """The contents of benchmark.json (schema excit.benchmark/1, docs/files.md)."""
    return {
        "schema": "excit.benchmark/1",
        "excit_version": __version__,
        "scenario": result.scenario,
        "settings": result.settings.__dict__,
        "seeds": list(range(len(result.methods[0].conds))),
        "wall_time_s": result.wall_time_s,
        "processes": result.processes,
        "executor": result.executor,
        "criteria": CRITERIA,
        "methods": [m.row() | {"runs_detail": m.run_records()} for m in result.methods],
        "paper": PAPER[result.scenario].__dict__ if result.scenario in PAPER else None,
    }


def write_benchmark(result: BenchmarkResult, out: Path) -> list[Path]:
    """benchmark.md, benchmark.csv, benchmark.json, benchmark.png, margins_<method>.csv."""
    names = ["benchmark.md", "benchmark.csv", "benchmark.json", "benchmark.png"]
    with atomic_outputs(out, BENCHMARK_FILES) as stage:
        (stage / "benchmark.md").write_text(markdown(result))
        (stage / "benchmark.csv").write_text(csv_text(result))
        document = json.dumps(benchmark_document(result), indent=2)
        (stage / "benchmark.json").write_text(document + "\n")
        plot_conds(
            [m.method for m in result.methods],
            [m.conds for m in result.methods],
            [m.sampled for m in result.methods],
            result.scenario,
            stage / "benchmark.png",
        )
        for m in result.methods:
            name = f"margins_{m.method}.csv"
            (stage / name).write_text(margins_csv(m.first_margins, result.limits))
            names.append(name)
    return [out / n for n in names]
