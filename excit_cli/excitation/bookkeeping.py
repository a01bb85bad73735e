"""The bookkeeping of a search run, one for every optimiser: what it may spend and what it found.

Every candidate of any optimiser goes through one :class:`SearchRun`: it cuts a batch to the
budget, counts the evaluations, keeps the best value (with its raw and corrected vector),
reports progress, polls the time budget and records the history; :meth:`SearchRun.outcome`
assembles the run's :class:`SearchOutcome`. :func:`deadline` is a run's time budget and
:func:`process_count` its processes (``optimizer.solve_with`` runs every optimiser with them).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.budgets import MAX_PROCESSES
from excit_cli.errors import SettingsError
from excit_cli.excitation.parallel import Work, available_cores

# A batch evaluator: raw candidates in, (corrected vector, objective value) out, in order
# (a run's Pool is one).
BatchEvaluator = Work
# The stop of a run, polled: True ends it; None never stops.
Stop = Callable[[], bool] | None

# Below this many evaluations a run is over before a second process pays for its start.
PARALLEL_MIN_EVALUATIONS = 100


@dataclass(frozen=True)
class SearchOutcome:
    """Outcome of a search run (of any optimiser).

    Attributes:
        x: (n_vars,) best corrected decision vector.
        f: its objective value.
        history: (entries,) best value at each step of the optimiser: after TLBO's
            initialisation and each iteration, each CMA-ES generation, each random batch.
        evaluations: objective evaluations made.
        stopped_early: True if ``should_stop`` ended the run before its budget.
        history_evaluations: (len(history),) evaluations made at each ``history`` entry.
    """

    x: FloatArray
    f: float
    history: FloatArray
    evaluations: int
    stopped_early: bool
    history_evaluations: NDArray[np.intp]


@dataclass
class SearchRun:
    """Counts the evaluations of a run, keeps the best, reports them and polls the stop.

    Attributes:
        evaluate: the run's one batch evaluator.
        should_stop: polled by :meth:`stop`; None never stops.
        on_evaluation: called with (evaluations so far, best value so far).
        limit: evaluations the run may make; a batch past it is cut to the first candidates.
        count: evaluations made.
        best: best value seen (the first of equal ones).
        best_raw, best_x: the raw candidate of ``best`` and its corrected vector; None until
            a value below inf is seen.
        timed_out: ``should_stop`` said stop.
        history, history_evaluations: ``best`` and ``count`` at each :meth:`record`.
    """

    evaluate: BatchEvaluator
    should_stop: Stop
    on_evaluation: Callable[[int, float], None] | None
    limit: int
    count: int = 0
    best: float = float("inf")
    best_raw: FloatArray | None = None
    best_x: FloatArray | None = None
    timed_out: bool = False
    history: list[float] = field(default_factory=list)
    history_evaluations: list[int] = field(default_factory=list)

    def __call__(self, raws: list[FloatArray]) -> list[tuple[FloatArray, float]]:
        """Evaluate the candidates the budget leaves room for; their results in order."""
        results = self.evaluate(raws[: self.limit - self.count])
        for raw, (x, value) in zip(raws, results, strict=False):
            self.count += 1
            if value < self.best:
                self.best, self.best_raw, self.best_x = value, raw, x
            if self.on_evaluation is not None:
                self.on_evaluation(self.count, self.best)
        return results

    def stop(self) -> bool:
        """True once the budget is spent or ``should_stop`` says stop (polled once a batch)."""
        if not self.timed_out and self.count < self.limit and self.should_stop is not None:
            self.timed_out = self.should_stop()
        return self.ended()

    def ended(self) -> bool:
        """The budget is spent or ``should_stop`` said stop (without polling it again)."""
        return self.timed_out or self.count >= self.limit

    def record(self) -> None:
        """A history entry: the best value so far and the evaluations made."""
        self.history.append(self.best)
        self.history_evaluations.append(self.count)

    def outcome(self, x: FloatArray, f: float) -> SearchOutcome:
        """The run's outcome with its answer ``x`` (copied) of value ``f``."""
        return SearchOutcome(
            x.copy(),
            float(f),
            np.array(self.history),
            self.count,
            self.timed_out,
            np.array(self.history_evaluations),
        )


def deadline(start: float, time_budget: float | None) -> Stop:
    """The stop of a run ``time_budget`` seconds [s] after ``start``; None without a budget."""
    if time_budget is not None and not time_budget > 0:
        raise SettingsError(
            f"the time budget must be a positive number of seconds, got {time_budget}"
        )
    if time_budget is None:
        return None
    deadline = start + time_budget
    return lambda: time.perf_counter() >= deadline


def process_count(processes: int | None, evaluations: int) -> int:
    """The processes of a run: two for a long run where two cores are free, unless given."""
    if processes is None:
        long_run = evaluations >= PARALLEL_MIN_EVALUATIONS
        processes = min(2, available_cores()) if long_run else 1
    if processes < 1:
        raise SettingsError(f"the number of processes must be at least 1, got {processes}")
    if processes > MAX_PROCESSES:
        raise SettingsError(f"{processes} processes is above the limit of {MAX_PROCESSES}")
    return processes
