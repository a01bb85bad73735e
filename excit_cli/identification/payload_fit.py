"""Payload identification: the payload's 10 parameters from the torques it adds.

Two methods: 'model' (the known body model's torques subtracted) and 'difference' (the same
trajectory logged without the payload, paired by :mod:`excit_cli.identification.alignment`,
subtracted). The difference fit also carries, per moving joint, a viscous and a Coulomb
friction difference (joint friction grows with the load a joint carries; docs/design.md,
"Load-dependent friction") and a torque offset difference (a sensor offset that drifts between
the two runs), and reports eps_r of the difference torques. Its covariance, as every fit's, is
the larger of the textbook one and one robust to a residual correlated in time
(:mod:`excit_cli.identification.uncertainty`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.choices import ESTIMATORS
from excit_cli.dynamics.inertia import inertia_about_com, urdf_from_matrix
from excit_cli.dynamics.payload import PAYLOAD_NAMES, PayloadFrame, PayloadPlan
from excit_cli.dynamics.regressor import DriveModel, coulomb_sign
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import SettingsError, UnknownChoiceError
from excit_cli.identification.estimators import (
    Held,
    body_torques,
    data_limits,
    hold_still,
    relative_error,
)
from excit_cli.identification.least_squares import (
    Fit,
    Regression,
    lstsq,
    make_fit,
    uncertainty_of,
    weighted_regression,
)
from excit_cli.identification.lmi import consistent_least_squares
from excit_cli.identification.payload_checks import (
    check_difference_directions,
    check_mass_sign,
    check_model_mass,
)
from excit_cli.identification.preprocess import ProcessedData

# Refits of the load-torque term, each with the payload torque of the fit before: the first
# fit, blind to the load friction, misplaces the payload (5 % of its mass on a UR5 field log
# with 20 % load friction), and so the column's shape; three refits bring it within noise.
LOAD_STEPS = 3


@dataclass(frozen=True)
class FrictionDifference:
    """Per-joint friction of the loaded run minus that of the unloaded run.

    Attributes:
        joints: the joints (moving ones) the columns belong to.
        viscous, coulomb: (len(joints),) [N m s/rad or N s/m] and [N m or N].
        viscous_std, coulomb_std: their standard deviations (residual-based), same units.
        load, load_std: (len(joints),) the load-torque Coulomb coefficient c_j [N m per N m]
            of :func:`load_columns` and its std (None: not fitted).
    """

    joints: tuple[str, ...]
    viscous: FloatArray
    coulomb: FloatArray
    viscous_std: FloatArray
    coulomb_std: FloatArray
    load: FloatArray | None = None
    load_std: FloatArray | None = None


@dataclass(frozen=True)
class OffsetDifference:
    """Per-joint torque offset of the loaded run minus that of the unloaded run.

    Attributes:
        joints: the joints (moving ones) the columns belong to.
        offset: (len(joints),) [N m or N].
        offset_std: (len(joints),) its std (residual-based), same units.
    """

    joints: tuple[str, ...]
    offset: FloatArray
    offset_std: FloatArray


@dataclass(frozen=True)
class DifferenceTorques:
    """The torques a difference fit fits, and the fit of them, on the paired grid.

    Attributes:
        measured: (K, n) loaded minus unloaded torques of every pair, one after the other
            [N m or N].
        fitted: (K, n) the fitted difference: payload regressor times the payload's parameters
            plus the friction and offset difference columns (NaN for held joints, not fitted).
    """

    measured: FloatArray
    fitted: FloatArray


@dataclass(frozen=True)
class PayloadIdentification:
    """A payload identification in the payload frame.

    Attributes:
        fit: the 10 parameters [M, MX, MY, MZ, XX, XY, YY, XZ, YZ, ZZ] (inertia about the
            frame origin) with covariance.
        frame: where the payload sits.
        rows: joints whose torques were used.
        method: 'model' (body model subtracted) or 'difference' (unloaded log subtracted).
        held: (n,) joints held still during the run.
        held_value: (n,) where they are held [rad or m] (NaN for moving joints; None: the
            data's mean).
        friction: the load-dependent friction columns of a difference fit (None: not fitted).
        offsets: the offset-difference columns of a difference fit (None: not fitted).
        eps_r: eps_r of the difference torques, ||dtau - Y x|| / ||dtau|| (difference only).
        difference: the difference torques and their fit, those ``eps_r`` scores (difference
            only; None otherwise).
    """

    fit: Fit
    frame: PayloadFrame
    rows: NDArray[np.intp]
    method: str
    held: NDArray[np.bool_]
    held_value: FloatArray | None = None
    friction: FrictionDifference | None = None
    eps_r: float | None = None
    offsets: OffsetDifference | None = None
    difference: DifferenceTorques | None = None

    @property
    def mass(self) -> float:
        return float(self.fit.values[0])

    @property
    def com(self) -> FloatArray:
        """Centre of mass in the payload frame [m]."""
        return np.asarray(self.fit.values[1:4] / self.fit.values[0], dtype=np.float64)

    @property
    def inertia_com(self) -> FloatArray:
        """(3, 3) inertia about the centre of mass [kg m^2]."""
        return inertia_about_com(self.fit.values)

    def summary_std(self, covariance: FloatArray | None = None) -> dict[str, FloatArray]:
        """Standard deviations of mass, com and the 6 inertia-about-com entries (linearised).

        Args:
            covariance: (10, 10) of the parameters; default the fit's stated one.
        """
        x = self.fit.values
        jac = np.zeros((10, 10))
        step = 1e-7 * np.maximum(np.abs(x), 1e-6)
        for k in range(10):
            dx = np.zeros(10)
            dx[k] = step[k]
            jac[:, k] = (_summary(x + dx) - _summary(x - dx)) / (2 * step[k])
        cov = jac @ (self.fit.covariance if covariance is None else covariance) @ jac.T
        std = np.sqrt(np.maximum(np.diag(cov), 0.0))
        return {"mass": std[0:1], "com": std[1:4], "inertia": std[4:10]}

    def textbook_std(self) -> dict[str, FloatArray] | None:
        """:meth:`summary_std` of the textbook covariance (independent residuals), without
        the allowance for a residual correlated in time (None: the fit states no uncertainty)."""
        if self.fit.uncertainty is None:
            return None
        return self.summary_std(self.fit.uncertainty.textbook[:10, :10])

    def predict(self, robot: Robot, data: ProcessedData) -> FloatArray:
        """Payload torques (M, n) on processed data, every joint (held ones carry it too)."""
        every = np.arange(robot.n_joints)
        plan = PayloadPlan(robot, every, self.frame)
        data = hold_still(data, self.held, self.held_value)
        return np.asarray(
            (plan(data.q, data.qd, data.qdd) @ self.fit.values).reshape(-1, robot.n_joints),
            dtype=np.float64,
        )


def _summary(x: FloatArray) -> FloatArray:
    ic = inertia_about_com(x)
    return np.concatenate([[x[0]], x[1:4] / x[0], urdf_from_matrix(ic)])


def identify_payload(
    robot: Robot,
    data: list[ProcessedData],
    frame: PayloadFrame,
    body_standard: FloatArray,
    drives: DriveModel,
    unloaded: list[ProcessedData] | None = None,
    estimator: str = "lmi",
    held: Held | None = None,
    load_friction: bool = True,
    offsets: bool = False,
    load_torque: bool = True,
) -> PayloadIdentification:
    """Identify the payload's 10 parameters.

    Args:
        data: processed logs with the payload.
        body_standard: standard parameters of the known body model (URDF + drives, or a body
            identification) subtracted from the torques (ignored with ``unloaded``).
        unloaded: the same trajectories logged without the payload, paired with ``data`` (the
            same grid), one per entry; the payload is then fitted to the torque difference.
        held: joints the trajectory holds still (coefficients or --hold); default: detected.
        load_friction: with ``unloaded``, fit per-joint viscous and Coulomb differences too.
        offsets: with ``unloaded``, fit a per-joint torque offset difference too.
        load_torque: with ``load_friction``, also the Coulomb term that follows the payload's
            load torque, c_j |tau_P,j| sign(qd_j) (:func:`load_columns`), refitted
            :data:`LOAD_STEPS` times, tau_P the payload torque of the fit before.
    """
    if estimator not in ESTIMATORS:
        raise UnknownChoiceError("estimator", estimator, ESTIMATORS)
    if unloaded is None:  # a difference fit pairs rows one for one: it leaves none out
        data = [d.fitted() for d in data]  # the rows the fit uses (ProcessedData.fit_rows)
    limits = data_limits(robot, data, held)
    data = [hold_still(d, limits.fixed, limits.fixed_value) for d in data]
    rows = limits.moving
    plan = PayloadPlan(robot, rows, frame)
    targets, method = _payload_targets(robot, data, rows, body_standard, drives, unloaded)
    designs = [plan(d.q, d.qd, d.qdd) for d in data]
    friction = method == "difference" and load_friction
    offset = method == "difference" and offsets
    designs = [
        np.hstack(
            [a]
            + ([friction_columns(d, rows)] if friction else [])
            + ([offset_columns(d, rows)] if offset else [])
        )
        for a, d in zip(designs, data, strict=True)
    ]
    reg, x_ols = weighted_regression(data, rows, designs, targets, estimator, robot.n_joints)
    names_rows = tuple(robot.joint_names[j] for j in rows)
    # before the solve: LMI would fit a swap (a negated torque) with a mass near 0
    x_w = lstsq(*reg.weighted())
    mass_std = float(np.sqrt(uncertainty_of(reg, x_w).covariance[0, 0]))
    if method == "difference":
        check_mass_sign(x_w[0], mass_std, names_rows)
    else:
        check_model_mass(x_w[0], mass_std, names_rows, robot.total_mass())
    values, solve, standard, solver_run = _solve(reg, x_ols, estimator)
    load = friction and load_torque
    if load:
        at = 10 + 2 * len(rows)  # after the payload and friction columns
        first = designs
        for _ in range(LOAD_STEPS):
            designs = [
                np.hstack([a[:, :at], load_columns(a[:, :10] @ values[:10], d, rows), a[:, at:]])
                for a, d in zip(first, data, strict=True)
            ]
            reg, x_ols = weighted_regression(
                data, rows, designs, targets, estimator, robot.n_joints
            )
            values, solve, standard, solver_run = _solve(reg, x_ols, estimator, (at, len(rows)))
    names = PAYLOAD_NAMES + (friction_names(robot, rows, load) if friction else ())
    names += tuple(f"fo_diff_{robot.joint_names[j]}" for j in rows) if offset else ()
    jacobian = _load_jacobian(reg, values, rows) if load else None
    full = make_fit(names, values, reg, robot.n_joints, estimator, solve, standard, jacobian)
    fit = dataclasses.replace(
        full, names=PAYLOAD_NAMES, values=values[:10], covariance=full.covariance[:10, :10]
    )
    fit = dataclasses.replace(fit, **solver_run)
    result = PayloadIdentification(fit, frame, rows, method, limits.fixed, limits.fixed_value)
    if method == "model":
        return result
    assert unloaded is not None  # method 'difference'
    robust = full.covariance
    r = len(rows)
    at = 10 + ((3 if load else 2) * r if friction else 0)  # where the offset differences start
    std = np.sqrt(np.maximum(np.diag(robust), 0.0))
    difference = _difference_torques(data, unloaded, reg, values, rows)
    payload_torque = np.vstack([(a[:, :10] @ values[:10]).reshape(-1, r) for a in designs])
    check_difference_directions(difference.measured[:, rows], payload_torque, names_rows)
    return dataclasses.replace(
        result,
        friction=_friction(names_rows, values, robust, load) if friction else None,
        eps_r=relative_error(difference.measured, difference.fitted)[0],
        difference=difference,
        offsets=OffsetDifference(names_rows, values[at : at + r], std[at : at + r])
        if offset
        else None,
    )


def _solve(
    reg: Regression, x_ols: FloatArray, estimator: str, nonnegative: tuple[int, int] = (0, 0)
) -> tuple[FloatArray, tuple[str, float], FloatArray | None, dict[str, Any]]:
    """(values, solver (status, time [s]), the 10 consistent parameters (lmi), solver run).

    Args:
        nonnegative: (start, count) of the parameters kept >= 0 by lmi (the load terms).
    """
    if estimator == "lmi":
        start, count = nonnegative
        sdp = consistent_least_squares(*reg.weighted(), [0], list(range(start, start + count)))
        run = {"iterations": sdp.iterations, "attempts": sdp.attempts}
        return sdp.x, (sdp.status, sdp.solve_time_s), sdp.x[:10], run
    values = lstsq(*reg.weighted()) if estimator == "wls" else x_ols
    return values, ("-", 0.0), None, {}


def _load_jacobian(reg: Regression, values: FloatArray, rows: NDArray[np.intp]) -> FloatArray:
    """(rows, n_x) the prediction's derivative by the parameters when the load columns
    c_j |tau_P,j| sign(qd_j) follow the payload torque tau_P = Y x_P they were built from:
    the payload block becomes Y (1 + c_j L / tau_P) row by row (L the row's load column), the
    rest is the design (identification.uncertainty: the estimate is a fixed point).
    """
    r = len(rows)
    at = 10 + 2 * r
    joint = np.tile(np.arange(r), reg.a.shape[0] // r)
    load = reg.a[np.arange(reg.a.shape[0]), at + joint]
    tau = reg.a[:, :10] @ values[:10]
    gain = np.divide(load, tau, out=np.zeros_like(load), where=np.abs(tau) > 0)
    jac = reg.a.copy()
    jac[:, :10] *= (1.0 + values[at + joint] * gain)[:, None]
    return jac


def friction_columns(data: ProcessedData, rows: NDArray[np.intp]) -> FloatArray:
    """(M * r, 2 r) columns of per-joint viscous (qd) and Coulomb (sign qd, with the
    regressor's dead zone) differences.

    Rows are sample-major like the payload regressor's: row s * r + i is joint rows[i] at s.
    """
    r = len(rows)
    qd = data.qd[:, rows]
    out = np.zeros((qd.shape[0], r, 2 * r))
    idx = np.arange(r)
    out[:, idx, idx] = qd
    out[:, idx, r + idx] = coulomb_sign(qd)
    return out.reshape(-1, 2 * r)


def offset_columns(data: ProcessedData, rows: NDArray[np.intp]) -> FloatArray:
    """(M * r, r) columns of per-joint constant torque offsets, sample-major as
    :func:`friction_columns`."""
    r = len(rows)
    out = np.zeros((data.qd.shape[0], r, r))
    out[:, np.arange(r), np.arange(r)] = 1.0
    return out.reshape(-1, r)


def load_columns(
    payload_torque: FloatArray, loaded: ProcessedData, rows: NDArray[np.intp]
) -> FloatArray:
    """(M * r, r) columns of the Coulomb friction that follows the payload's load torque.

    A harmonic drive's Coulomb friction grows with the torque it carries; the friction the
    payload adds is taken as c_j |tau_P,j| sign(qd_j), tau_P,j the payload's torque on joint j
    (the fit before's), c_j >= 0 [N m per N m]. It equals c_j (|tau_U + tau_P| - |tau_U|)
    sign(qd_j), the difference of a friction c_j |tau| that follows the whole torque, where
    the unloaded torque tau_U and the payload's have the same sign, as their gravity torques
    have (docs/design.md, "Load-dependent friction"). Sample-major as :func:`friction_columns`.

    Args:
        payload_torque: (M * r,) the payload torque on the moving joints, sample-major [N m].
    """
    r = len(rows)
    tau_p = payload_torque.reshape(-1, r)
    out = np.zeros((tau_p.shape[0], r, r))
    idx = np.arange(r)
    out[:, idx, idx] = np.abs(tau_p) * coulomb_sign(loaded.qd[:, rows])
    return out.reshape(-1, r)


def friction_names(robot: Robot, rows: NDArray[np.intp], load: bool = False) -> tuple[str, ...]:
    joints = [robot.joint_names[j] for j in rows]
    names = tuple(f"fv_diff_{j}" for j in joints) + tuple(f"fc_diff_{j}" for j in joints)
    return names + (tuple(f"fl_diff_{j}" for j in joints) if load else ())


def _friction(
    joints: tuple[str, ...], values: FloatArray, cov: FloatArray, load: bool
) -> FrictionDifference:
    r = len(joints)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    cut, fl = slice(10 + r, 10 + 2 * r), slice(10 + 2 * r, 10 + 3 * r)
    return FrictionDifference(
        joints,
        values[10 : 10 + r],
        values[cut],
        std[10 : 10 + r],
        std[cut],
        values[fl] if load else None,
        std[fl] if load else None,
    )


def _difference_torques(
    data: list[ProcessedData],
    unloaded: list[ProcessedData],
    reg: Regression,
    values: FloatArray,
    rows: NDArray[np.intp],
) -> DifferenceTorques:
    """Every joint's loaded-minus-unloaded torque and, on the moving joints, the regression's
    fit of it (its rows are sample-major over the pairs, as :func:`_payload_targets` made
    them): eps_r of these is ||y - A x|| / ||y|| (unweighted)."""
    measured = np.vstack([d.tau - e.tau for d, e in zip(data, unloaded, strict=True)])
    fitted = np.full_like(measured, np.nan)
    fitted[:, rows] = (reg.a @ values).reshape(-1, len(rows))
    return DifferenceTorques(measured, fitted)


def _payload_targets(
    robot: Robot,
    data: list[ProcessedData],
    rows: NDArray[np.intp],
    body_standard: FloatArray,
    drives: DriveModel,
    unloaded: list[ProcessedData] | None,
) -> tuple[list[FloatArray], str]:
    """The payload's torques per log (moving joints), and the method: 'difference' or 'model'."""
    if unloaded is None:
        targets = [
            (d.tau - body_torques(robot, d, body_standard, drives))[:, rows].ravel() for d in data
        ]
        return targets, "model"
    if len(unloaded) != len(data):
        raise SettingsError("give one --unloaded-log per loaded log, in the same order")
    targets = []
    for loaded, empty in zip(data, unloaded, strict=True):
        if loaded.tau.shape != empty.tau.shape:
            raise SettingsError(
                f"the unloaded data has {empty.tau.shape[0]} samples and the loaded "
                f"{loaded.tau.shape[0]}: pair the runs first (alignment.pair_runs)"
            )
        targets.append((loaded.tau - empty.tau)[:, rows].ravel())
    return targets, "difference"
