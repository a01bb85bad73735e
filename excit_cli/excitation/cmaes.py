"""CMA-ES (the ``cma`` package) over the feasible map: Algorithm 1 makes every point feasible.

Algorithm 1 overwrites q0, qd0 and qdd0 of every joint (eq. 15, 17, 27-30) and only scales
its a and b, so CMA-ES searches the active coefficients alone, the 2L values a_1..a_L,
b_1..b_L of every moving joint; the passive ones enter Algorithm 1 as zeros. The search starts
at a point uniform in [-init_range, init_range] and its candidates of a generation are
evaluated as one batch (on the run's processes: the same results for any number). The budget
is honoured exactly: the last generation is cut to the evaluations left (and not told to
CMA-ES, which needs whole generations). CMA-ES's own stopping tests are switched off; should
one still end a run early (a degenerate covariance), it restarts from the best point so far.
:data:`OPTIMIZER` is ``--optimizer cma-es``.
"""

from __future__ import annotations

import contextlib
import io
import math
import sys
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.errors import SettingsError
from excit_cli.excitation.bookkeeping import BatchEvaluator, SearchOutcome, SearchRun, Stop
from excit_cli.excitation.optimizer import (
    DEFAULT_EVALUATIONS,
    Optimizer,
    RunControls,
    SearchOptions,
    SearchSummary,
    solve_with,
)
from excit_cli.excitation.parallel import Pool
from excit_cli.excitation.problem import ExcitationProblem, ExcitationResult

CMA_ES = "cma-es"

# sigma0 as a fraction of the init range (1.5 at the default range 3): measured, see
# docs/design.md "CMA-ES". Algorithm 1 normalises each joint's (a, b), so only the ratio of
# the step to the start point matters, not the units.
SIGMA0_FRACTION = 0.5
# Evaluations per unit of population: lambda = budget / this, from 4 up to cma's default
# 4 + 3 ln(n) (docs/design.md "CMA-ES": small populations win at small budgets).
EVALUATIONS_PER_INDIVIDUAL = 50
MIN_POPULATION = 4


@dataclass(frozen=True)
class CMAESSettings:
    """CMA-ES settings of a run.

    Attributes:
        evaluations: the budget: objective evaluations the run makes, exactly.
        population: lambda, candidates per generation; None chooses it from the budget
            (:meth:`population_for`).
        sigma0: initial step size [units of the decision variables]; None is
            SIGMA0_FRACTION * init_range.
        init_range: the start point is uniform in [-init_range, init_range].
    """

    evaluations: int = DEFAULT_EVALUATIONS
    population: int | None = None
    sigma0: float | None = None
    init_range: float = 3.0

    def __post_init__(self) -> None:
        if self.evaluations < 1:
            raise SettingsError(f"--evaluations must be at least 1, got {self.evaluations}")
        if self.population is not None and self.population < 2:
            raise SettingsError(f"the CMA-ES population must be at least 2, got {self.population}")
        if not (np.isfinite(self.init_range) and self.init_range > 0):
            raise SettingsError(f"the init range must be positive, got {self.init_range}")
        if self.sigma0 is not None and not (np.isfinite(self.sigma0) and self.sigma0 > 0):
            raise SettingsError(f"sigma0 must be positive, got {self.sigma0}")

    def population_for(self, n_dims: int) -> int:
        """lambda: as given, else budget / 50 between 4 and cma's default 4 + 3 ln(n)."""
        if self.population is not None:
            return self.population
        default = 4 + int(3 * math.log(n_dims))
        return max(MIN_POPULATION, min(default, self.evaluations // EVALUATIONS_PER_INDIVIDUAL))

    @property
    def step(self) -> float:
        """sigma0 [units of the decision variables]."""
        return SIGMA0_FRACTION * self.init_range if self.sigma0 is None else self.sigma0

    @property
    def batch_size(self) -> int:
        """lambda as given, or 0 when it comes from the budget (then at most cma's default
        4 + 3 ln n, a few tens)."""
        return self.population or 0

    def budget_cause(self) -> str:
        """The option that set the budget, with its value."""
        return f"--evaluations {self.evaluations}"

    def describe(self) -> str:
        """One line naming CMA-ES and its settings."""
        population = "from the budget" if self.population is None else str(self.population)
        return (
            f"CMA-ES population {population} sigma0 {self.step:g}, {self.evaluations} evaluations"
        )


def active_indices(n_moving: int, harmonics: int) -> np.ndarray:
    """Positions of a_1..a_L, b_1..b_L of every moving joint in the full decision vector."""
    width = 2 * harmonics + 3
    return (np.arange(n_moving)[:, None] * width + np.arange(2 * harmonics)).ravel()


def cma_seed(rng: np.random.Generator) -> int:
    """cma's seed option, drawn from the run's generator (1..2^32 - 1: cma reads 0 as 'time')."""
    return int(rng.integers(1, 2**32))


# cma's package imports matplotlib.pyplot (its plots) and scipy.stats (kendalltau, for its
# surrogate models, with a fallback of its own): neither is used here, and together they are
# most of cma's import time (docs/design.md "CMA-ES"). Not yet imported, they are hidden from
# it; cma guards both imports (ImportError), and they import normally afterwards.
_UNUSED_BY_CMA = ("matplotlib", "scipy.stats")


def import_cma() -> Any:
    """The ``cma`` package, imported without the modules it needs only for plots and models."""
    if "cma" in sys.modules:
        return sys.modules["cma"]
    hidden = [name for name in _UNUSED_BY_CMA if name not in sys.modules]
    sys.modules.update(dict.fromkeys(hidden))  # type: ignore[arg-type]  # None: ImportError
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import cma
    finally:
        for name in hidden:
            sys.modules.pop(name, None)
    return cma


class _Strategy:
    """cma's evolution strategy, each of its calls quiet and on a numpy stream of its own.

    cma seeds and draws from numpy's global generator: around each call it holds cma's
    stream, and the caller's state is put back after, so cma's draws are those of one
    uninterrupted run and nothing else sees or moves them; cma's prints and warnings there
    are dropped (nothing reaches ``--json``).
    """

    def __init__(self, settings: CMAESSettings, population: int) -> None:
        self.settings, self.population = settings, population
        self._stream: Any = None  # numpy's global state between cma's calls
        self._es: Any = None

    @contextlib.contextmanager
    def _quiet(self) -> Iterator[None]:
        outer = np.random.get_state()
        try:
            if self._stream is not None:
                np.random.set_state(self._stream)
            with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
                warnings.simplefilter("ignore")
                yield
        finally:
            self._stream = np.random.get_state()
            np.random.set_state(outer)

    def start(self, x0: FloatArray, seed: int) -> None:
        """A new strategy at ``x0`` whose draws come from ``seed`` (cma's stopping tests off)."""
        options = {
            "seed": seed,
            "popsize": self.population,
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
            "tolx": 0,
            "tolfun": 0,
            "tolfunhist": 0,
            "tolfunrel": 0,
            "tolstagnation": 10**9,
            "tolflatfitness": 10**9,
            "maxiter": 10**9,
        }
        cma = import_cma()
        with self._quiet():
            self._es = cma.CMAEvolutionStrategy(list(x0), self.settings.step, options)

    def stopped(self) -> bool:
        """cma's own stopping tests say stop (a degenerate covariance)."""
        with self._quiet():
            return bool(self._es.stop())

    def ask(self) -> list[FloatArray]:
        """A generation of lambda candidates."""
        with self._quiet():
            return list(self._es.ask())

    def tell(self, zs: list[FloatArray], values: list[float]) -> None:
        """The values of a whole generation."""
        with self._quiet():
            self._es.tell(zs, values)


def cmaes(
    evaluate: BatchEvaluator,
    n_vars: int,
    active: np.ndarray,
    settings: CMAESSettings,
    rng: np.random.Generator,
    should_stop: Stop = None,
    on_evaluation: Callable[[int, float], None] | None = None,
) -> SearchOutcome:
    """Minimise over the active coefficients; every candidate is corrected by ``evaluate``.

    Args:
        evaluate: raw full decision vectors in, (corrected vector, value) out, in order.
        n_vars: length of the full decision vector.
        active: indices of the searched coefficients in it (:func:`active_indices`).
        settings: budget, population, sigma0, init range.
        rng: the only source of randomness (the start point and cma's seed).
        should_stop: polled after every generation; True ends the run with the best so far.
        on_evaluation: called with (evaluations so far, best value so far).

    Returns:
        The best corrected vector, its value, the best value after each generation with the
        evaluations made by then, and whether ``should_stop`` ended the run.
    """
    x0 = rng.uniform(-settings.init_range, settings.init_range, size=active.size)
    seed = cma_seed(rng)
    population = settings.population_for(active.size)
    run = SearchRun(evaluate, should_stop, on_evaluation, settings.evaluations)
    es = _Strategy(settings, population)
    es.start(x0, seed)
    while not run.ended():
        if es.stopped():
            seed += 1  # a restart: a new stream, from the best point so far
            es.start(x0 if run.best_raw is None else run.best_raw[active], seed)
        zs = es.ask()[: settings.evaluations - run.count]
        results = run([_full(z, n_vars, active) for z in zs])
        if len(zs) == population:
            es.tell(zs, [value if math.isfinite(value) else 1e300 for _, value in results])
        run.record()
        run.stop()
    return run.outcome(np.zeros(n_vars) if run.best_x is None else run.best_x, run.best)


def _full(z: FloatArray, n_vars: int, active: np.ndarray) -> FloatArray:
    """The full decision vector of active coefficients ``z``; the passive ones 0."""
    x = np.zeros(n_vars)
    x[active] = z
    return x


class _CMAES:
    """``--optimizer cma-es``."""

    name = CMA_ES
    label = "CMA-ES"
    settings_type = CMAESSettings

    def settings(self, options: SearchOptions) -> CMAESSettings:
        """lambda from ``--population`` (default: from the budget), the budget from
        ``--evaluations`` (default 315, TLBO's at the paper's 15 x 10).

        Raises:
            SettingsError: --iterations (TLBO's); a bad number.
        """
        if options.iterations is not None:
            raise SettingsError("--iterations is TLBO's; give CMA-ES its budget with --evaluations")
        budget = DEFAULT_EVALUATIONS if options.evaluations is None else options.evaluations
        return CMAESSettings(budget, options.population, options.sigma0, options.init_range)

    def run(
        self,
        problem: ExcitationProblem,
        settings: CMAESSettings,
        seed: int,
        controls: RunControls,
    ) -> ExcitationResult:
        """CMA-ES with Algorithm 1 on a problem; a time budget is polled after each generation."""
        import_cma()  # before the clock starts, as the problem is built before it
        active = active_indices(problem.n_moving, problem.settings.harmonics)

        def search(pool: Pool, rng: np.random.Generator, should_stop: Stop) -> SearchOutcome:
            args = (pool, problem.n_vars, active, settings, rng, should_stop)
            return cmaes(*args, controls.on_evaluation)

        return solve_with(problem, search, settings.evaluations, seed, controls, CMA_ES)

    def summary(self, settings: CMAESSettings, problem: ExcitationProblem) -> SearchSummary:
        """lambda as the run chose it, sigma0, the start range, the budget and what it searched."""
        n_dims = 2 * problem.settings.harmonics * problem.n_moving
        return SearchSummary(
            CMA_ES,
            {
                "population": settings.population_for(n_dims),
                "sigma0": settings.step,
                "init_range": settings.init_range,
            },
            settings.evaluations,
            f"a_1..a_L, b_1..b_L of each moving joint ({n_dims} values)",
        )


OPTIMIZER: Optimizer[CMAESSettings] = _CMAES()


def solve_cmaes(
    problem: ExcitationProblem,
    settings: CMAESSettings,
    seed: int,
    time_budget: float | None = None,
    on_evaluation: Callable[[int, float], None] | None = None,
    processes: int | None = None,
) -> ExcitationResult:
    """Run CMA-ES with Algorithm 1 on a problem (the counterpart of ``tlbo.solve``).

    Args:
        time_budget: stop after this many seconds [s], polled after every generation, with
            the best trajectory so far; None spends the whole budget.
        on_evaluation: told (evaluations so far, best value so far).
        processes: as for ``tlbo.solve``: None uses two for a run of 100 evaluations or
            more where two cores are free. Without a time budget the result is the same for
            any number (a generation is one batch, each result independent of the others).
    """
    return OPTIMIZER.run(
        problem, settings, seed, RunControls(time_budget, processes, on_evaluation)
    )
