"""The paper's baselines (Sec. II): general-purpose constrained solvers on Problems 1-3.

- Problem 1: Fourier series (eq. 1) with q0 as a variable, objective cond(H_b), equality
  constraints qd(0) = qdd(0) = 0, inequality constraints for the bounds.
- Problem 2: the Fourier-polynomial hybrid (eq. 4-7), objective cond(H_b), bounds only.
- Problem 3: Problem 1 with the Hadamard objective J_2 (eq. 10, log form); its results are
  re-scored with cond(H_b).

Each is solved by scipy's SLSQP (the SQP baseline, methods A1, B1, C1) and trust-constr (the
interior-point baseline, A2, B2, C2). Bound constraints are evaluated on the sample grid
t_j = j dt, in SI units, each >= 0: for SLSQP one per moving joint, bound and sample
(q_max - q(t_j), q(t_j) - q_min, qd_max - |qd(t_j)|, qdd_max - |qdd(t_j)|), as fmincon's
nonlinear constraint function is usually written; for trust-constr, whose interior point
method is too slow with thousands of constraints, the four extrema per joint (q_max - max q,
min q - q_min, qd_max - max |qd|, qdd_max - max |qdd|) (see PER_SAMPLE). scipy has no evaluation
cap, so the objective is wrapped and counted (finite-difference calls included) and the solver
is stopped at the first iteration boundary after the budget is spent, as fmincon's
MaxFunctionEvaluations does. Success is judged afterwards by the same two judges for every
method (:mod:`~excit_cli.benchmarks.comparison.judge`): in continuous time, and at the samples
within fmincon's default ConstraintTolerance (the constraints above, as the solver sees them).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.excitation.criteria import condition_number, hadamard
from excit_cli.excitation.problem import ExcitationProblem
from excit_cli.trajectory.fourier import FourierCoefficients

METHODS = {
    "A1": ("problem1", "SLSQP"),
    "A2": ("problem1", "trust-constr"),
    "B1": ("problem2", "SLSQP"),
    "B2": ("problem2", "trust-constr"),
    "C1": ("problem3", "SLSQP"),
    "C2": ("problem3", "trust-constr"),
}

# How each solver is given the bound constraints (see _bound_constraints). SLSQP gets one per
# sample: on the extrema it wanders (multistep A1 seed 0 ends 419 rad/s^2 over a bound; per
# sample it ends within 2e-8 of every bound). trust-constr keeps the extrema: with one per
# sample (18000 on co605 multistep) one run took over 3 min of CPU instead of about 20 s.
PER_SAMPLE = {"SLSQP": True, "trust-constr": False}


@dataclass(frozen=True)
class HybridTrajectory:
    """Fourier-polynomial hybrid (eq. 4-7) of every joint over one period t in (0, T_f].

    Attributes:
        a, b: (n, L) Fourier coefficients [rad/s or m/s].
        offset: (n,) constant position of joints that do not take part (fixed) [rad or m].
        period: T_f [s].
        moving: (n,) True for joints with a hybrid trajectory.
    """

    a: FloatArray
    b: FloatArray
    offset: FloatArray
    period: float
    moving: NDArray[np.bool_]

    def _poly(self) -> FloatArray:
        """(n, 6) coefficients c_0..c_5 of eq. 7 (c_0 = 0)."""
        w, t_f = 2 * np.pi / self.period, self.period
        i = np.arange(1, self.a.shape[1] + 1)
        sa = self.a.sum(axis=1)
        sb = (i * self.b).sum(axis=1)
        c = np.zeros((self.a.shape[0], 6))
        c[:, 1] = -sa
        c[:, 2] = -0.5 * w * sb
        c[:, 3] = (10 * sa + w * t_f * sb) / t_f**2
        c[:, 4] = -(30 * sa + w * t_f * sb) / (2 * t_f**3)
        c[:, 5] = 6 * sa / t_f**4
        return c

    def derivatives(self, t: FloatArray, order: int) -> list[FloatArray]:
        """[q, qd, ...] up to ``order``, each (n, len(t)); t in (0, T_f] (the first cycle)."""
        fourier = FourierCoefficients(
            self.a,
            self.b,
            self.offset,
            np.zeros(len(self.offset)),
            np.zeros(len(self.offset)),
            self.period,
        )
        trig = fourier.signals(order)
        c = self._poly()
        out = []
        for k in range(order + 1):
            poly = np.zeros((len(self.offset), len(t)))
            for p in range(k, 6):
                factor = np.prod(np.arange(p - k + 1, p + 1)) if k else 1.0
                poly += factor * c[:, p : p + 1] * t[None, :] ** (p - k)
            out.append(trig[k](t) + np.where(self.moving[:, None], poly, 0.0))
        return out


@dataclass(frozen=True)
class BaselineRun:
    """One baseline optimisation.

    Attributes:
        method: 'A1' .. 'C2'.
        x: the final decision vector.
        evaluations: objective calls made (finite differences included).
        wall_time_s: optimisation time [s].
        trajectory: FourierCoefficients (Problems 1, 3) or HybridTrajectory (Problem 2).
        cond: cond(H_b) of the result (re-scored for Problem 3).
    """

    method: str
    x: FloatArray
    evaluations: int
    wall_time_s: float
    trajectory: FourierCoefficients | HybridTrajectory
    cond: float


def _decode_fourier(problem: ExcitationProblem, x: FloatArray) -> FourierCoefficients:
    """Problem 1/3 variables per moving joint [a_1..a_L, b_1..b_L, q0] (eq. 1, no offsets)."""
    n_h = problem.settings.harmonics
    parts = x.reshape(problem.n_moving, 2 * n_h + 1)
    n = problem.robot.n_joints
    idx = problem.limits.moving
    a, b = np.zeros((n, n_h)), np.zeros((n, n_h))
    q0 = np.where(problem.limits.fixed, problem.limits.fixed_value, 0.0)
    a[idx], b[idx], q0[idx] = parts[:, :n_h], parts[:, n_h : 2 * n_h], parts[:, -1]
    return FourierCoefficients(a, b, q0, np.zeros(n), np.zeros(n), problem.settings.period)


def _decode_hybrid(problem: ExcitationProblem, x: FloatArray) -> HybridTrajectory:
    """Problem 2 variables per moving joint [a_1..a_L, b_1..b_L] (eq. 4-7)."""
    n_h = problem.settings.harmonics
    parts = x.reshape(problem.n_moving, 2 * n_h)
    n = problem.robot.n_joints
    idx = problem.limits.moving
    a, b = np.zeros((n, n_h)), np.zeros((n, n_h))
    a[idx], b[idx] = parts[:, :n_h], parts[:, n_h:]
    offset = np.where(problem.limits.fixed, problem.limits.fixed_value, 0.0)
    return HybridTrajectory(a, b, offset, problem.settings.period, ~problem.limits.fixed)


def _states(
    trajectory: FourierCoefficients | HybridTrajectory, times: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    if isinstance(trajectory, FourierCoefficients):
        return trajectory.evaluate(times)
    q, qd, qdd = trajectory.derivatives(times, 2)
    return q, qd, qdd


def _bound_constraints(
    problem: ExcitationProblem, states: tuple[FloatArray, ...], per_sample: bool = False
) -> FloatArray:
    """Sample-grid bound constraints of the moving joints [SI units], each >= 0 when met.

    ``per_sample``: one constraint per joint, bound and sample (q_max - q(t_j), q(t_j) - q_min,
    qd_max - |qd(t_j)|, qdd_max - |qdd(t_j)|), smooth where the bound is active; else the four
    extrema per joint over the samples (max q, -min q, max |qd|, max |qdd|), whose gradient
    jumps whenever the worst sample moves.
    """
    q, qd, qdd = (s[problem.limits.moving] for s in states)
    lim = problem.limits
    idx = lim.moving
    if per_sample:
        return np.concatenate(
            [
                (lim.q_max[idx, None] - q).ravel(),
                (q - lim.q_min[idx, None]).ravel(),
                (lim.qd_max[idx, None] - np.abs(qd)).ravel(),
                (lim.qdd_max[idx, None] - np.abs(qdd)).ravel(),
            ]
        )
    return np.concatenate(
        [
            lim.q_max[idx] - q.max(axis=1),
            q.min(axis=1) - lim.q_min[idx],
            lim.qd_max[idx] - np.abs(qd).max(axis=1),
            lim.qdd_max[idx] - np.abs(qdd).max(axis=1),
        ]
    )


def run_baseline(
    problem: ExcitationProblem,
    method: str,
    seed: int,
    max_evaluations: int | None = None,
    time_budget: float | None = None,
    init_range: float = 3.0,
) -> BaselineRun:
    """Solve one baseline problem from a seeded start in [-init_range, init_range].

    Stops at the first iteration boundary after ``max_evaluations`` objective calls or
    ``time_budget`` seconds (whichever is given; both may be).
    """
    from scipy.optimize import minimize

    formulation, solver = METHODS[method]
    decode, n_vars = _decoder(problem, formulation)
    criterion = hadamard if formulation == "problem3" else condition_number
    objective = _CountedObjective(problem, decode, criterion, max_evaluations, time_budget)

    def callback(*args: object, **kwargs: object) -> None:
        # scipy stops at this iteration boundary and returns its current iterate.
        if objective.spent():
            raise StopIteration

    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-init_range, init_range, n_vars)
    constraints = _constraints(problem, decode, solver, formulation == "problem2")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = minimize(
            objective,
            x0,
            method=solver,
            constraints=constraints,
            callback=callback,
            options={"maxiter": 100000},
        )
    wall = time.perf_counter() - objective.start
    x = np.asarray(result.x, dtype=float)
    trajectory = decode(x)
    cond = condition_number(problem.plan(*(s.T for s in _states(trajectory, problem.times))))
    return BaselineRun(method, x, objective.count, wall, trajectory, cond)


Decoder = Callable[[FloatArray], FourierCoefficients | HybridTrajectory]


def _decoder(problem: ExcitationProblem, formulation: str) -> tuple[Decoder, int]:
    """The decoder of a formulation's variables and their number."""
    if formulation == "problem2":
        n_vars = 2 * problem.settings.harmonics * problem.n_moving
        return lambda x: _decode_hybrid(problem, x), n_vars
    n_vars = (2 * problem.settings.harmonics + 1) * problem.n_moving
    return lambda x: _decode_fourier(problem, x), n_vars


class _CountedObjective:
    """A baseline's objective, counting its calls (finite differences included) from ``start``."""

    def __init__(
        self,
        problem: ExcitationProblem,
        decode: Decoder,
        criterion: Callable[[FloatArray], float],
        max_evaluations: int | None,
        time_budget: float | None,
    ) -> None:
        self.problem, self.decode, self.criterion = problem, decode, criterion
        self.max_evaluations, self.time_budget = max_evaluations, time_budget
        self.count = 0
        self.start = time.perf_counter()

    def __call__(self, x: FloatArray) -> float:
        self.count += 1
        traj = self.decode(x)
        value = self.criterion(self.problem.plan(*(s.T for s in _states(traj, self.problem.times))))
        # Solvers cannot use inf; a large finite value keeps them going.
        return value if np.isfinite(value) else 1e12

    def spent(self) -> bool:
        """True once the evaluation or time budget is used up."""
        over_count = self.max_evaluations is not None and self.count >= self.max_evaluations
        elapsed = time.perf_counter() - self.start
        over_time = self.time_budget is not None and elapsed >= self.time_budget
        return over_count or over_time


def _constraints(
    problem: ExcitationProblem, decode: Decoder, solver: str, hybrid: bool
) -> list[object]:
    """Sample-grid bounds (>= 0) and, for Problems 1 and 3, qd(0) = qdd(0) = 0, for ``solver``."""
    from scipy.optimize import NonlinearConstraint

    # SLSQP: every sample its own constraint; trust-constr: the extrema (see PER_SAMPLE).
    per_sample = PER_SAMPLE[solver]

    def bounds(x: FloatArray) -> FloatArray:
        return _bound_constraints(problem, _states(decode(x), problem.times), per_sample)

    def initial(x: FloatArray) -> FloatArray:
        traj = decode(x)
        assert isinstance(traj, FourierCoefficients)
        _, qd, qdd = traj.evaluate(np.array([0.0]))
        idx = problem.limits.moving
        return np.concatenate([qd[idx, 0], qdd[idx, 0]])

    constraints: list[object]
    if solver == "SLSQP":
        constraints = [{"type": "ineq", "fun": bounds}]
        if not hybrid:
            constraints.append({"type": "eq", "fun": initial})
    else:
        big = np.inf
        constraints = [NonlinearConstraint(bounds, 0.0, big)]
        if not hybrid:
            constraints.append(NonlinearConstraint(initial, 0.0, 0.0))
    return constraints
