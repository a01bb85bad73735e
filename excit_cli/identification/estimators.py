"""Identification: logged joint data -> dynamic parameters (docs/design.md, "Identification").

Body model: torques are linear in the base parameters, tau = W_b(q, qd, qdd) x_b (the same
H_b as excitation, rows of the moving joints). Estimators:

- ``ols``: ordinary least squares on the base parameters;
- ``wls``: rows weighted by 1 / sigma_j, each joint's noise level (from the period-to-period
  spread of a periodic log, else from the OLS residual);
- ``lmi`` (default): weighted least squares over the *standard* parameters x (x_b = K x),
  every link's pseudo-inertia positive definite, friction and rotor inertia >= 0 (a Coulomb
  asymmetry within its mean, |fd| <= fc; torque offsets free), and a light prior towards the
  URDF (and drives file) so directions the data cannot see stay plausible.

Payload model: the payload's 10 parameters from the torques left after subtracting the known
body model (or the same trajectory logged without the payload).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.choices import ESTIMATORS
from excit_cli.domain.limits import JointLimits
from excit_cli.dynamics.base_params import BaseParameters, select_base_parameters
from excit_cli.dynamics.drives import DriveValues
from excit_cli.dynamics.observation import ObservationPlan
from excit_cli.dynamics.regressor import (
    DriveModel,
    body_regressor,
    standard_parameters,
)
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import SettingsError, UnknownChoiceError
from excit_cli.identification.least_squares import (
    Fit,
    lstsq,
    make_fit,
    weighted_regression,
)
from excit_cli.identification.lmi import (
    base_admits_consistent_parameters,
    consistent_least_squares,
    pseudo_inertia,
)
from excit_cli.identification.load_friction import LoadFriction, load_friction_of
from excit_cli.identification.motion import moving_joints
from excit_cli.identification.preprocess import ProcessedData

# The prior's weight relative to the data's weakest seen direction (identification.lmi.prior_scale)
PRIOR_WEIGHT = 1e-3
# [rad or m] how far a held joint's logged position may be from its declared hold value
# (--hold-tolerance): a servo holds a joint within ~1e-4 rad, an encoder reads it to ~1e-5; a
# joint further off is at another pose than the one the fit puts it at (hold_still), which
# turns the gravity torques the payload is fitted to by that angle.
HOLD_TOLERANCE = 0.01


def hold_still(
    data: ProcessedData, held: NDArray[np.bool_], value: FloatArray | None = None
) -> ProcessedData:
    """The data with held joints exactly still: q at ``value`` (default its mean), qd = qdd = 0.

    Position noise on a held joint would otherwise feed noise velocities into the regressor
    and flip the sign of its Coulomb friction; and a held value off the declared one by noise
    would make a link rigidly attached to its parent look separately identifiable.
    """
    q, qd, qdd = data.q.copy(), data.qd.copy(), data.qdd.copy()
    at = q[:, held].mean(axis=0) if value is None else np.asarray(value)[held]
    q[:, held] = at
    qd[:, held] = 0.0
    qdd[:, held] = 0.0
    return dataclasses.replace(data, q=q, qd=qd, qdd=qdd)


@dataclass(frozen=True)
class Held:
    """Joints held still during the run, as the coefficients file or ``--hold`` declares them.

    Attributes:
        joints: (n,) True for a held joint.
        value: (n,) where each held joint is held [rad or m] (NaN for the moving ones).
    """

    joints: NDArray[np.bool_]
    value: FloatArray

    @classmethod
    def at(cls, values: FloatArray) -> Held:
        """Held joints from (n,) values, NaN for a joint that moves."""
        values = np.asarray(values, dtype=float)
        return cls(np.isfinite(values), values)


def held_joints(data: list[ProcessedData], held: Held | None) -> NDArray[np.bool_]:
    """Joints held still: as declared, else those that barely move in the data.

    (A servo holding a joint jitters by ~1e-5 rad; an excitation moves it by ~1 rad.)
    """
    if held is not None:
        return np.asarray(held.joints, dtype=bool)
    q = np.vstack([d.q for d in data])
    return ~moving_joints(q)


def data_limits(robot: Robot, data: list[ProcessedData], held: Held | None = None) -> JointLimits:
    """Bounds seen in the data; held joints are fixed at their declared value, else their mean.

    The fixed values are those ``excit optimize`` used when declared (coefficients or
    ``--hold``), so the base set is the one it chose.
    """
    q = np.vstack([d.q for d in data])
    qd = np.vstack([d.qd for d in data])
    qdd = np.vstack([d.qdd for d in data])
    lo, hi = q.min(axis=0), q.max(axis=0)
    fixed = held_joints(data, held)
    if fixed.all():
        raise SettingsError("no joint moves in the log(s): nothing can be identified")
    at = q.mean(axis=0) if held is None else np.where(fixed, held.value, q.mean(axis=0))
    value = np.where(fixed, at, np.nan)
    return JointLimits(
        joint_names=robot.joint_names,
        fixed=fixed,
        fixed_value=value,
        q_min=np.where(fixed, value, lo),
        q_max=np.where(fixed, value, hi),
        qd_max=np.where(fixed, 0.0, np.abs(qd).max(axis=0)),
        qdd_max=np.where(fixed, 0.0, np.abs(qdd).max(axis=0)),
        units="rad",
        prismatic=robot.is_prismatic(),
    )


def _held_map(limits: JointLimits) -> dict[int, float]:
    """The held joints and their values, as :class:`ObservationPlan` folds them in."""
    return {int(k): float(limits.fixed_value[k]) for k in np.flatnonzero(limits.fixed)}


@dataclass(frozen=True)
class BodyIdentification:
    """A body-model identification.

    Attributes:
        fit: base-parameter estimate (names with Khalil's 'R' for regrouped parameters).
        base: the base-parameter set used.
        limits: the task seen in the data (joints that never moved are fixed).
        drives: drive columns of the model.
        consistent: every link's pseudo-inertia is positive definite (lmi), or the OLS/WLS
            base parameters admit a physically consistent standard set.
        link_min_eig: (n,) smallest eigenvalue of each link's pseudo-inertia [kg m^2] (lmi).
        load: the load-dependent friction columns (``--friction-load``): the fit's values end
            with their coefficients (names 'fl<j>'), after the base set's; None without.
    """

    fit: Fit
    base: BaseParameters
    limits: JointLimits
    drives: DriveModel
    consistent: bool
    link_min_eig: FloatArray | None
    load: LoadFriction | None = None

    def predict(self, robot: Robot, data: ProcessedData) -> FloatArray:
        """Predicted torques (M, n) on processed data (NaN for joints that never moved)."""
        rows = self.limits.moving
        held = _held_map(self.limits)
        plan = ObservationPlan.build(robot, rows, self.base.columns, self.drives, held)
        data = hold_still(data, self.limits.fixed, self.limits.fixed_value)
        pred = np.full(data.tau.shape, np.nan)
        design = plan(data.q, data.qd, data.qdd)
        if self.load is not None:
            design = np.hstack([design, self.load.columns(design, data.qd)])
        pred[:, rows] = (design @ self.fit.values).reshape(-1, len(rows))
        return pred


def identify_body(
    robot: Robot,
    data: list[ProcessedData],
    estimator: str = "lmi",
    prior_drives: DriveValues | None = None,
    drives: DriveModel | None = None,
    held: Held | None = None,
    prior_weight: float = PRIOR_WEIGHT,
    friction_load: bool = False,
) -> BodyIdentification:
    """Identify base parameters (and, with lmi, consistent standard parameters).

    Held joints are treated as ``excit optimize`` treats them: still at their declared value,
    without a torque row, their links' columns regrouped into their parents' before the base
    set is chosen (the same base set and the same H_b for the same trajectory).

    Args:
        held: joints the trajectory holds still (coefficients or --hold); default: detected.
        prior_weight: lmi's pull towards the URDF (and drives file) values, relative to the
            data's weakest seen direction (see identification.lmi.prior_scale).
        friction_load: add the load-dependent Coulomb friction c_j |tau_rigid,j| sign(qd_j),
            c_j >= 0, in a second fit, tau_rigid from the first (identification.load_friction).
    """
    if estimator not in ESTIMATORS:
        raise UnknownChoiceError("estimator", estimator, ESTIMATORS)
    drives = drives or DriveModel()
    data = [d.fitted() for d in data]  # the rows the fit uses (ProcessedData.fit_rows)
    limits = data_limits(robot, data, held)
    data = [hold_still(d, limits.fixed, limits.fixed_value) for d in data]
    rows = limits.moving
    base = select_base_parameters(robot, limits, drives)
    plan = ObservationPlan.build(robot, rows, base.columns, drives, _held_map(limits))
    designs = [plan(d.q, d.qd, d.qdd) for d in data]
    setting = (robot, data, estimator, prior_drives, drives, prior_weight)
    first = _fit_body(setting, limits, base, designs)
    if not friction_load:
        return first
    load = load_friction_of(base, first.fit.values, first.fit.standard, rows, drives.coulomb_width)
    designs = [np.hstack([a, load.columns(a, d.qd)]) for a, d in zip(designs, data, strict=True)]
    return dataclasses.replace(_fit_body(setting, limits, base, designs, load), load=load)


def _fit_body(
    setting: tuple[Robot, list[ProcessedData], str, DriveValues | None, DriveModel, float],
    limits: JointLimits,
    base: BaseParameters,
    designs: list[FloatArray],
    load: LoadFriction | None = None,
) -> BodyIdentification:
    """The fit on base designs, which end with the load-friction columns if ``load`` is given."""
    robot, data, estimator, prior_drives, drives, prior_weight = setting
    rows = limits.moving
    extra = () if load is None else load.names()
    names = (*base.names, *extra)
    targets = [d.tau[:, rows].ravel() for d in data]
    reg, x_ols = weighted_regression(data, rows, designs, targets, estimator, robot.n_joints)
    n = robot.n_joints
    bodies, drive_idx, bounded = _parameter_blocks(drives, n)
    n_std, n_extra = base.regroup.shape[1], len(extra)
    if estimator == "lmi":
        prior = standard_parameters(
            robot, drives, (prior_drives or DriveValues.zeros(n)).as_standard()
        )
        # the load coefficients are standard parameters of their own, >= 0, prior 0
        regroup = np.block(
            [
                [base.regroup, np.zeros((len(base.names), n_extra))],
                [np.zeros((n_extra, n_std)), np.eye(n_extra)],
            ]
        )
        prior = np.concatenate([prior, np.zeros(n_extra)])
        drive_idx = [*drive_idx, *range(n_std, n_std + n_extra)]
        a_w, y_w = reg.weighted()
        # QR-compress the rows first: ||A K x - y|| = ||R K x - Q^T y|| + const.
        q, r = np.linalg.qr(a_w)
        sdp = consistent_least_squares(
            r @ regroup, q.T @ y_w, bodies, drive_idx, prior, prior_weight, bounded=bounded
        )
        standard = sdp.x[:n_std]
        values = regroup @ sdp.x
        link_min_eig = np.array(
            [np.linalg.eigvalsh(pseudo_inertia(standard[b : b + 10]))[0] for b in bodies]
        )
        fit = make_fit(names, values, reg, n, estimator, (sdp.status, sdp.solve_time_s), standard)
        fit = dataclasses.replace(fit, iterations=sdp.iterations, attempts=sdp.attempts)
        consistent = bool(np.all(link_min_eig > 0))
        return BodyIdentification(fit, base, limits, drives, consistent, link_min_eig)
    values = x_ols if estimator == "ols" else lstsq(*reg.weighted())
    consistent = base_admits_consistent_parameters(
        base.regroup, values[: len(base.names)], bodies, drive_idx, bounded
    )
    fit = make_fit(names, values, reg, n, estimator)
    return BodyIdentification(fit, base, limits, drives, consistent, None)


def _parameter_blocks(
    drives: DriveModel, n: int
) -> tuple[list[int], list[int], list[tuple[int, int]]]:
    """Where each link's 10 inertial parameters start, the drive columns kept >= 0, and the
    pairs (fd, fc) with |fd| <= fc.

    The torque offset ("fo") may have either sign, and so may the Coulomb asymmetry ("fd"),
    within the mean Coulomb friction: both directions' magnitudes fc +- fd stay >= 0.
    """
    per_joint = drives.per_joint()
    names = drives.drive_names()
    bodies = [per_joint * j for j in range(n)]
    drive_idx = [
        per_joint * j + 10 + k
        for j in range(n)
        for k in range(len(names))
        if names[k] not in ("fo", "fd")
    ]
    bounded = []
    if "fd" in names:
        fd, fc = 10 + names.index("fd"), 10 + names.index("fc")
        bounded = [(per_joint * j + fd, per_joint * j + fc) for j in range(n)]
    return bodies, drive_idx, bounded


def body_torques(
    robot: Robot, data: ProcessedData, standard: FloatArray, drives: DriveModel
) -> FloatArray:
    """Torques (M, n) of a body model given by its standard parameters."""
    y = body_regressor(robot, data.q, data.qd, data.qdd, drives)
    return np.asarray(y @ standard, dtype=np.float64)


def relative_error(measured: FloatArray, predicted: FloatArray) -> tuple[float, FloatArray]:
    """eps_r = ||tau_m - tau_p|| / ||tau_m|| (eq. 39), overall and per joint (NaN: no data).

    Overall, the norms are Frobenius norms of the (K, n) arrays (every sample of every joint
    stacked); per joint, of column j.

    Args:
        measured, predicted: (K, n); joints with NaN predictions are left out.
    """
    used = np.all(np.isfinite(predicted), axis=0)
    diff = measured - predicted
    per_joint = np.full(measured.shape[1], np.nan)
    norms = np.linalg.norm(measured[:, used], axis=0)
    per_joint[used] = np.linalg.norm(diff[:, used], axis=0) / np.where(norms > 0, norms, np.nan)
    overall = float(np.linalg.norm(diff[:, used]) / np.linalg.norm(measured[:, used]))
    return overall, per_joint


class Score(NamedTuple):
    """How well predicted torques match measured ones on a set of samples.

    Attributes:
        eps_r: :func:`relative_error` over every joint.
        eps_r_per_joint: (n,) per joint (NaN: a joint without prediction).
        rms_per_joint: (n,) sqrt(mean_k (tau_m - tau_p)^2) per joint [N m or N].
    """

    eps_r: float
    eps_r_per_joint: FloatArray
    rms_per_joint: FloatArray

    @classmethod
    def of(cls, measured: FloatArray, predicted: FloatArray) -> Score:
        """The score of (K, n) measured against predicted torques [N m or N]."""
        eps, per_joint = relative_error(measured, predicted)
        rms = np.sqrt(np.mean((measured - predicted) ** 2, axis=0))  # NaN where not predicted
        return cls(eps, per_joint, rms)

    @classmethod
    def unknown(cls, n: int) -> Score:
        """No score (NaN) for n joints."""
        return cls(float("nan"), np.full(n, np.nan), np.full(n, np.nan))


class Scores(NamedTuple):
    """An identification's scores, as the terminal and report.json give them.

    Attributes:
        joints: (n,) the joint names.
        torque_units: (n,) each joint's torque unit ('N m', or 'N' for a prismatic joint).
        every_sample: the fit on every sample of the identification logs (a difference
            fit: of the difference torques).
        fitted_rows: the same on the samples of the rows the fit used.
        rows_left_out: the rows the fit left out, over every identification log.
        validation: the validation log's on every sample (None: no validation log).
    """

    joints: tuple[str, ...]
    torque_units: tuple[str, ...]
    every_sample: Score
    fitted_rows: Score
    rows_left_out: int
    validation: Score | None = None
