"""Physically consistent least squares: a semidefinite program solved by Clarabel via cvxpy.

Every rigid body's 10 parameters pi = [m, h, I_O] (I_O about the body frame origin) must admit
a mass distribution, which is exactly (Wensing, Kim, Slotine 2017) a positive semi-definite
4 x 4 pseudo-inertia matrix

    J(pi) = [[0.5 tr(I_O) 1 - I_O, h], [h^T, m]].

J >= eps I implies a positive mass, a positive-definite inertia and the triangle inequalities.
The fit is QR-compressed: ||A x - y|| = ||R x - Q^T y|| up to a constant, so the cone has only
as many rows as there are unknowns.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.inertia import matrix_from_pinocchio, pinocchio_rows
from excit_cli.errors import SolverError
from excit_cli.fdcapture import stderr_kept_on_success

PSEUDO_INERTIA_EPS = 1e-6  # [kg m^2] margin of J >= eps I


def pseudo_inertia(pi: FloatArray) -> FloatArray:
    """J(pi), (4, 4), for numeric parameters."""
    m, h = pi[0], pi[1:4]
    inertia = matrix_from_pinocchio(pi[4:10])
    sigma = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    out = np.zeros((4, 4))
    out[:3, :3], out[:3, 3], out[3, :3], out[3, 3] = sigma, h, h, m
    return out


def _pseudo_inertia_expr(pi: Any) -> Any:
    import cvxpy as cp

    m, hx, hy, hz = (pi[k] for k in range(4))
    i = pinocchio_rows([pi[k] for k in range(4, 10)])
    half = 0.5 * (i[0][0] + i[1][1] + i[2][2])
    return cp.bmat(
        [
            [half - i[0][0], -i[0][1], -i[0][2], hx],
            [-i[1][0], half - i[1][1], -i[1][2], hy],
            [-i[2][0], -i[2][1], half - i[2][2], hz],
            [hx, hy, hz, m],
        ]
    )


@dataclass(frozen=True)
class ConsistentFit:
    """Result of the constrained fit.

    Attributes:
        x: (n,) the parameters.
        status: the solver's status string.
        solve_time_s: time of the cvxpy solve [s].
        objective: the objective value at the optimum.
    """

    x: FloatArray
    status: str
    solve_time_s: float
    objective: float


def consistent_least_squares(
    a: FloatArray,
    y: FloatArray,
    bodies: list[int],
    nonnegative: list[int],
    prior: FloatArray | None = None,
    prior_weight: float = 0.0,
    eps: float = PSEUDO_INERTIA_EPS,
) -> ConsistentFit:
    """min ||a x - y||^2 + w ||x - prior||^2 s.t. J(x[b:b+10]) >= eps I, x[k] >= 0.

    Args:
        a: (rows, n) design matrix (already weighted).
        y: (rows,) observations.
        bodies: start index in x of each rigid body's 10 parameters.
        nonnegative: indices constrained to be >= 0 (friction, rotor inertia).
        prior: (n,) values the parameters are pulled towards where the data says nothing.
        prior_weight: w, relative to the mean squared column norm of ``a``.

    Raises:
        SolverError: the solver fails (the message says its status).
    """
    import cvxpy as cp

    q, r = np.linalg.qr(a)
    rho = q.T @ y
    n = a.shape[1]
    x = cp.Variable(n)
    objective = cp.sum_squares(r @ x - rho)
    if prior is not None and prior_weight > 0:
        scale = prior_weight * float(np.mean(np.sum(a**2, axis=0)))
        objective = objective + scale * cp.sum_squares(x - prior)
    constraints = [_pseudo_inertia_expr(x[b : b + 10]) - eps * np.eye(4) >> 0 for b in bodies]
    if nonnegative:
        constraints.append(x[nonnegative] >= 0)
    problem = cp.Problem(cp.Minimize(objective), constraints)
    start = time.perf_counter()
    _solve(problem)
    elapsed = time.perf_counter() - start
    if x.value is None or problem.status not in ("optimal", "optimal_inaccurate"):
        raise SolverError(
            f"the LMI least squares has no solution (solver status: {problem.status}); "
            "check the log or try --estimator ols"
        )
    return ConsistentFit(
        np.asarray(x.value, dtype=float), str(problem.status), elapsed, float(problem.value)
    )


def base_admits_consistent_parameters(
    regroup: FloatArray, base: FloatArray, bodies: list[int], nonnegative: list[int]
) -> bool:
    """Is there any standard x with K x = base, every J(x_i) >= 0 and drives >= 0?

    The check an OLS estimate of base parameters fails when it is not physically consistent.
    """
    import cvxpy as cp

    x = cp.Variable(regroup.shape[1])
    scale = np.maximum(np.abs(base), 1e-9)
    constraints = [_pseudo_inertia_expr(x[b : b + 10]) >> 0 for b in bodies]
    if nonnegative:
        constraints.append(x[nonnegative] >= 0)
    # A small tolerance on the equality: the base values themselves carry round-off.
    constraints.append(cp.abs((regroup @ x - base) / scale) <= 1e-6)
    problem = cp.Problem(cp.Minimize(0), constraints)
    _solve(problem)
    return problem.status in ("optimal", "optimal_inaccurate")


# Longest part of a backend's own message quoted in ours (a Rust panic can run to many lines).
_SHOWN_REASON = 160


def _solve(problem: Any) -> None:
    """Solve with Clarabel; any failure of the backend is re-raised as one SolverError line.

    Besides cvxpy's SolverError, the Rust solver can panic on extreme numbers; pyo3 raises
    that as a PanicException, which derives from BaseException, so everything but the
    interpreter's own exits and MemoryError is caught.
    """
    import cvxpy as cp

    try:
        with warnings.catch_warnings(), stderr_kept_on_success():
            warnings.simplefilter("ignore")  # an inaccurate solve is reported by its status
            problem.solve(solver=cp.CLARABEL)
    except (KeyboardInterrupt, SystemExit, GeneratorExit, MemoryError):
        raise
    except BaseException as exc:  # a Rust panic: see the docstring
        lines = str(exc).strip().splitlines() or [type(exc).__name__]
        reason = lines[0][:_SHOWN_REASON]
        raise SolverError(
            f"the LMI solver (Clarabel) failed ({type(exc).__name__}: {reason}); check the "
            "log's magnitudes or try --estimator ols"
        ) from exc
