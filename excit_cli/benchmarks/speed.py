"""Benchmarks (``make bench``): speed of the objective and of whole runs, and seed studies.

Speed is measured here, never in the test suite. Every figure is the median of repeated runs
in one process, next to a baseline measured in the same process: the straightforward
evaluation (pinocchio's regressor once per sample into the full standard regressor, rows and
base columns sliced out, cond from a Householder QR), so the ratio is read off one run.

    python -m excit_cli.benchmarks.speed                        # speed tables (co605 body, payload)
    python -m excit_cli.benchmarks.speed study --runs 20        # Table XI setting, body model
    python -m excit_cli.benchmarks.speed study --model payload  # Table XIV (N_pop 6, N_iter 2)
    python -m excit_cli.benchmarks.speed study --optimizer cma-es --evaluations 3000
    python -m excit_cli.benchmarks.speed compare --evaluations 315 --out both.png  # one plot
"""

from __future__ import annotations

import platform
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from excit_cli.dynamics.payload import PayloadPlan
from excit_cli.dynamics.regressor import body_regressor, inertial_regressor
from excit_cli.excitation.criteria import condition_number_qr
from excit_cli.excitation.problem import ExcitationProblem, ExcitationSettings, build_problem
from excit_cli.excitation.search import (
    DEFAULT_OPTIMIZER,
    OPTIMIZERS,
    describe,
    run_search,
    search_settings,
)
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.trajectory.constraints import margins


def straightforward_objective(problem: ExcitationProblem, x: np.ndarray) -> float:
    """The baseline: per-sample pinocchio into the full regressor, slice, QR cond."""
    coeffs = problem.decode(x)
    q, qd, qdd = coeffs.evaluate(problem.times)
    full = body_regressor(problem.robot, q.T, qd.T, qdd.T, problem.settings.drives)
    h = full[:, problem.limits.moving, :][:, :, problem.base.columns]
    return condition_number_qr(h.reshape(-1, problem.base.n_base))


def _median_time(func: Callable[[], Any], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _problem(settings: ExcitationSettings) -> ExcitationProblem:
    from excit_cli.inputs import resolve_inputs

    robot, limits = resolve_inputs("co605", None, None, settings.model)
    return build_problem(robot, limits, settings)


def speed(repeats: int = 5) -> None:
    """Print the speed tables for the co605 body and payload models."""
    from excit_cli.excitation.parallel import available_cores

    print(
        f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
        f"{available_cores()} cores available, python {platform.python_version()}, "
        f"numpy {np.__version__}; median of {repeats}"
    )
    _speed_body(repeats)
    _speed_payload(repeats)


def _print_table(rows: list[tuple[str, float]]) -> None:
    print(f"{'item':<60}{'time':>12}")
    for name, value in rows:
        print(f"{name:<60}{value * 1e3:>9.2f} ms")


def _speed_body(repeats: int) -> None:
    problem = _problem(ExcitationSettings())
    rng = np.random.default_rng(0)
    raws = [rng.uniform(-3, 3, problem.n_vars) for _ in range(20)]
    xs = [problem.correct(raw) for raw in raws]
    for x in xs[:2]:  # warm-up
        problem.objective(x)
        straightforward_objective(problem, x)
    values = [problem.objective(x) for x in xs]
    baseline_values = [straightforward_objective(problem, x) for x in xs]
    worst = max(abs(a / b - 1.0) for a, b in zip(values, baseline_values, strict=True))

    def per_item(func: Callable[[np.ndarray], Any], items: list[np.ndarray]) -> float:
        return _median_time(lambda: [func(x) for x in items], repeats) / len(items)

    base_eval = per_item(lambda raw: straightforward_objective(problem, problem.correct(raw)), raws)
    fast_eval = per_item(problem.evaluate, raws)
    batched_eval = _median_time(lambda: problem.evaluate_many(raws[:15]), repeats) / 15
    correct = per_item(problem.correct, raws)
    q, qd, qdd = problem.decode(xs[0]).evaluate(problem.times)
    states = (q.T, qd.T, qdd.T)
    t_pin = _median_time(lambda: inertial_regressor(problem.robot, *states), 3 * repeats)
    t_batched = _median_time(lambda: problem.plan.stacked(*states, problem.work), 3 * repeats)
    default = TLBOSettings(15, 10)
    run_one = _median_time(lambda: solve(problem, default, seed=0, processes=1), repeats)
    used: list[int] = []  # the processes the default chose, read off the timed runs
    run_default = _median_time(
        lambda: used.append(solve(problem, default, seed=0).processes), repeats
    )
    processes = used[-1]
    run_single = _median_time(lambda: solve(problem, TLBOSettings(2, 1), seed=0), repeats)
    per_run_eval = run_default / 315

    rows_h = problem.n_moving * len(problem.times)
    print(f"co605 body model: H_b {rows_h} x {problem.base.n_base}, 315 evaluations per run")
    _print_table(
        [
            ("evaluation, straightforward (per-sample pinocchio, QR)", base_eval),
            ("evaluation, excit, one process (Algorithm 1 + objective)", fast_eval),
            ("  of which Algorithm 1", correct),
            ("evaluation, excit, in a class of 15 (Algorithm 1 in one pass)", batched_eval),
            ("H_b only, pinocchio per sample (750 states, regressor)", t_pin),
            ("H_b only, excit batched Newton-Euler (H_b^T, base columns)", t_batched),
            ("straightforward default run (315 x evaluation, estimate)", 315 * base_eval),
            ("full default run, one process (N_pop 15, N_iter 10)", run_one),
            (f"full default run, default ({processes} processes)", run_default),
            ("  per evaluation (run / 315)", per_run_eval),
            ("single-step run (N_pop 2, N_iter 1)", run_single),
        ]
    )
    print(
        f"ratio evaluation straightforward / excit: {base_eval / fast_eval:.2f}x one at a "
        f"time, {base_eval / batched_eval:.2f}x in a class, "
        f"{base_eval / per_run_eval:.2f}x in the default run"
    )
    print(f"largest relative cond difference between the two objectives: {worst:.1e}")


def _speed_payload(repeats: int) -> None:
    problem = _problem(ExcitationSettings(model="payload"))
    plan = problem.plan
    assert isinstance(plan, PayloadPlan)
    rng = np.random.default_rng(0)
    raws = [rng.uniform(-3, 3, problem.n_vars) for _ in range(20)]

    def baseline(raw: np.ndarray) -> float:
        coeffs = problem.decode(problem.correct(raw))
        q, qd, qdd = coeffs.evaluate(problem.times)
        full = body_regressor(problem.robot, q.T, qd.T, qdd.T, problem.settings.drives)
        j = plan.frame.joint
        width = problem.settings.drives.per_joint()
        y = full[:, plan.rows][:, :, width * j : width * j + 10] @ plan.frame.transform
        return condition_number_qr(y.reshape(-1, 10))

    def per_item(func: Callable[[np.ndarray], Any]) -> float:
        return _median_time(lambda: [func(raw) for raw in raws], repeats) / len(raws)

    base_eval = per_item(baseline)
    fast_eval = per_item(problem.evaluate)
    batched_eval = _median_time(lambda: problem.evaluate_many(raws[:6]), repeats) / 6
    correct = per_item(problem.correct)
    walls = [solve(problem, TLBOSettings(6, 2), seed=0).wall_time_s for _ in range(repeats)]
    command = _median_time(_payload_command, repeats)
    print(
        f"co605 payload model (Table XIII): H_b {plan.rows.size * len(problem.times)} x 10, "
        "30 evaluations per run (N_pop 6, N_iter 2)"
    )
    _print_table(
        [
            ("evaluation, straightforward (per-sample pinocchio, QR)", base_eval),
            ("evaluation, excit (Algorithm 1 + objective)", fast_eval),
            ("  of which Algorithm 1", correct),
            ("evaluation, excit, in a class of 6 (Algorithm 1 in one pass)", batched_eval),
            ("straightforward run (30 x evaluation, estimate)", 30 * base_eval),
            ("full run (wall_time_s)", statistics.median(walls)),
            ("whole command, start-up included (excit optimize --model payload)", command),
        ]
    )
    print(f"ratio evaluation straightforward / excit: {base_eval / fast_eval:.2f}x")


_PAYLOAD_COMMAND = (
    sys.executable,
    *("-m", "excit_cli", "optimize", "--model", "payload", "--population", "6"),
    *("--iterations", "2"),
)


def _payload_command() -> None:
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as out:
        subprocess.run(
            [*_PAYLOAD_COMMAND, "--out", out],
            check=True,
            capture_output=True,
        )


def study(
    runs: int,
    population: int | None,
    iterations: int | None,
    model: str,
    optimizer: str = "tlbo",
    evaluations: int | None = None,
    sigma0: float | None = None,
) -> None:
    """Seeded runs on co605 (Table I or XIII): feasibility and cond statistics.

    Each result is judged in continuous time by the check ``excit check`` makes on its
    coefficients.yaml (:func:`excit_cli.trajectory.constraints.margins`). CPU time is this
    process's and its workers' (the ratio of two optimisers in one run holds under load).
    """
    problem = _problem(ExcitationSettings(model=model))
    search = search_settings(optimizer, population, iterations, evaluations, 3.0, sigma0)
    conds, walls, feasible = [], [], 0
    cpu_start = _cpu_time()
    for seed in range(runs):
        result = run_search(problem, search, seed)
        conds.append(result.cond)
        walls.append(result.wall_time_s)
        feasible += margins(result.coefficients, problem.limits).feasible
        print(
            f"seed {seed:3d}: cond {result.cond:8.3f}  feasible {result.feasible}  "
            f"evaluations {result.evaluations}  wall {result.wall_time_s:6.3f} s",
            flush=True,
        )
    cpu = _cpu_time() - cpu_start
    c = np.array(conds)
    print(
        f"co605 {model} {describe(search)}, {runs} seeds: feasible {feasible}/{runs}; cond "
        f"median {np.median(c):.2f} min {c.min():.2f} max {c.max():.2f} mean {c.mean():.2f}; "
        f"wall_time_s median {np.median(walls):.3f} max {max(walls):.3f}; "
        f"CPU {cpu:.1f} s in all"
    )


def compare(evaluations: int, seed: int, model: str, out: str) -> None:
    """Every optimiser at one budget and seed, their convergence on one plot (``out``)."""
    from pathlib import Path

    from excit_cli.commands.optimize import convergence_curve
    from excit_cli.plots.optimize import plot_convergence

    problem = _problem(ExcitationSettings(model=model))
    curves = []
    for optimizer in OPTIMIZERS:
        search = search_settings(optimizer, None, None, evaluations, 3.0)
        result = run_search(problem, search, seed)
        curves.append(convergence_curve(result))
        print(f"{describe(search)}: cond {result.cond:.3f}, feasible {result.feasible}")
    plot_convergence(curves, "cond", Path(out))
    print(f"wrote {out}")


def _cpu_time() -> float:
    """CPU time [s] of this process and its ended children (the pool's workers)."""
    import os

    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main(argv: list[str]) -> None:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m excit_cli.benchmarks.speed")
    sub = parser.add_subparsers(dest="command")
    study_args = sub.add_parser("study", help="seeded runs: feasibility and cond statistics")
    study_args.add_argument("--runs", type=int, default=20)
    study_args.add_argument("--model", choices=("body", "payload"), default="body")
    study_args.add_argument("--optimizer", choices=OPTIMIZERS, default=DEFAULT_OPTIMIZER)
    study_args.add_argument("--population", type=int)
    study_args.add_argument("--iterations", type=int)
    study_args.add_argument("--evaluations", type=int)
    study_args.add_argument("--sigma0", type=float)
    compare_args = sub.add_parser("compare", help="every optimiser's convergence on one plot")
    compare_args.add_argument("--evaluations", type=int, default=315)
    compare_args.add_argument("--seed", type=int, default=0)
    compare_args.add_argument("--model", choices=("body", "payload"), default="body")
    compare_args.add_argument("--out", default="convergence_compare.png")
    args = parser.parse_args(argv)
    if args.command == "compare":
        compare(args.evaluations, args.seed, args.model, args.out)
    elif args.command == "study":
        paper = (15, 10) if args.model == "body" else (6, 2)
        population, iterations = args.population, args.iterations
        # the paper's run for its optimiser, every other one at its budget (315 or 30)
        if args.evaluations is None and args.optimizer == DEFAULT_OPTIMIZER:
            population, iterations = population or paper[0], iterations or paper[1]
        elif args.evaluations is None:
            args.evaluations = search_settings(DEFAULT_OPTIMIZER, *paper, None).evaluations
        study(
            args.runs,
            population,
            iterations,
            args.model,
            args.optimizer,
            args.evaluations,
            args.sigma0,
        )
    else:
        speed()


if __name__ == "__main__":
    main(sys.argv[1:])
