"""Teaching-learning-based optimisation (Sec. IV, steps 1-4) with a correction step.

Every candidate is passed through ``correct`` (Algorithm 1 for excitation) before it is
evaluated, and the population stores the corrected vector, as the paper's "still following
the notation X_d" says. In each teacher phase one r (eq. 34) and one teaching factor T_F in
{1, 2} are drawn for the whole class; in the learner phase each member draws its own partner
and r_d (eq. 37). Acceptance is greedy (eq. 36). :func:`solve` runs it on an excitation
problem; :data:`OPTIMIZER` is ``--optimizer tlbo``, the default.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.errors import SettingsError
from excit_cli.excitation.bookkeeping import BatchEvaluator, SearchOutcome, SearchRun, Stop
from excit_cli.excitation.optimizer import (
    PAPER_ITERATIONS,
    PAPER_POPULATION,
    Optimizer,
    RunControls,
    SearchOptions,
    SearchSummary,
    solve_with,
)
from excit_cli.excitation.parallel import Pool
from excit_cli.excitation.problem import ExcitationProblem, ExcitationResult

TLBO = "tlbo"


@dataclass(frozen=True)
class TLBOSettings:
    """TLBO settings; the defaults are the paper's multistep run (Sec. V-A-2).

    Attributes:
        population: N_pop, at least 2.
        iterations: N_iter, at least 0 (0 returns the best initial member).
        init_range: initial decision variables are uniform in [-init_range, init_range].
        budget: evaluations the run may make (``--evaluations``), None for the full
            N_pop (1 + 2 N_iter); the run ends at exactly this many, in the middle of a phase
            if need be (see :meth:`for_budget`).
    """

    population: int = PAPER_POPULATION
    iterations: int = PAPER_ITERATIONS
    init_range: float = 3.0
    budget: int | None = None

    def __post_init__(self) -> None:
        if self.population < 2:
            raise SettingsError(f"the population must be at least 2, got {self.population}")
        if self.iterations < 0:
            raise SettingsError(f"the iterations must be 0 or more, got {self.iterations}")
        if not (np.isfinite(self.init_range) and self.init_range > 0):
            raise SettingsError(f"the init range must be positive, got {self.init_range}")
        if self.budget is not None and self.budget < self.population:
            raise SettingsError(
                f"--evaluations {self.budget} must be at least the TLBO population "
                f"{self.population} (the first class)"
            )

    @classmethod
    def for_budget(cls, evaluations: int, population: int, init_range: float) -> TLBOSettings:
        """The iterations of an evaluation budget: enough to spend it, the last one cut.

        N_iter = ceil((N - N_pop) / (2 N_pop)); when N - N_pop is not a multiple of 2 N_pop
        the last iteration stops after exactly N evaluations: its teacher phase, or its
        learner phase, reaches only the first members (the others keep their place).
        """
        if evaluations < population:
            raise SettingsError(
                f"--evaluations {evaluations} must be at least the TLBO population "
                f"{population} (the first class)"
            )
        iterations = -(-(evaluations - population) // (2 * population))
        return cls(population, iterations, init_range, evaluations)

    @property
    def evaluations(self) -> int:
        """Evaluations of a full run: N_pop (1 + 2 N_iter), one class and two phases each,
        or the budget if that is smaller."""
        full = self.population * (1 + 2 * self.iterations)
        return full if self.budget is None else min(full, self.budget)

    @property
    def batch_size(self) -> int:
        """N_pop: a class is evaluated together."""
        return self.population

    def budget_cause(self) -> str:
        """The options that set the budget, with their values."""
        if self.budget is not None:
            return f"--evaluations {self.evaluations}"
        return f"--population {self.population} and --iterations {self.iterations}"

    def describe(self) -> str:
        """One line naming TLBO and its settings."""
        return (
            f"TLBO N_pop {self.population} N_iter {self.iterations}, {self.evaluations} evaluations"
        )


def tlbo(
    objective: Callable[[FloatArray], float],
    correct: Callable[[FloatArray], FloatArray],
    n_vars: int,
    settings: TLBOSettings,
    rng: np.random.Generator,
    should_stop: Stop = None,
    on_evaluation: Callable[[int, float], None] | None = None,
    batch: BatchEvaluator | None = None,
) -> SearchOutcome:
    """Minimise ``objective`` over corrected vectors.

    Args:
        objective: f(x) of a corrected vector; inf marks an unusable candidate.
        correct: maps any vector to a feasible one (Algorithm 1).
        n_vars: length of the decision vector.
        settings: population, iterations, init range.
        rng: the only source of randomness.
        should_stop: polled after every evaluation (after every batch with ``batch``); True
            ends the run with the best member evaluated so far (every member is feasible, so
            any stop is a valid answer).
        on_evaluation: called with (evaluations so far, best value so far).
        batch: evaluates several candidates at once (e.g. on two processes), exactly as
            ``objective(correct(x))`` would. Only candidates that do not depend on each
            other's outcome are batched (a whole class in the initialisation and teacher
            phase; runs of learners whose partner is not an earlier member of the run), so the
            result is the same with or without it.
    """
    # Without a batch evaluator every group is one member: the stop is polled after each.
    size = settings.population if batch is not None else 1
    run = SearchRun(
        _one_evaluator(objective, correct, batch), should_stop, on_evaluation, settings.evaluations
    )
    pop, fit, done = _initialise(run, n_vars, settings, rng, size)
    # Acceptance is greedy, so the best value seen is the best member's: the history is the
    # class's best.
    run.record()
    if done is not None:  # the budget can end even the first class: best so far
        return _answer(pop[:done], fit[:done], run)
    for _ in range(settings.iterations):
        # A stop in the teacher phase ends the iteration there; so does a spent budget.
        if not _teacher_phase(run, pop, fit, rng, size):
            _learner_phase(run, pop, fit, rng, size)
        run.record()
        if run.ended():
            break
    return _answer(pop, fit, run)


def _answer(pop: FloatArray, fit: FloatArray, run: SearchRun) -> SearchOutcome:
    """Step 4: the best member is the answer (the first of equal ones)."""
    i_best = int(np.argmin(fit))
    return run.outcome(pop[i_best], fit[i_best])


def _one_evaluator(
    objective: Callable[[FloatArray], float],
    correct: Callable[[FloatArray], FloatArray],
    batch: BatchEvaluator | None,
) -> BatchEvaluator:
    """The batch evaluator of a run: ``batch`` for several candidates, else one at a time."""

    def evaluate(raws: list[FloatArray]) -> list[tuple[FloatArray, float]]:
        if batch is None or len(raws) == 1:
            return [(x, objective(x)) for x in map(correct, raws)]
        return batch(raws)

    return evaluate


def _groups(n_pop: int, size: int) -> list[list[int]]:
    """Consecutive members, ``size`` at a time."""
    return [list(range(d, min(d + size, n_pop))) for d in range(0, n_pop, size)]


def _initialise(
    run: SearchRun, n_vars: int, settings: TLBOSettings, rng: np.random.Generator, size: int
) -> tuple[FloatArray, FloatArray, int | None]:
    """Step 1: a random class, every member corrected before evaluation.

    Returns:
        (population (n_pop, n_vars), objective values (n_pop,), members evaluated when the
        run was stopped, None when it was not).
    """
    n_pop = settings.population
    init = rng.uniform(-settings.init_range, settings.init_range, size=(n_pop, n_vars))
    pop = np.empty_like(init)
    fit = np.full(n_pop, np.inf)
    for group in _groups(n_pop, size):
        for d, (x, value) in zip(group, run([init[d] for d in group]), strict=True):
            pop[d], fit[d] = x, value
        if run.stop() and run.timed_out:  # a spent budget (N = N_pop) ends here too
            return pop, fit, group[-1] + 1
    return pop, fit, None


def _accept(
    pop: FloatArray, fit: FloatArray, group: list[int], results: list[tuple[FloatArray, float]]
) -> None:
    """Greedy acceptance (eq. 36): a member takes its candidate only if it is better."""
    # A batch cut by the budget has fewer results: the members past it keep their place.
    for d, (candidate, value) in zip(group, results, strict=False):
        if value < fit[d]:
            pop[d], fit[d] = candidate, value


def _teacher_phase(
    run: SearchRun, pop: FloatArray, fit: FloatArray, rng: np.random.Generator, size: int
) -> bool:
    """Step 2 (eq. 33-36): one step for the class, members independent; True if stopped."""
    n_pop, n_vars = pop.shape
    ties = np.flatnonzero(fit == fit.min())
    teacher = pop[ties[0] if len(ties) == 1 else rng.choice(ties)].copy()
    mean = pop.mean(axis=0)
    r = rng.uniform(size=n_vars)
    t_f = int(rng.integers(1, 3))
    step = r * (teacher - t_f * mean)
    for group in _groups(n_pop, size):
        _accept(pop, fit, group, run([pop[d] + step for d in group]))
        if run.stop():
            return True
    return False


def _learner_phase(
    run: SearchRun, pop: FloatArray, fit: FloatArray, rng: np.random.Generator, size: int
) -> bool:
    """Step 3 (eq. 37): each learner moves toward a better partner; True if stopped.

    The draws are made in the order of the members, as one by one; a learner waits for its
    partner's update only if the partner comes first.
    """
    n_pop, n_vars = pop.shape
    partners, weights = [], []
    for d in range(n_pop):
        s = int(rng.integers(n_pop - 1))
        partners.append(s + (s >= d))
        weights.append(rng.uniform(size=n_vars))
    for group in _learner_groups(partners, size):
        raws = []
        for d in group:
            s, r_d = partners[d], weights[d]
            if fit[d] > fit[s]:
                raws.append(pop[d] + r_d * (pop[s] - pop[d]))
            else:
                raws.append(pop[d] + r_d * (pop[d] - pop[s]))
        _accept(pop, fit, group, run(raws))
        if run.stop():
            return True
    return False


def _learner_groups(partners: list[int], size: int) -> list[list[int]]:
    """Consecutive learners, at most ``size`` each, none partnered with an earlier one."""
    groups: list[list[int]] = []
    for d, s in enumerate(partners):
        if groups and len(groups[-1]) < size and s not in groups[-1]:
            groups[-1].append(d)
        else:
            groups.append([d])
    return groups


class _TLBO:
    """``--optimizer tlbo``: the paper's, the default."""

    name = TLBO
    label = "TLBO"
    settings_type = TLBOSettings

    def settings(self, options: SearchOptions) -> TLBOSettings:
        """N_pop and N_iter, or N_pop and a budget that sizes N_iter (``for_budget``).

        Raises:
            SettingsError: sigma0 (CMA-ES's); --iterations with --evaluations; a bad number.
        """
        if options.sigma0 is not None:
            raise SettingsError("sigma0 is CMA-ES's; TLBO has none")
        population = PAPER_POPULATION if options.population is None else options.population
        if options.evaluations is None:
            iterations = PAPER_ITERATIONS if options.iterations is None else options.iterations
            return TLBOSettings(population, iterations, options.init_range)
        if options.iterations is not None:
            raise SettingsError(
                "give --iterations or --evaluations, not both (TLBO sizes its iterations to "
                "--evaluations)"
            )
        return TLBOSettings.for_budget(options.evaluations, population, options.init_range)

    def run(
        self,
        problem: ExcitationProblem,
        settings: TLBOSettings,
        seed: int,
        controls: RunControls,
    ) -> ExcitationResult:
        """TLBO with Algorithm 1 on a problem; a time budget is polled after each batch."""

        def search(pool: Pool, rng: np.random.Generator, should_stop: Stop) -> SearchOutcome:
            # One process batches too (Algorithm 1 in one pass per batch), except under a time
            # budget, which is then polled after every single evaluation.
            batch = pool if pool.processes > 1 or controls.time_budget is None else None
            args = (problem.objective, problem.correct, problem.n_vars, settings, rng)
            return tlbo(*args, should_stop, controls.on_evaluation, batch)

        return solve_with(problem, search, settings.evaluations, seed, controls, TLBO)

    def summary(self, settings: TLBOSettings, problem: ExcitationProblem) -> SearchSummary:
        """Its settings by field name, ``budget`` the run's (also when N_iter gave it)."""
        fields = {k: v for k, v in asdict(settings).items() if k != "budget"}
        return SearchSummary(TLBO, fields, settings.evaluations)


OPTIMIZER: Optimizer[TLBOSettings] = _TLBO()


def solve(
    problem: ExcitationProblem,
    settings: TLBOSettings,
    seed: int,
    time_budget: float | None = None,
    on_evaluation: Callable[[int, float], None] | None = None,
    processes: int | None = None,
) -> ExcitationResult:
    """Run TLBO with Algorithm 1 on a problem.

    Args:
        time_budget: stop after this many seconds [s] with the best member so far (every
            member is feasible, so any stop is a valid answer); None runs every iteration.
        on_evaluation: told (evaluations so far, best value so far).
        processes: processes evaluating candidates, this one included; None uses two where
            this process may run on two cores (its CPU affinity) and the run has at least
            bookkeeping.PARALLEL_MIN_EVALUATIONS evaluations. Without a time budget the result
            is the same for any number (tlbo batches only candidates that do not depend on
            each other); a budget is polled after each batch.
    """

    return OPTIMIZER.run(
        problem, settings, seed, RunControls(time_budget, processes, on_evaluation)
    )
