"""The independent (scenario, method, seed) runs of a benchmark, each judged and timed.

Each run is timed inside itself: its wall time [s] and its CPU time [s]
(``time.process_time`` of the process that ran it, around the optimisation only). On a shared
machine the CPU time is the run's own cost; the wall time also counts the time other programs
held the core. Every run has one BLAS thread (``excit_cli.blas``), whatever the
number of processes, so its numbers (cond, verdicts, evaluations) do not depend on it; a
time-budgeted run (payload-20s-wall) stops on the clock, and there they may.

:func:`scenario_run` is one run as a task of ``excit_cli.executors``: it takes only the
scenario, the method and the seed (a few bytes to send to a worker) and builds the scenario's
problem once per process (a forked worker inherits the one built here); only the run's record
travels back.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

from excit_cli.benchmarks.comparison.baselines import run_baseline
from excit_cli.benchmarks.comparison.judge import (
    SAMPLED_TOL,
    Trajectory,
    continuous_margins,
    worst_violation,
)
from excit_cli.blas import one_blas_thread
from excit_cli.budgets import check_processes as check_budget_processes
from excit_cli.choices import Model
from excit_cli.excitation.problem import ExcitationProblem, ExcitationSettings, build_problem
from excit_cli.excitation.search import (
    DEFAULT_OPTIMIZER,
    OPTIMIZERS,
    SearchSettings,
    run_search,
    search_settings,
)
from excit_cli.trajectory.constraints import Margins

# One optimisation (problem, method, seed) -> (trajectory, cond(H_b), evaluations, wall [s]).
OneRun = Callable[[ExcitationProblem, str, int], tuple[Trajectory, float, int, float]]


# The benchmark's methods that are ``excit optimize --optimizer`` runs, and their optimiser:
# 'ours' is the default (the paper's TLBO), every other registered one goes by its name.
OPTIMIZER_OF = {"ours": DEFAULT_OPTIMIZER} | {
    name: name for name in OPTIMIZERS if name != DEFAULT_OPTIMIZER
}


class OursBudget(Protocol):
    """A benchmark scenario's budget of ours (``benchmark.Scenario``)."""

    @property
    def population(self) -> int: ...
    @property
    def iterations(self) -> int: ...
    @property
    def time_budget(self) -> float | None: ...


class RunBudget(OursBudget, Protocol):
    """A benchmark scenario (``benchmark.Scenario``, hashable): its problem and every budget."""

    @property
    def model(self) -> Model: ...
    @property
    def evaluations(self) -> int | None: ...
    @property
    def sample_period(self) -> float: ...
    def __hash__(self) -> int: ...


def optimizer_run(
    problem: ExcitationProblem, method: str, scenario: OursBudget, seed: int
) -> tuple[Trajectory, float, int, float]:
    """'ours' (TLBO) or another optimiser as ``excit optimize --optimizer`` runs it, on one core.

    Its settings are those ``search_settings`` makes of the scenario: ours at its N_pop and
    N_iter; any other at ours' budget, N_pop (1 + 2 N_iter), with its own defaults otherwise
    (CMA-ES: its population and sigma0). With a time budget the run stops there.

    Returns:
        The trajectory, its cond(H_b), the evaluations made and the cost [s].
    """
    ours = search_settings(DEFAULT_OPTIMIZER, scenario.population, scenario.iterations, None)
    search: SearchSettings = ours
    if OPTIMIZER_OF[method] != DEFAULT_OPTIMIZER:
        search = search_settings(OPTIMIZER_OF[method], None, None, ours.evaluations)
    # One core, like every baseline.
    run = run_search(problem, search, seed, scenario.time_budget, processes=1)
    return run.coefficients, run.cond, run.evaluations, run.wall_time_s


class RunRecord(NamedTuple):
    """One judged run.

    Attributes:
        method, seed: which run.
        cond: cond(H_b) of its result.
        feasible: passes the continuous judge.
        sampled: passes the sampled judge (``judge.SAMPLED_TOL``).
        evaluations: objective evaluations.
        wall_s: optimisation wall time [s], as the method measures it.
        cpu_s: CPU time of the process around the optimisation [s].
        margins: continuous-time margins of its result.
        worst: None if it passes both judges, else its worst violation under each
            ({'continuous': .., 'sampled': ..}, see ``judge.Violation``).
    """

    method: str
    seed: int
    cond: float
    feasible: bool
    sampled: bool
    evaluations: int
    wall_s: float
    cpu_s: float
    margins: Margins
    worst: dict[str, Any] | None


def judged_run(problem: ExcitationProblem, one_run: OneRun, method: str, seed: int) -> RunRecord:
    """Run one optimisation with one BLAS thread, time it and judge its result."""
    with one_blas_thread(with_scipy=True):
        cpu = time.process_time()
        trajectory, cond, n_eval, wall = one_run(problem, method, seed)
        cpu = time.process_time() - cpu
    margins = continuous_margins(trajectory, problem.limits)
    at_samples = worst_violation(trajectory, problem.limits, problem.times)
    passes = bool(at_samples.amount <= SAMPLED_TOL)
    worst = None
    if not (margins.feasible and passes):
        anywhere = worst_violation(trajectory, problem.limits)
        worst = {"continuous": anywhere.as_dict(), "sampled": at_samples.as_dict()}
    return RunRecord(
        method, seed, cond, bool(margins.feasible), passes, n_eval, wall, cpu, margins, worst
    )


def check_processes(processes: int) -> int:
    """``--processes`` of a benchmark, checked.

    Raises:
        SettingsError: fewer than 1 or more than MAX_PROCESSES.
    """
    check_budget_processes(processes)
    return processes


@functools.lru_cache(maxsize=4)
def scenario_problem(scenario: RunBudget) -> ExcitationProblem:
    """co605's problem of a scenario, built once per process."""
    from excit_cli.inputs import resolve_inputs

    robot, limits = resolve_inputs("co605", None, None, scenario.model)
    return build_problem(
        robot,
        limits,
        ExcitationSettings(model=scenario.model, sample_period=scenario.sample_period),
    )


def run_method(
    problem: ExcitationProblem, method: str, seed: int, scenario: RunBudget
) -> tuple[Trajectory, float, int, float]:
    """One optimisation: its trajectory, cond(H_b), evaluations and cost [s]."""
    if method in OPTIMIZER_OF:
        return optimizer_run(problem, method, scenario, seed)
    base = run_baseline(problem, method, seed, scenario.evaluations, scenario.time_budget)
    return base.trajectory, base.cond, base.evaluations, base.wall_time_s


def scenario_run(scenario: RunBudget, method: str, seed: int) -> RunRecord:
    """One (scenario, method, seed) run, judged: a task for any ``excit_cli.executors``."""
    run = functools.partial(run_method, scenario=scenario)
    return judged_run(scenario_problem(scenario), run, method, seed)
