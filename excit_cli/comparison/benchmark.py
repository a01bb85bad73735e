"""``excit benchmark``: the paper's comparison (Tables III, XI, XIV) on this machine.

Every method runs ``runs`` times from seeds 0..runs-1; success is judged by one continuous-time
checker for every method (:func:`continuous_margins`), and the table reports the success rate,
function evaluations, the maximum optimisation cost and the max / min / mean cond(H_b) among
the feasible results, in the paper's layout.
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

from excit_cli import __version__
from excit_cli.arrays import FloatArray
from excit_cli.choices import Model
from excit_cli.comparison.baselines import METHODS, HybridTrajectory, run_baseline
from excit_cli.errors import SettingsError, UnknownChoiceError
from excit_cli.excitation.problem import ExcitationProblem, ExcitationSettings, build_problem, solve
from excit_cli.excitation.tlbo import TLBOSettings
from excit_cli.files.limits import JointLimits
from excit_cli.files.outputs import atomic_outputs, finite_or_none, margins_csv
from excit_cli.files.plots import plot_conds
from excit_cli.options import empty_item
from excit_cli.trajectory.constraints import Margins
from excit_cli.trajectory.fourier import FourierCoefficients

ALL_METHODS = ("ours", *METHODS)


@dataclass(frozen=True)
class Scenario:
    """A comparison setting of the paper, as evaluation budgets.

    Attributes:
        model: 'body' (Table I limits) or 'payload' (Table XIII).
        population, iterations: our TLBO settings.
        evaluations: the baselines' MaxFunctionEvaluations (None: time budget only).
        time_budget: wall-clock budget of every method [s] (None: evaluations only).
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
    "payload-20s": Scenario("payload", 30, 100000, None, 20.0),
}
# Small enough for the test suite, still every method: coarse samples, one iteration.
QUICK = Scenario("payload", 2, 1, 4, sample_period=0.05)


def continuous_margins(
    trajectory: FourierCoefficients | HybridTrajectory, limits: JointLimits, n_grid: int = 6000
) -> Margins:
    """Margins of any trajectory at every t of its period: the one checker for all methods.

    A dense grid over (0, T_f] locates every local extremum of q, qd and qdd; each is then
    polished by Newton steps on the next derivative (clamped to a grid step), so the extrema
    are exact to round-off for smooth trajectories of either parameterisation.
    """
    period = trajectory.period
    h = period / n_grid
    t = np.asarray(h * np.arange(1, n_grid + 1), dtype=np.float64)
    derivs = _derivatives(trajectory)
    values = derivs(t, 4)
    idx = limits.moving
    highs, lows = [], []
    for level in range(3):
        signal = values[level][idx]
        hi, lo = signal.max(axis=1), signal.min(axis=1)
        for row, joint in enumerate(idx):
            s = signal[row]
            peaks = np.flatnonzero((s >= np.roll(s, 1)) & (s >= np.roll(s, -1)))
            dips = np.flatnonzero((s <= np.roll(s, 1)) & (s <= np.roll(s, -1)))
            for cand, pick in ((peaks, np.max), (dips, np.min)):
                if len(cand) == 0 or len(cand) > 64:
                    continue  # a flat signal: the grid value is exact
                tc = t[cand].copy()
                for _ in range(4):
                    d = derivs(tc, level + 2)
                    slope, curve = d[level + 1][joint], d[level + 2][joint]
                    with np.errstate(divide="ignore", invalid="ignore"):
                        step = np.where(curve != 0, -slope / curve, 0.0)
                    tc = np.clip(tc + np.clip(np.nan_to_num(step), -h, h), h * 1e-9, period)
                refined = pick(derivs(tc, level)[level][joint])
                if pick is np.max:
                    hi[row] = max(hi[row], refined)
                else:
                    lo[row] = min(lo[row], refined)
        highs.append(hi)
        lows.append(lo)
    start = derivs(np.array([0.0]), 2)
    return Margins.from_extrema(limits, highs, lows, start[1][idx, 0], start[2][idx, 0])


def _derivatives(
    trajectory: FourierCoefficients | HybridTrajectory,
) -> Callable[[FloatArray, int], list[FloatArray]]:
    if isinstance(trajectory, HybridTrajectory):
        return trajectory.derivatives
    polys = trajectory.signals(4)

    def fourier(t: FloatArray, order: int) -> list[FloatArray]:
        return [p(t) for p in polys[: order + 1]]

    return fourier


@dataclass(frozen=True)
class MethodRuns:
    """Every run of one method.

    Attributes:
        method: 'ours', 'A1', ..
        conds: (runs,) cond(H_b) of each result.
        feasible: (runs,) judged by :func:`continuous_margins`.
        evaluations: (runs,) objective evaluations.
        times: (runs,) optimisation cost [s].
        first_margins: margins of the first run (for the violation tables).
    """

    method: str
    conds: FloatArray
    feasible: NDArray[np.bool_]
    evaluations: NDArray[np.intp]
    times: FloatArray
    first_margins: Margins

    def row(self) -> dict[str, Any]:
        ok = self.conds[self.feasible]
        return {
            "method": self.method,
            "runs": len(self.conds),
            "success_rate": float(self.feasible.mean()),
            "evaluations_mean": float(self.evaluations.mean()),
            "evaluations_max": int(self.evaluations.max()),
            "max_cost_s": float(self.times.max()),
            "max_cond": finite_or_none(ok.max()) if ok.size else None,
            "min_cond": finite_or_none(ok.min()) if ok.size else None,
            "mean_cond": finite_or_none(ok.mean()) if ok.size else None,
        }


@dataclass(frozen=True)
class BenchmarkResult:
    """Everything a benchmark measured (see :func:`run_benchmark`)."""

    scenario: str
    settings: Scenario
    methods: list[MethodRuns]
    wall_time_s: float
    limits: JointLimits


def _problem(scenario: Scenario) -> ExcitationProblem:
    from excit_cli.inputs import resolve_inputs

    robot, limits = resolve_inputs("co605", None, None, scenario.model)
    return build_problem(
        robot,
        limits,
        ExcitationSettings(model=scenario.model, sample_period=scenario.sample_period),
    )


def parse_methods(text: str) -> tuple[str, ...]:
    """``--methods ours,A1,...`` to method names, each once (see :func:`run_benchmark`).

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


def run_benchmark(
    name: str,
    runs: int,
    methods: tuple[str, ...] = ALL_METHODS,
    on_run: Callable[[str, int, bool, float], None] | None = None,
) -> BenchmarkResult:
    """Run a scenario (or 'quick') for the given methods.

    Raises:
        UnknownChoiceError: an unknown scenario or method.
        SettingsError: runs < 1, no method or a method twice.
    """
    scenario = benchmark_scenario(name, runs, methods)
    problem = _problem(scenario)
    start = time.perf_counter()
    collected: list[MethodRuns] = []
    for method in methods:
        conds, feasible, evals, times = [], [], [], []
        first: Margins | None = None
        for seed in range(runs):
            if method == "ours":
                run = solve(
                    problem,
                    TLBOSettings(scenario.population, scenario.iterations),
                    seed,
                    scenario.time_budget,
                    processes=1,  # one core, like every baseline
                )
                trajectory: FourierCoefficients | HybridTrajectory = run.coefficients
                cond, n_eval, cost = run.cond, run.evaluations, run.wall_time_s
            else:
                base = run_baseline(
                    problem, method, seed, scenario.evaluations, scenario.time_budget
                )
                trajectory, cond, n_eval, cost = (
                    base.trajectory,
                    base.cond,
                    base.evaluations,
                    base.wall_time_s,
                )
            margins = continuous_margins(trajectory, problem.limits)
            first = first or margins
            conds.append(cond)
            feasible.append(margins.feasible)
            evals.append(n_eval)
            times.append(cost)
            if on_run is not None:
                on_run(method, seed, margins.feasible, cond)
        assert first is not None
        collected.append(
            MethodRuns(
                method, np.array(conds), np.array(feasible), np.array(evals), np.array(times), first
            )
        )
    return BenchmarkResult(name, scenario, collected, time.perf_counter() - start, problem.limits)


def _fmt(value: float | None, digits: int = 2) -> str:
    if value is None:
        return "-"
    return f"{value:.{digits}f}" if abs(value) < 1e5 else f"{value:.2e}"


def table_rows(result: BenchmarkResult) -> list[tuple[str, list[str]]]:
    """The paper's layout: one row per item, one column per method."""
    rows = [m.row() for m in result.methods]
    return [
        ("succ.rate [%]", [f"{100 * r['success_rate']:.0f}" for r in rows]),
        (
            "func.eval (mean / max)",
            [f"{r['evaluations_mean']:.0f} / {r['evaluations_max']}" for r in rows],
        ),
        ("opti.cost max [s]", [f"{r['max_cost_s']:.3f}" for r in rows]),
        ("max.cond", [_fmt(r["max_cond"]) for r in rows]),
        ("min.cond", [_fmt(r["min_cond"]) for r in rows]),
        ("mean.cond", [_fmt(r["mean_cond"]) for r in rows]),
    ]


def markdown(result: BenchmarkResult) -> str:
    head = [m.method for m in result.methods]
    lines = [
        f"# excit benchmark: {result.scenario}",
        "",
        f"co605, {result.settings.model} model; ours: N_pop {result.settings.population}, "
        f"N_iter {result.settings.iterations}; baselines: MaxFunctionEvaluations "
        f"{result.settings.evaluations}, time budget {result.settings.time_budget} s; "
        f"{len(result.methods[0].conds)} runs per method (seeds 0..); success judged in "
        "continuous time by one checker for every method. Baseline bound constraints: "
        "sample-grid extrema per joint (max q, -min q, max |qd|, max |qdd|).",
        f"Machine: {platform.machine()}, Python {platform.python_version()}, excit "
        f"{__version__}; total {result.wall_time_s:.1f} s.",
        "",
        "| item | " + " | ".join(head) + " |",
        "|---" * (len(head) + 1) + "|",
    ]
    for name, cells in table_rows(result):
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def csv_text(result: BenchmarkResult) -> str:
    rows = [m.row() for m in result.methods]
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


def write_benchmark(result: BenchmarkResult, out: Path) -> list[Path]:
    """benchmark.md, benchmark.csv, benchmark.json, benchmark.png, margins_<method>.csv."""
    names = ["benchmark.md", "benchmark.csv", "benchmark.json", "benchmark.png"]
    with atomic_outputs(out, BENCHMARK_FILES) as stage:
        (stage / "benchmark.md").write_text(markdown(result))
        (stage / "benchmark.csv").write_text(csv_text(result))
        doc = {
            "schema": "excit.benchmark/1",
            "excit_version": __version__,
            "scenario": result.scenario,
            "settings": result.settings.__dict__,
            "seeds": list(range(len(result.methods[0].conds))),
            "wall_time_s": result.wall_time_s,
            "methods": [m.row() for m in result.methods],
        }
        (stage / "benchmark.json").write_text(json.dumps(doc, indent=2) + "\n")
        plot_conds(
            [m.method for m in result.methods],
            [m.conds for m in result.methods],
            [m.feasible for m in result.methods],
            result.scenario,
            stage / "benchmark.png",
        )
        for m in result.methods:
            name = f"margins_{m.method}.csv"
            (stage / name).write_text(margins_csv(m.first_margins, result.limits))
            names.append(name)
    return [out / n for n in names]
