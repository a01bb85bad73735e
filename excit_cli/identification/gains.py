"""Drive gains from one known weight: ``excit calibrate``'s estimate (docs/design.md).

Logged values v_j relate to torques by tau_j = k_j v_j. With the nominal gains k0 applied on
reading, the loaded-minus-unloaded difference d_j = k0_j (v_loaded - v_unloaded)_j of the same
trajectory (paired) obeys, with c_j = k_j / k0_j,

    c_j d_j(t) = Y_j(q, qd, qdd) phi + dfv_j qd_j + dfc_j sign(qd_j) + dfl_j |tau_P,j| sign(qd_j)
                 + dfo_j,

phi the payload's 10 parameters, dfv, dfc, dfl the load-dependent friction (tau_P the payload
torque of the fit before, refitted as the difference fit does), dfo the drift of the
torque offset between the runs (``offsets``). The scale of (c, phi,
dfv, dfc) is free until the payload mass M is known; with M (and, if given, the com) fixed,
the problem is linear in the rest:

    [D, -Y_free, -F] [c; phi_free; dfv; dfc; dfo] = Y_M M (+ Y_MX..MZ M com),

D the per-joint diagonal blocks of d, solved by weighted least squares (rows weighted by each
joint's noise level). The std of each c_j is the stated one (identification.uncertainty).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.payload import PayloadFrame, PayloadPlan
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import SettingsError
from excit_cli.identification.estimators import Held, data_limits, hold_still
from excit_cli.identification.least_squares import (
    Regression,
    lstsq,
    uncertainty_of,
    weighted_regression,
)
from excit_cli.identification.payload_fit import (
    LOAD_STEPS,
    DifferenceTorques,
    FrictionDifference,
    OffsetDifference,
    friction_columns,
    load_columns,
    offset_columns,
)
from excit_cli.identification.preprocess import ProcessedData

GAIN_STD_LIMIT = 0.05  # a gain with a larger relative std is not determined by the data
# A joint's difference torque at most this fraction of its loaded torque (RMS) is round-off:
# the payload gives the joint no torque, far below any drive's resolution (~1e-4).
ROUND_OFF = 1e-9


@dataclass(frozen=True)
class GainCalibration:
    """Per-joint gain factors and the payload fitted with them.

    Attributes:
        factor: (n,) k_j / k0_j, the correction of each nominal gain [-] (NaN: not fitted).
        factor_std: (n,) its stated std (identification.uncertainty) [-] (inf: not fitted).
        payload: (10,) the payload's parameters, M as given [kg, kg m, kg m^2 about the origin].
        friction: the load-dependent friction differences (None: not fitted).
        offsets: the torque offset differences (None: not fitted).
        eps_r: ||d - (Y phi + F f) / c|| / ||d|| on the difference torques d [-].
        cond: cond of the regressor [-].
        difference: d and its fit (Y phi + F f) / c on the paired grid, the torques ``eps_r``
            scores [N m or N] (None: not kept).
    """

    factor: FloatArray
    factor_std: FloatArray
    payload: FloatArray
    friction: FrictionDifference | None
    eps_r: float
    cond: float
    offsets: OffsetDifference | None = None
    difference: DifferenceTorques | None = None

    @property
    def determined(self) -> FloatArray:
        """(n,) True where the relative std is at most GAIN_STD_LIMIT."""
        with np.errstate(invalid="ignore"):
            rel = self.factor_std / np.where(np.isfinite(self.factor), np.abs(self.factor), np.inf)
        return np.asarray(np.isfinite(rel) & (rel <= GAIN_STD_LIMIT))


def _blocks(diff: FloatArray) -> FloatArray:
    """(M * r, r): row s * r + i holds diff[s, i] in column i."""
    m, r = diff.shape
    out = np.zeros((m, r, r))
    out[:, np.arange(r), np.arange(r)] = diff
    return out.reshape(-1, r)


def calibrate_gains(
    robot: Robot,
    loaded: list[ProcessedData],
    unloaded: list[ProcessedData],
    frame: PayloadFrame,
    mass: float,
    com: FloatArray | None = None,
    held: Held | None = None,
    load_friction: bool = True,
    offsets: bool = False,
    load_torque: bool = False,
) -> GainCalibration:
    """Gain factors c (k = c k0), payload and friction differences from paired runs.

    Args:
        loaded, unloaded: processed paired runs (the same grid), torques at the nominal gains.
        mass: the known payload mass [kg]; com: its centre of mass in the frame [m], if known.
        offsets: fit a per-joint torque offset difference too.
        load_torque: with ``load_friction``, also the Coulomb term that follows the payload's
            load torque (payload_fit.load_columns), refitted LOAD_STEPS times. Partly a gain
            change: |tau_P| sign(qd) = tau_P sign(tau_P qd), the gain's column where
            tau_P qd keeps its sign (docs/design.md).
    """
    if not (np.isfinite(mass) and mass > 0):
        raise SettingsError(f"--payload-mass must be a positive number [kg], got {mass:g}")
    limits = data_limits(robot, loaded, held)
    # a moving joint beyond the payload's body carries none of it: no row tells its gain
    rows = limits.moving[PayloadPlan(robot, limits.moving, frame).carrying]
    if len(rows) == 0:
        raise SettingsError(
            f"no moving joint carries the payload frame {frame.name}: no gain can be fitted "
            "(--payload-frame names a body before every moving joint?)"
        )
    r, n = len(rows), robot.n_joints
    plan = PayloadPlan(robot, rows, frame)
    known = np.zeros(10)
    known[0] = mass
    if com is not None:
        known[1:4] = mass * np.asarray(com, dtype=float)
    free = np.arange(4 if com is not None else 1, 10)

    def fit(
        payload: FloatArray | None,
    ) -> tuple[FloatArray, Regression, float, FloatArray, float]:
        """The fit, with the load-torque columns of ``payload``'s torque (None: without)."""
        designs, targets = [], []
        for on, off in zip(loaded, unloaded, strict=True):
            still = hold_still(on, limits.fixed, limits.fixed_value)
            y = plan(still.q, still.qd, still.qdd)
            cols = [_blocks((on.tau - off.tau)[:, rows]), -y[:, free]]
            if load_friction:
                cols.append(-friction_columns(still, rows))
            if payload is not None:
                cols.append(-load_columns(y @ payload, still, rows))
            if offsets:
                cols.append(-offset_columns(still, rows))
            designs.append(np.hstack(cols))
            targets.append(y @ known)
        reg, _ = weighted_regression(loaded, rows, designs, targets, "wls", n)
        return (*_refined(reg, lstsq(*reg.weighted()), r), float(np.linalg.cond(reg.a)))

    x, lin, eps, fitted_rows, cond = fit(None)
    load = load_friction and load_torque
    for _ in range(LOAD_STEPS if load else 0):  # as the difference fit (payload_fit.py)
        payload = known.copy()
        payload[free] = x[r : r + len(free)]
        x, lin, eps, fitted_rows, cond = fit(payload)
    cov = uncertainty_of(lin, x).covariance
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    # x holds 1 / c (the model is tau0 = g (Y phi + F f)): back to c, std to first order
    x = x.copy()
    x[:r], std[:r] = 1.0 / x[:r], std[:r] / x[:r] ** 2
    factor, factor_std = np.full(n, np.nan), np.full(n, np.inf)
    factor[rows], factor_std[rows] = x[:r], std[:r]
    payload = known.copy()
    payload[free] = x[r : r + len(free)]
    # rows are sample-major per pair, the pairs one after the other (weighted_regression)
    measured = np.vstack([on.tau - off.tau for on, off in zip(loaded, unloaded, strict=True)])
    torque = np.vstack([on.tau for on in loaded])
    # Noise-free runs leave a residual of round-off, which scales every stated std to ~0: a
    # gain fitted to a difference of round-off (no payload torque on its joint) would pass as
    # determined at any value; it is free, as its std says when the runs have noise.
    nothing = _rms(measured[:, rows]) <= ROUND_OFF * _rms(torque[:, rows])
    factor_std[rows[nothing]] = np.inf
    friction, offset = None, None
    k = r + len(free)
    names = tuple(robot.joint_names[j] for j in rows)
    if load_friction:
        f, s, c = slice(k, k + r), slice(k + r, k + 2 * r), slice(k + 2 * r, k + 3 * r)
        loads = (x[c], std[c]) if load else (None, None)
        friction = FrictionDifference(names, x[f], x[s], std[f], std[s], *loads)
        k += (3 if load else 2) * r
    if offsets:
        offset = OffsetDifference(names, x[k : k + r], std[k : k + r])
    fitted = np.full_like(measured, np.nan)
    fitted[:, rows] = fitted_rows.reshape(-1, r)
    difference = DifferenceTorques(measured, fitted)
    return GainCalibration(factor, factor_std, payload, friction, eps, cond, offset, difference)


def _rms(values: FloatArray) -> FloatArray:
    """(r,) the RMS of each column of ``values`` (M, r)."""
    return np.asarray(np.sqrt(np.mean(values**2, axis=0)))


def _refined(
    reg: Regression, start: FloatArray, r: int
) -> tuple[FloatArray, Regression, float, FloatArray]:
    """The fit with the noise where it is, in the logged torques, and its linearised regression.

    The linear start puts the noisy differences d in the design, which biases c towards 0
    (errors in variables); the refined fit minimises || d - g (Y phi + F f) || over
    (g = 1 / c, phi_free, f) by Gauss-Newton (scipy least_squares), rows weighted as the
    start's. Returns (g, phi_free, f), the regression of its Jacobian, whose observations
    are its prediction plus the residual (for its stated covariance), eps_r = ||d - g
    (Y phi + F f)|| / ||d||, and the fitted difference g (Y phi + F f) row by row.
    """
    d = np.asarray(reg.a[:, :r].sum(axis=1))  # each row holds its joint's difference once
    rest = np.hstack([-reg.a[:, r:], reg.y[:, None]])  # Y_free phi_free + F f + Y_known
    w = reg.weights
    joint = np.searchsorted(np.unique(reg.row_joint), reg.row_joint)

    def parts(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        p = rest @ np.concatenate([x[r:], [1.0]])
        return p, x[:r][joint]

    def residual(x: FloatArray) -> FloatArray:
        p, g = parts(x)
        return np.asarray(w * (g * p - d))

    def jacobian(x: FloatArray) -> FloatArray:
        p, g = parts(x)
        jac = np.zeros((len(d), len(x)))
        jac[np.arange(len(d)), joint] = p
        jac[:, r:] = g[:, None] * rest[:, :-1]
        return np.asarray(w[:, None] * jac)

    x0 = np.concatenate([1.0 / start[:r], start[r:]])
    found = least_squares(residual, x0, jac=jacobian, method="lm", xtol=1e-12, ftol=1e-12)
    jac = jacobian(found.x) / w[:, None]
    lin = Regression(jac, jac @ found.x - residual(found.x) / w, reg.row_joint, w, reg.segments)
    eps = float(np.linalg.norm(residual(found.x) / w) / np.linalg.norm(d))
    p, g = parts(found.x)
    return np.asarray(found.x), lin, eps, np.asarray(g * p)
