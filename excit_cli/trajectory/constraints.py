"""Algorithm 1: analytical handling of the physical constraints, and the continuous-time check.

Algorithm 1 (Sec. III) makes any coefficient vector feasible: offsets for zero initial velocity
and acceleration (eq. 15, 17), one scaling factor per joint for the bounds (eq. 19-23) and a
central translation for the position interval (eq. 27-30). The extrema it scales by are the
continuous-time extrema of the trajectory (not its samples), so the result respects every bound
at every t. A safety margin (a fraction of each bound) shrinks the bounds it aims for.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.domain.limits import JointLimits
from excit_cli.errors import SettingsError, ShapeError
from excit_cli.trajectory.fourier import FourierCoefficients, TrigPoly

# Feasibility tolerances (docs/design.md, "Algorithm 1, with its gaps closed"): position to
# 1e-9 of the range, velocity and acceleration to 1e-9 of the bound, initial conditions to
# 1e-12 of the bound.
BOUND_TOL = 1e-9
START_TOL = 1e-12
# The offsets of eq. 15 and 17 cancel the first harmonic exactly: the motion of a joint is set
# by its harmonics 2..L alone. A joint whose harmonics 2..L are below this fraction of its
# largest coefficient has no shape worth scaling (all zero, or a first harmonic only); scaling
# it up would make the cancelling terms huge, and their round-off (about L eps / fraction of
# each bound) would break qd(0) = qdd(0) = 0 to 1e-12, so it is held at its interval centre.
DEGENERATE_SHAPE = 1e-3


@dataclass(frozen=True)
class MovingBounds:
    """The bounds Algorithm 1 aims for, for the moving joints only, margin applied.

    Attributes:
        q_min, q_max: (n_moving,) position interval [rad or m].
        qd_max: (n_moving,) velocity bound [rad/s or m/s].
        qdd_max: (n_moving,) acceleration bound [rad/s^2 or m/s^2].
    """

    q_min: FloatArray
    q_max: FloatArray
    qd_max: FloatArray
    qdd_max: FloatArray

    def tiled(self, copies: int) -> MovingBounds:
        """The same bounds repeated for ``copies`` candidates stacked row-wise."""
        if copies == 1:
            return self
        return MovingBounds(
            *(np.tile(v, copies) for v in (self.q_min, self.q_max, self.qd_max, self.qdd_max))
        )

    @classmethod
    def from_limits(cls, limits: JointLimits, margin: float = 0.0) -> MovingBounds:
        """Bounds of the moving joints, each shrunk by ``margin`` (a fraction in [0, 1)).

        The position interval keeps its centre and loses ``margin`` of its width; velocity and
        acceleration bounds lose ``margin`` of their value.
        """
        if not 0.0 <= margin < 1.0:
            raise SettingsError(f"the safety margin must be a fraction in [0, 1), got {margin}")
        idx = limits.moving
        half = 0.5 * margin * (limits.q_max[idx] - limits.q_min[idx])
        keep = 1.0 - margin
        return cls(
            limits.q_min[idx] + half,
            limits.q_max[idx] - half,
            keep * limits.qd_max[idx],
            keep * limits.qdd_max[idx],
        )


def apply_algorithm1(
    a: FloatArray, b: FloatArray, bounds: MovingBounds, period: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Correct Fourier coefficients so the trajectory meets every constraint (Algorithm 1).

    The passive variables q0, qd0, qdd0 of the input do not matter: they are recomputed.
    Scaling is linear, so the result depends only on the direction of (a, b) per joint; the
    coefficients are normalised first, which keeps huge or tiny inputs finite.

    Args:
        a, b: (n_moving, L) active decision variables [rad/s or m/s].
        bounds: the target bounds of the same joints.
        period: T_f [s].

    Returns:
        a, b (n_moving, L), q0, qd0, qdd0 (n_moving,) of a feasible trajectory, SI units.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.ndim != 2 or b.shape != a.shape:
        raise ShapeError("apply_algorithm1 a/b", "(n_moving, L) each", a.shape + b.shape)
    n, n_h = a.shape
    if bounds.q_min.shape != (n,):
        raise ShapeError("apply_algorithm1 bounds", f"({n},)", bounds.q_min.shape)
    omega = 2.0 * np.pi / period
    with np.errstate(invalid="ignore", over="ignore"):
        scale = np.maximum(np.abs(a).max(axis=1), np.abs(b).max(axis=1))
    usable = np.isfinite(scale) & (scale > 0)
    safe = np.where(usable, scale, 1.0)[:, None]
    a = np.where(usable[:, None], a / safe, 0.0)
    b = np.where(usable[:, None], b / safe, 0.0)

    # Step 2: offsets for zero initial velocity (eq. 17) and acceleration (eq. 15).
    qd0 = a.sum(axis=1)
    qdd0 = (b * (omega * np.arange(1, n_h + 1))).sum(axis=1)
    shape = FourierCoefficients(a, b, np.zeros(n), qd0, qdd0, period)
    q_hi, q_lo, v_hi, v_lo, acc_hi, acc_lo = _extrema(shape)
    q_range = q_hi - q_lo
    v_peak = np.maximum(v_hi, -v_lo)
    a_peak = np.maximum(acc_hi, -acc_lo)

    shape_size = np.maximum(
        np.abs(a[:, 1:]).max(axis=1, initial=0.0), np.abs(b[:, 1:]).max(axis=1, initial=0.0)
    )
    moves = usable & (shape_size > DEGENERATE_SHAPE) & (v_peak > 0) & (a_peak > 0) & (q_range > 0)
    with np.errstate(divide="ignore"):
        lam = np.minimum.reduce(
            [
                (bounds.q_max - bounds.q_min) / np.where(moves, q_range, 1.0),  # eq. 21
                bounds.qd_max / np.where(moves, v_peak, 1.0),  # eq. 19 (typo fixed)
                bounds.qdd_max / np.where(moves, a_peak, 1.0),  # eq. 20
            ]
        )  # eq. 22
    lam = np.where(moves, lam, 0.0)
    centre = 0.5 * (bounds.q_max + bounds.q_min)  # eq. 27
    # Scaling (eq. 23) then central translation (eq. 28-30); q0 was 0 before scaling.
    q0 = centre - lam * 0.5 * (q_hi + q_lo)
    return a * lam[:, None], b * lam[:, None], q0, qd0 * lam, qdd0 * lam


def _extrema(coeffs: FourierCoefficients) -> tuple[FloatArray, ...]:
    """Continuous-time (max, min) of q, qd and qdd of every joint, in one pass."""
    n = coeffs.n_joints
    hi, lo = TrigPoly.stack(coeffs.signals(2)).extrema()
    return hi[:n], lo[:n], hi[n : 2 * n], lo[n : 2 * n], hi[2 * n :], lo[2 * n :]


@dataclass(frozen=True)
class Margins:
    """Upper and lower margins of the moving joints (Table IV), SI units.

    A positive margin means the bound is respected. Velocity and acceleration bounds are
    symmetric, so the lower margin is min(qd) + qd_max.

    Attributes:
        joint_names: (n_moving,) names.
        pos_um, pos_lm: (n_moving,) [rad or m].
        vel_um, vel_lm: (n_moving,) [rad/s or m/s].
        acc_um, acc_lm: (n_moving,) [rad/s^2 or m/s^2].
        vel_start, acc_start: (n_moving,) qd(0), qdd(0).
        q_max, q_min, qd_max, qdd_max: (n_moving,) the bounds checked against.
    """

    joint_names: tuple[str, ...]
    pos_um: FloatArray
    pos_lm: FloatArray
    vel_um: FloatArray
    vel_lm: FloatArray
    acc_um: FloatArray
    acc_lm: FloatArray
    vel_start: FloatArray
    acc_start: FloatArray
    q_max: FloatArray
    q_min: FloatArray
    qd_max: FloatArray
    qdd_max: FloatArray

    def violations(self) -> list[str]:
        """Human-readable list of every bound missed beyond the tolerances."""
        out = []
        q_tol = BOUND_TOL * (self.q_max - self.q_min)
        checks = [
            ("position upper", self.pos_um, q_tol),
            ("position lower", self.pos_lm, q_tol),
            ("velocity upper", self.vel_um, BOUND_TOL * self.qd_max),
            ("velocity lower", self.vel_lm, BOUND_TOL * self.qd_max),
            ("acceleration upper", self.acc_um, BOUND_TOL * self.qdd_max),
            ("acceleration lower", self.acc_lm, BOUND_TOL * self.qdd_max),
        ]
        for what, margin, tol in checks:
            for k in np.flatnonzero(~(margin >= -tol)):
                out.append(f"{self.joint_names[k]}: {what} bound exceeded by {-margin[k]:.3g}")
        for what, value, bound in (
            ("initial velocity", self.vel_start, self.qd_max),
            ("initial acceleration", self.acc_start, self.qdd_max),
        ):
            for k in np.flatnonzero(~(np.abs(value) <= START_TOL * bound)):
                out.append(f"{self.joint_names[k]}: {what} is {value[k]:.3g}, not 0")
        return out

    @property
    def feasible(self) -> bool:
        return not self.violations()

    @classmethod
    def from_extrema(
        cls,
        limits: JointLimits,
        highs: Sequence[FloatArray],
        lows: Sequence[FloatArray],
        vel_start: FloatArray,
        acc_start: FloatArray,
    ) -> Margins:
        """The margins of the moving joints from the extrema of their trajectory.

        The one place a margin is computed, whichever way the extrema were found (exactly, on
        a dense grid, or at a file's samples).

        Args:
            limits: the bounds; only its moving joints are checked.
            highs: max of q, qd and qdd, each (n_moving,) [SI].
            lows: min of q, qd and qdd, each (n_moving,) [SI].
            vel_start: (n_moving,) qd(0) [rad/s or m/s].
            acc_start: (n_moving,) qdd(0) [rad/s^2 or m/s^2].
        """
        idx = limits.moving
        (q_hi, v_hi, acc_hi), (q_lo, v_lo, acc_lo) = highs, lows
        qd_max, qdd_max = limits.qd_max[idx], limits.qdd_max[idx]
        return cls(
            joint_names=tuple(limits.joint_names[k] for k in idx),
            pos_um=limits.q_max[idx] - q_hi,
            pos_lm=q_lo - limits.q_min[idx],
            vel_um=qd_max - v_hi,
            vel_lm=v_lo + qd_max,
            acc_um=qdd_max - acc_hi,
            acc_lm=acc_lo + qdd_max,
            vel_start=vel_start,
            acc_start=acc_start,
            q_max=limits.q_max[idx],
            q_min=limits.q_min[idx],
            qd_max=qd_max,
            qdd_max=qdd_max,
        )


def margins(coeffs: FourierCoefficients, limits: JointLimits) -> Margins:
    """Continuous-time margins of a trajectory against the limits (no safety margin)."""
    idx = limits.moving
    sub = FourierCoefficients(
        coeffs.a[idx],
        coeffs.b[idx],
        coeffs.q0[idx],
        coeffs.qd0[idx],
        coeffs.qdd0[idx],
        coeffs.period,
    )
    _, qd, qdd = sub.signals(2)
    q_hi, q_lo, v_hi, v_lo, acc_hi, acc_lo = _extrema(sub)
    return Margins.from_extrema(
        limits, (q_hi, v_hi, acc_hi), (q_lo, v_lo, acc_lo), qd(0.0), qdd(0.0)
    )
