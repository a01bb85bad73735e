"""Random search, a baseline: uniform candidates, each made feasible by Algorithm 1, the best kept.

Every candidate is a decision vector uniform in [-init_range, init_range] (as TLBO's first
class), corrected by Algorithm 1 and scored like any other optimiser's; the answer is the best
one evaluated (the first of equal ones). It learns nothing from what it has seen, so what TLBO
and CMA-ES find beyond it at the same budget is what their search adds. ``--evaluations N``
(default 315) is spent exactly; ``--population`` candidates (default 15) are drawn and
evaluated together, one history entry each batch. The draws are one stream of the seed's
generator, so the answer does not depend on the batch or on the processes; a time budget is
polled after every batch (after every candidate on one process, as TLBO's).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.errors import SettingsError
from excit_cli.excitation.bookkeeping import BatchEvaluator, SearchOutcome, SearchRun, Stop
from excit_cli.excitation.optimizer import (
    DEFAULT_EVALUATIONS,
    DEFAULT_INIT_RANGE,
    PAPER_POPULATION,
    Optimizer,
    RunControls,
    SearchOptions,
    SearchSummary,
    solve_with,
)
from excit_cli.excitation.parallel import Pool
from excit_cli.excitation.problem import ExcitationProblem, ExcitationResult

RANDOM = "random"


@dataclass(frozen=True)
class RandomSettings:
    """Random search's settings.

    Attributes:
        evaluations: the budget: candidates evaluated, exactly.
        population: candidates drawn and evaluated together (a batch).
        init_range: candidates are uniform in [-init_range, init_range].
    """

    evaluations: int = DEFAULT_EVALUATIONS
    population: int = PAPER_POPULATION
    init_range: float = DEFAULT_INIT_RANGE

    def __post_init__(self) -> None:
        if self.evaluations < 1:
            raise SettingsError(f"--evaluations must be at least 1, got {self.evaluations}")
        if self.population < 1:
            raise SettingsError(f"the population must be at least 1, got {self.population}")
        if not (np.isfinite(self.init_range) and self.init_range > 0):
            raise SettingsError(f"the init range must be positive, got {self.init_range}")

    @property
    def batch_size(self) -> int:
        """A batch: candidates evaluated together."""
        return self.population

    def budget_cause(self) -> str:
        """The option that set the budget, with its value."""
        return f"--evaluations {self.evaluations}"

    def describe(self) -> str:
        """One line naming random search and its settings."""
        return f"random search, batches of {self.population}, {self.evaluations} evaluations"


def random_search(
    evaluate: BatchEvaluator,
    n_vars: int,
    settings: RandomSettings,
    rng: np.random.Generator,
    should_stop: Stop = None,
    on_evaluation: Callable[[int, float], None] | None = None,
    one_at_a_time: bool = False,
) -> SearchOutcome:
    """The best of ``settings.evaluations`` uniform candidates, each corrected by ``evaluate``.

    Args:
        evaluate: raw decision vectors in, (corrected vector, value) out, in order.
        n_vars: length of the decision vector.
        rng: the only source of randomness.
        should_stop: polled after every batch (every candidate with ``one_at_a_time``).
        on_evaluation: called with (evaluations so far, best value so far).
    """
    run = SearchRun(evaluate, should_stop, on_evaluation, settings.evaluations)
    first: FloatArray | None = None  # the answer should every value be inf
    r = settings.init_range
    while not run.ended():
        size = min(settings.population, settings.evaluations - run.count)
        raws = list(rng.uniform(-r, r, size=(size, n_vars)))
        for group in [[raw] for raw in raws] if one_at_a_time else [raws]:
            results = run(group)
            first = results[0][0] if first is None else first
            if run.stop():
                break
        run.record()
    assert first is not None  # the budget is at least one evaluation
    return run.outcome(first if run.best_x is None else run.best_x, run.best)


class _Random:
    """``--optimizer random``: the baseline."""

    name = RANDOM
    label = "random search"
    settings_type = RandomSettings

    def settings(self, options: SearchOptions) -> RandomSettings:
        """The budget from ``--evaluations`` (default 315), the batch from ``--population``.

        Raises:
            SettingsError: --iterations (TLBO's) or sigma0 (CMA-ES's); a bad number.
        """
        if options.iterations is not None:
            raise SettingsError(
                "--iterations is TLBO's; give random search its budget with --evaluations"
            )
        if options.sigma0 is not None:
            raise SettingsError("sigma0 is CMA-ES's; random search has none")
        budget = DEFAULT_EVALUATIONS if options.evaluations is None else options.evaluations
        population = PAPER_POPULATION if options.population is None else options.population
        return RandomSettings(budget, population, options.init_range)

    def run(
        self,
        problem: ExcitationProblem,
        settings: RandomSettings,
        seed: int,
        controls: RunControls,
    ) -> ExcitationResult:
        """Random search on the run's pool, Algorithm 1 on every candidate."""

        def search(pool: Pool, rng: np.random.Generator, should_stop: Stop) -> SearchOutcome:
            one_at_a_time = pool.processes == 1 and controls.time_budget is not None
            args = (pool, problem.n_vars, settings, rng, should_stop, controls.on_evaluation)
            return random_search(*args, one_at_a_time)

        return solve_with(problem, search, settings.evaluations, seed, controls, RANDOM)

    def summary(self, settings: RandomSettings, problem: ExcitationProblem) -> SearchSummary:
        """Its settings, the budget and what it drew."""
        return SearchSummary(
            RANDOM,
            asdict(settings),
            settings.evaluations,
            f"the whole decision vector ({problem.n_vars} values), uniform",
        )


OPTIMIZER: Optimizer[RandomSettings] = _Random()
