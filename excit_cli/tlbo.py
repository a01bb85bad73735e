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


def tlbo(
    objective: Callable[[FloatArray], float],
    correct: Callable[[FloatArray], FloatArray],
    n_vars: int,
    settings: TLBOSettings,
    rng: np.random.Generator,
    should_stop: Callable[[], bool] | None = None,
    on_evaluation: Callable[[int, float], None] | None = None,
) -> TLBOResult:
    """Minimise ``objective`` over corrected vectors.

    Args:
        objective: f(x) of a corrected vector; inf marks an unusable candidate.
        correct: maps any vector to a feasible one (Algorithm 1).
        n_vars: length of the decision vector.
        settings: population, iterations, init range.
        rng: the only source of randomness.
        should_stop: polled after every evaluation; True ends the run with the best member
            evaluated so far (every member is feasible, so any stop is a valid answer).
        on_evaluation: called with (evaluations so far, best value so far).
    """
    n_pop = settings.population
    count = 0
    best = float("inf")

    def evaluate(x: FloatArray) -> float:
        nonlocal count, best
        value = objective(x)
        count += 1
        best = min(best, value)
        if on_evaluation is not None:
            on_evaluation(count, best)
        return value

    def stop() -> bool:
        return should_stop is not None and should_stop()

    # Step 1: initialisation, every member corrected before evaluation.
    init = rng.uniform(-settings.init_range, settings.init_range, size=(n_pop, n_vars))
    pop = np.empty_like(init)
    fit = np.full(n_pop, np.inf)
    for d in range(n_pop):
        pop[d] = correct(init[d])
        fit[d] = evaluate(pop[d])
        if stop():  # the budget can end even the first class: best so far
            i_best = int(np.argmin(fit[: d + 1]))
            return TLBOResult(
                pop[i_best].copy(), float(fit[i_best]), np.array([fit[i_best]]), count, True
            )
    history = [float(fit.min())]
    stopped = False

    for _ in range(settings.iterations):
        # Step 2: teacher phase (eq. 33-36).
        ties = np.flatnonzero(fit == fit.min())
        teacher = pop[ties[0] if len(ties) == 1 else rng.choice(ties)].copy()
        mean = pop.mean(axis=0)
        r = rng.uniform(size=n_vars)
        t_f = int(rng.integers(1, 3))
        step = r * (teacher - t_f * mean)
        for d in range(n_pop):
            candidate = correct(pop[d] + step)
            value = evaluate(candidate)
            if value < fit[d]:
                pop[d], fit[d] = candidate, value
            if stop():
                stopped = True
                break
        if stopped:
            history.append(float(fit.min()))
            break
        # Step 3: learner phase (eq. 37).
        for d in range(n_pop):
            s = int(rng.integers(n_pop - 1))
            s += s >= d
            r_d = rng.uniform(size=n_vars)
            if fit[d] > fit[s]:
                candidate = pop[d] + r_d * (pop[s] - pop[d])
            else:
                candidate = pop[d] + r_d * (pop[d] - pop[s])
            candidate = correct(candidate)
            value = evaluate(candidate)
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
