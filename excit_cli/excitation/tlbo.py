"""Teaching-learning-based optimisation (Sec. IV, steps 1-4) with a correction step.

Every candidate is passed through ``correct`` (Algorithm 1 for excitation) before it is
evaluated, and the population stores the corrected vector, as the paper's "still following
the notation X_d" says. In each teacher phase one r (eq. 34) and one teaching factor T_F in
{1, 2} are drawn for the whole class; in the learner phase each member draws its own partner
and r_d (eq. 37). Acceptance is greedy (eq. 36).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from excit_cli.errors import SettingsError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TLBOSettings:
    """TLBO settings; the defaults are the paper's multistep run (Sec. V-A-2).

    Attributes:
        population: N_pop, at least 2.
        iterations: N_iter, at least 0 (0 returns the best initial member).
        init_range: initial decision variables are uniform in [-init_range, init_range].
    """

    population: int = 15
    iterations: int = 10
    init_range: float = 3.0

    def __post_init__(self) -> None:
        if self.population < 2:
            raise SettingsError(f"the population must be at least 2, got {self.population}")
        if self.iterations < 0:
            raise SettingsError(f"the iterations must be 0 or more, got {self.iterations}")
        if not (np.isfinite(self.init_range) and self.init_range > 0):
            raise SettingsError(f"the init range must be positive, got {self.init_range}")


@dataclass(frozen=True)
class TLBOResult:
    """Outcome of a TLBO run.

    Attributes:
        x: (n_vars,) best corrected decision vector.
        f: its objective value.
        history: (completed_iterations + 1,) best value after initialisation and after
            each iteration.
        evaluations: objective evaluations made.
        stopped_early: True if ``should_stop`` ended the run before N_iter.
    """

    x: FloatArray
    f: float
    history: FloatArray
    evaluations: int
    stopped_early: bool


# A batch evaluator: raw candidates in, (corrected vector, objective value) out, in order.
BatchEvaluator = Callable[[list[FloatArray]], list[tuple[FloatArray, float]]]


def tlbo(
    objective: Callable[[FloatArray], float],
    correct: Callable[[FloatArray], FloatArray],
    n_vars: int,
    settings: TLBOSettings,
    rng: np.random.Generator,
    should_stop: Callable[[], bool] | None = None,
    on_evaluation: Callable[[int, float], None] | None = None,
    batch: BatchEvaluator | None = None,
) -> TLBOResult:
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
    n_pop = settings.population
    count = 0
    best = float("inf")

    def evaluate(raws: list[FloatArray]) -> list[tuple[FloatArray, float]]:
        nonlocal count, best
        if batch is None or len(raws) == 1:
            results = []
            for raw in raws:
                x = correct(raw)
                results.append((x, objective(x)))
        else:
            results = batch(raws)
        for _, value in results:
            count += 1
            best = min(best, value)
            if on_evaluation is not None:
                on_evaluation(count, best)
        return results

    def stop() -> bool:
        return should_stop is not None and should_stop()

    # Without a batch evaluator every group is one member: the stop is polled after each.
    size = n_pop if batch is not None else 1
    members = [list(range(d, min(d + size, n_pop))) for d in range(0, n_pop, size)]

    # Step 1: initialisation, every member corrected before evaluation.
    init = rng.uniform(-settings.init_range, settings.init_range, size=(n_pop, n_vars))
    pop = np.empty_like(init)
    fit = np.full(n_pop, np.inf)
    done = 0
    for group in members:
        for d, (x, value) in zip(group, evaluate([init[d] for d in group]), strict=True):
            pop[d], fit[d] = x, value
        done = group[-1] + 1
        if stop():  # the budget can end even the first class: best so far
            i_best = int(np.argmin(fit[:done]))
            return TLBOResult(
                pop[i_best].copy(), float(fit[i_best]), np.array([fit[i_best]]), count, True
            )
    history = [float(fit.min())]
    stopped = False

    for _ in range(settings.iterations):
        # Step 2: teacher phase (eq. 33-36): one step for the class, members independent.
        ties = np.flatnonzero(fit == fit.min())
        teacher = pop[ties[0] if len(ties) == 1 else rng.choice(ties)].copy()
        mean = pop.mean(axis=0)
        r = rng.uniform(size=n_vars)
        t_f = int(rng.integers(1, 3))
        step = r * (teacher - t_f * mean)
        for group in members:
            results = evaluate([pop[d] + step for d in group])
            for d, (candidate, value) in zip(group, results, strict=True):
                if value < fit[d]:
                    pop[d], fit[d] = candidate, value
            if stop():
                stopped = True
                break
        if stopped:
            history.append(float(fit.min()))
            break
        # Step 3: learner phase (eq. 37). The draws are made in the order of the members, as
        # one by one; a learner waits for its partner's update only if the partner comes first.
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
            for d, (candidate, value) in zip(group, evaluate(raws), strict=True):
                if value < fit[d]:
                    pop[d], fit[d] = candidate, value
            if stop():
                stopped = True
                break
        history.append(float(fit.min()))
        if stopped:
            break
    # Step 4: the best member is the answer.
    i_best = int(np.argmin(fit))
    return TLBOResult(pop[i_best].copy(), float(fit[i_best]), np.array(history), count, stopped)


def _learner_groups(partners: list[int], size: int) -> list[list[int]]:
    """Consecutive learners, at most ``size`` each, none partnered with an earlier one."""
    groups: list[list[int]] = []
    for d, s in enumerate(partners):
        if groups and len(groups[-1]) < size and s not in groups[-1]:
            groups[-1].append(d)
        else:
            groups.append([d])
    return groups
