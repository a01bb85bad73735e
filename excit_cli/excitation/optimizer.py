"""What an optimiser is: the protocol each one implements, its inputs, and the run they share.

An optimiser is one module with one object that satisfies :class:`Optimizer`, registered in
:mod:`excit_cli.excitation.search` (docs/design.md "Optimisers": how to add one). It parses its
settings from the options of ``excit optimize`` (:class:`SearchOptions`), refusing those it has
no use for, and runs on a problem through :func:`solve_with`, which owns what every run shares:
the generator of the seed, the clock and its deadline, the processes, one BLAS thread and the
:class:`~excit_cli.excitation.problem.ExcitationResult`. Every candidate goes through
Algorithm 1 (``problem.evaluate_many``), so whatever the optimiser, every answer is feasible.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, TypeVar

import numpy as np

from excit_cli.blas import one_blas_thread
from excit_cli.excitation.bookkeeping import SearchOutcome, Stop, deadline, process_count
from excit_cli.excitation.criteria import condition_number
from excit_cli.excitation.parallel import Pool
from excit_cli.excitation.problem import ExcitationProblem, ExcitationResult
from excit_cli.trajectory.constraints import margins

# The paper's multistep run (Sec. V-A-2): TLBO's defaults, and through N_pop (1 + 2 N_iter) =
# 315 every optimiser's default budget, so that they compare at the same cost.
PAPER_POPULATION, PAPER_ITERATIONS = 15, 10
DEFAULT_EVALUATIONS = PAPER_POPULATION * (1 + 2 * PAPER_ITERATIONS)
DEFAULT_INIT_RANGE = 3.0


@dataclass(frozen=True)
class SearchOptions:
    """The search options of ``excit optimize`` as given; None: not given.

    Attributes:
        population: ``--population``.
        iterations: ``--iterations``.
        evaluations: ``--evaluations``, the budget.
        init_range: ``--init-range``: start points are uniform in [-init_range, init_range].
        sigma0: CMA-ES's initial step (the library and ``benchmarks.speed`` only).
    """

    population: int | None = None
    iterations: int | None = None
    evaluations: int | None = None
    init_range: float = DEFAULT_INIT_RANGE
    sigma0: float | None = None


@dataclass(frozen=True)
class RunControls:
    """What the caller sets of a run, whatever its optimiser.

    Attributes:
        time_budget: stop after this many seconds [s] with the best so far (every candidate
            is feasible, so any stop is a valid answer); None spends the whole budget.
        processes: processes evaluating candidates, this one included; None: two for runs of
            ``bookkeeping.PARALLEL_MIN_EVALUATIONS`` or more where two cores are free. Without
            a time budget the result is the same for any number.
        on_evaluation: told (evaluations so far, best value so far) after every evaluation.
    """

    time_budget: float | None = None
    processes: int | None = None
    on_evaluation: Callable[[int, float], None] | None = None


class OptimizerSettings(Protocol):
    """The settings of one optimiser: a frozen dataclass (report.json lists its fields)."""

    __dataclass_fields__: ClassVar[dict[str, Any]]

    @property
    def evaluations(self) -> int:
        """The budget: evaluations of a run that is not stopped early."""
        ...

    @property
    def batch_size(self) -> int:
        """Candidates evaluated together, for the size checks (0: chosen by the run)."""
        ...

    def budget_cause(self) -> str:
        """The options that set the budget, with their values, for a refusal's message."""
        ...

    def describe(self) -> str:
        """One line naming the optimiser and its settings."""
        ...


S = TypeVar("S", bound=OptimizerSettings)


@dataclass(frozen=True)
class SearchSummary:
    """What a run's optimiser searched with: report.json's ``optimizer`` entry.

    Attributes:
        name: the optimiser's name.
        settings: its own settings as the run used them, by name, JSON-ready (each optimiser
            has its own: TLBO its fields, CMA-ES lambda as the run chose it and sigma0).
        budget: the evaluations the run may make.
        searched: what it varies, in words (None: not told).
    """

    name: str
    settings: Mapping[str, Any]
    budget: int
    searched: str | None = None

    def document(self) -> dict[str, Any]:
        """The ``optimizer`` entry: name, settings, budget and, if told, what it searched."""
        searched = {} if self.searched is None else {"searched": self.searched}
        return {"name": self.name, **self.settings, "budget": self.budget, **searched}


class Optimizer(Protocol[S]):
    """An optimiser of the excitation problem; ``--optimizer NAME`` picks one."""

    @property
    def name(self) -> str:
        """Its ``--optimizer`` name (report.json's ``optimizer.name``)."""
        ...

    @property
    def label(self) -> str:
        """Its name on the progress bar and in convergence.png."""
        ...

    @property
    def settings_type(self) -> type[S]:
        """The type of its settings."""
        ...

    def settings(self, options: SearchOptions) -> S:
        """Its settings from the options of ``excit optimize``.

        Raises:
            SettingsError: an option it does not take, or a bad value.
        """
        ...

    def run(
        self, problem: ExcitationProblem, settings: S, seed: int, controls: RunControls
    ) -> ExcitationResult:
        """Minimise the problem's criterion; every random choice from ``seed``."""
        ...

    def summary(self, settings: S, problem: ExcitationProblem) -> SearchSummary:
        """What it searches with on this problem (report.json's ``optimizer``)."""
        ...


# A search: (the run's pool, its generator, its stop) -> its outcome.
Search = Callable[[Pool, np.random.Generator, Stop], SearchOutcome]


def solve_with(
    problem: ExcitationProblem,
    search: Search,
    evaluations: int,
    seed: int,
    controls: RunControls,
    optimizer: str,
) -> ExcitationResult:
    """Run a search of ``evaluations`` on the run's pool, timed, with one BLAS thread.

    The one home of what every optimiser's run shares: the generator of the seed, the clock
    and its deadline, the processes (:func:`process_count`) and the result
    (:func:`search_result`). ``controls.on_evaluation`` is the search's to call.
    """
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    should_stop = deadline(start, controls.time_budget)
    processes = process_count(controls.processes, evaluations)
    with one_blas_thread(), Pool(problem.evaluate_many, processes) as pool:
        run = search(pool, rng, should_stop)
    wall = time.perf_counter() - start
    return search_result(problem, run, seed, wall, pool.processes, optimizer)


def search_result(
    problem: ExcitationProblem,
    run: SearchOutcome,
    seed: int,
    wall: float,
    processes: int,
    optimizer: str,
) -> ExcitationResult:
    """The excitation result of a search run: decoded coefficients, cond and margins."""
    coeffs = problem.decode(run.x)
    plain = problem.settings.criterion == "cond" and not problem.settings.normalize_columns
    cond = run.f if plain else condition_number(problem.observation_matrix(coeffs))
    return ExcitationResult(
        coefficients=coeffs,
        criterion=problem.settings.criterion,
        value=run.f,
        cond=cond,
        history=run.history,
        evaluations=run.evaluations,
        wall_time_s=wall,
        seed=seed,
        margins=margins(coeffs, problem.limits),
        stopped_early=run.stopped_early,
        processes=processes,
        history_evaluations=run.history_evaluations,
        optimizer=optimizer,
    )
