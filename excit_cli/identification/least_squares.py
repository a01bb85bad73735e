"""The stacked weighted least-squares regression of an identification, and its Fit.

Rows of every log and moving joint are stacked; each joint's rows are weighted by 1 / sigma_j,
its torque error level: the period-to-period spread of averaged periodic logs, else (single
runs) the OLS residual per joint (Gautier's weighting).
The covariance an estimate states is the larger of the textbook one (the weighted residual's
variance times (A_w^T A_w)^+) and a sandwich that covers a residual correlated in time
(:mod:`excit_cli.identification.uncertainty`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.excitation.criteria import condition_number
from excit_cli.identification.preprocess import ProcessedData
from excit_cli.identification.uncertainty import Uncertainty, residual_covariance


@dataclass(frozen=True)
class Regression:
    """A stacked linear regression y = A x + e.

    Attributes:
        a: (rows, n_x) design matrix.
        y: (rows,) observations [N m or N].
        row_joint: (rows,) joint of each row.
        weights: (rows,) 1 / sigma of each row (ones for OLS).
        segments: rows of each log, in order (() : one log); rows are sample-major, one per
            moving joint and sample.
    """

    a: FloatArray
    y: FloatArray
    row_joint: NDArray[np.intp]
    weights: FloatArray
    segments: tuple[int, ...] = ()

    @property
    def per_sample(self) -> int:
        """Rows per sample (the moving joints)."""
        return len(np.unique(self.row_joint))

    def weighted(self) -> tuple[FloatArray, FloatArray]:
        """(A_w, y_w): the rows scaled by their weights."""
        return self.a * self.weights[:, None], self.y * self.weights


@dataclass(frozen=True)
class Fit:
    """Estimated parameters with their uncertainty.

    Attributes:
        names: (n,) parameter names.
        values: (n,) estimates.
        covariance: (n, n) covariance of the estimates: the larger of the textbook one and
            the residual-correlation-robust one (``uncertainty`` says how they compare).
        residual_rms: (n_joints,) RMS torque residual per joint [N m or N] (NaN: no rows).
        estimator: 'ols', 'wls' or 'lmi'.
        solver_status: the SDP solver's status ('-' for ols/wls).
        solve_time_s: time of the SDP solve [s] (0 for ols/wls).
        standard: (n_std,) physically consistent standard parameters (lmi only).
        cond: cond of the (unweighted) regressor the fit used, i.e. the data's H_b.
        iterations: the SDP solver's iterations (lmi; 0 otherwise).
        attempts: the SDP solves tried, in order (lmi; see identification.lmi.ATTEMPTS).
        uncertainty: how ``covariance`` was found (None: a fit built elsewhere).
    """

    names: tuple[str, ...]
    values: FloatArray
    covariance: FloatArray
    residual_rms: FloatArray
    estimator: str
    solver_status: str
    solve_time_s: float
    standard: FloatArray | None
    cond: float
    iterations: int = 0
    attempts: tuple[dict[str, Any], ...] = ()
    uncertainty: Uncertainty | None = None

    @property
    def rel_std_percent(self) -> FloatArray:
        """100 sigma_i / |x_i| [%] (inf where the estimate is 0)."""
        sigma = np.sqrt(np.maximum(np.diag(self.covariance), 0.0))
        with np.errstate(divide="ignore"):
            return np.asarray(100.0 * sigma / np.abs(self.values), dtype=np.float64)


# Floors of the per-joint noise variance the weights come from. Relative: no joint weighs more
# than 1e4 times the noisiest one (variance ratio 1e-8), so a wrist whose torques are tiny does
# not take over the fit. Absolute: (1e-6 N m)^2, far below any drive's torque resolution (a
# 16-bit reading of a 1 N m range is 3e-5 N m), so a noise-free log is weighted uniformly
# instead of by round-off (variances ~1e-28, weights ~1e14).
WEIGHT_RELATIVE_FLOOR = 1e-8
WEIGHT_ABSOLUTE_FLOOR = 1e-12  # [(N m)^2 or N^2]


def floored_variance(var: FloatArray) -> FloatArray:
    """Per-joint noise variances raised to the floors above [(N m)^2 or N^2]."""
    floor = max(WEIGHT_RELATIVE_FLOOR * float(np.max(var)), WEIGHT_ABSOLUTE_FLOOR)
    return np.asarray(np.maximum(var, floor), dtype=np.float64)


def _weights(data: list[ProcessedData], rows: NDArray[np.intp], estimator: str) -> FloatArray:
    """Per-joint 1 / sigma of the processed torques, floored (before the OLS fallback)."""
    if estimator == "ols":
        return np.ones(len(rows))
    if any(d.method == "non-periodic" for d in data):
        # A single run's noise_var is what the low-pass took out (above the cutoff), not the
        # error of the rows it keeps: a log whose torques were filtered upstream has almost
        # none and the weights would follow the upstream filter (1e-4 N m against a 0.2 N m
        # residual on a real arm, 27x apart between joints). The OLS residual is the rows' own.
        return np.full(len(rows), np.nan)
    var = np.array([d.noise_var[rows] / max(d.periods, 1) for d in data]).mean(axis=0)
    if not np.all(np.isfinite(var)) or not np.all(var >= 0):
        return np.full(len(rows), np.nan)  # decided from the OLS residual
    return np.asarray(1.0 / np.sqrt(floored_variance(var)), dtype=np.float64)


def _stack(
    plan_rows: NDArray[np.intp],
    designs: list[FloatArray],
    targets: list[FloatArray],
    weights: FloatArray,
) -> Regression:
    a = np.vstack(designs)
    y = np.concatenate(targets)
    row_joint = np.tile(plan_rows, len(y) // len(plan_rows))
    w = np.tile(weights, len(y) // len(plan_rows))
    return Regression(a, y, row_joint, w, tuple(len(t) for t in targets))


def lstsq(a: FloatArray, y: FloatArray) -> FloatArray:
    return np.asarray(np.linalg.lstsq(a, y, rcond=None)[0], dtype=np.float64)


def _residual_rms(reg: Regression, x: FloatArray, n_joints: int) -> FloatArray:
    r = reg.y - reg.a @ x
    out = np.full(n_joints, np.nan)
    for j in np.unique(reg.row_joint):
        out[j] = float(np.sqrt(np.mean(r[reg.row_joint == j] ** 2)))
    return out


def uncertainty_of(
    reg: Regression, values: FloatArray, jacobian: FloatArray | None = None
) -> Uncertainty:
    """The stated covariance of ``values`` on ``reg`` (identification.uncertainty).

    Args:
        jacobian: (rows, n) the unweighted derivative of the prediction by the parameters,
            where columns of ``reg.a`` depend on the estimate (default: ``reg.a``).
    """
    a_w, y_w = reg.weighted()
    j_w = None if jacobian is None else jacobian * reg.weights[:, None]
    return residual_covariance(a_w, y_w - a_w @ values, reg.per_sample, reg.segments, j_w)


def _resolve_weights(reg: Regression, x_ols: FloatArray, n_joints: int) -> Regression:
    if np.all(np.isfinite(reg.weights)):
        return reg
    rms = _residual_rms(reg, x_ols, n_joints)
    seen = np.isfinite(rms)
    rms[seen] = np.sqrt(floored_variance(rms[seen] ** 2))
    sigma = rms[reg.row_joint]
    good = np.isfinite(sigma) & (sigma > 0)
    w = np.where(good, 1.0 / np.where(good, sigma, 1.0), 1.0)
    return dataclasses.replace(reg, weights=w)


def weighted_regression(
    data: list[ProcessedData],
    rows: NDArray[np.intp],
    designs: list[FloatArray],
    targets: list[FloatArray],
    estimator: str,
    n_joints: int,
) -> tuple[Regression, FloatArray]:
    """The stacked regression of the moving joints ``rows``, weighted, and its OLS estimate.

    Args:
        designs, targets: per log, the (M * len(rows), n_x) regressor and the torques it fits.
        estimator: 'ols' (unit weights) or a weighted one ('wls', 'lmi').
    """
    reg = _stack(rows, designs, targets, _weights(data, rows, estimator))
    x_ols = lstsq(reg.a, reg.y)
    reg = _resolve_weights(reg, x_ols, n_joints) if estimator != "ols" else reg
    return reg, x_ols


def make_fit(
    names: tuple[str, ...],
    values: FloatArray,
    reg: Regression,
    n_joints: int,
    estimator: str,
    solve: tuple[str, float] = ("-", 0.0),
    standard: FloatArray | None = None,
    jacobian: FloatArray | None = None,
) -> Fit:
    """The Fit of ``values`` on a regression: covariance, residual per joint, cond.

    Args:
        solve: the SDP solver's (status, solve time [s]); ("-", 0) for ols/wls.
        jacobian: see :func:`uncertainty_of`.
    """
    uncertainty = uncertainty_of(reg, values, jacobian)
    return Fit(
        names,
        values,
        uncertainty.covariance,
        _residual_rms(reg, values, n_joints),
        estimator,
        solve[0],
        solve[1],
        standard,
        condition_number(reg.a),
        uncertainty=uncertainty,
    )
