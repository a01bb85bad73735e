"""The two judges of a benchmark run: every t (continuous) and the samples of H_b (the paper's).

- Continuous: :func:`continuous_margins`, the exact extrema of q, qd and qdd over the period,
  with excit's tolerances (``excit_cli.trajectory.constraints``: 1e-9 of the range or bound,
  qd(0) and qdd(0) to 1e-12 of the bound). A robot that follows a passing trajectory stays
  within its bounds.
- Sampled: the constraints fmincon sees, at the sample instants t_j = j dt of H_b and at t = 0
  (qd(0) = qdd(0) = 0), each met to :data:`SAMPLED_TOL`, fmincon's default ConstraintTolerance,
  absolute in the constraint's own SI unit (rad, rad/s, rad/s^2; m for prismatic joints). The
  paper judges success this way; a passing trajectory may still leave its bounds between samples.

:func:`worst_violation` tells by how much and where a run fails under each judge.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.benchmarks.comparison.baselines import HybridTrajectory
from excit_cli.domain.limits import JointLimits
from excit_cli.trajectory.constraints import Margins
from excit_cli.trajectory.fourier import FourierCoefficients

Trajectory = FourierCoefficients | HybridTrajectory

# fmincon's default ConstraintTolerance (SQP and interior-point), absolute [SI unit of each].
SAMPLED_TOL = 1e-6
# Dense grid of the continuous judge; the time of its worst violation is to T_f / GRID.
GRID = 6000
BOUNDS = (
    "position upper",
    "position lower",
    "velocity upper",
    "velocity lower",
    "acceleration upper",
    "acceleration lower",
)
STARTS = ("initial velocity", "initial acceleration")
# The judges and statistics, in words (benchmark.json).
CRITERIA = {
    "success_rate": "continuous: every bound at every t to 1e-9 of the range or bound; "
    "qd(0), qdd(0) to 1e-12 of the bound",
    "success_rate_sampled": "the paper's: every bound at t_j = j dt (the samples of H_b) and "
    f"qd(0) = qdd(0) = 0, each to {SAMPLED_TOL:g} absolute in its SI unit (rad, rad/s, "
    "rad/s^2), fmincon's default ConstraintTolerance",
    "cond": "max_cond, min_cond, mean_cond over the runs that pass the sampled criterion",
    "worst_violation": "per failing run, the largest excess over a bound (amount [SI unit], "
    "relative to the range or bound, time [s]) in continuous time (largest relative) and at "
    "the samples (largest absolute); <= 0 means every bound is met",
}


@dataclass(frozen=True)
class Violation:
    """The largest excess of a trajectory over its bounds under one judge.

    Attributes:
        joint: the joint's name.
        quantity: one of :data:`BOUNDS` or :data:`STARTS`.
        amount: value beyond the bound [rad, rad/s or rad/s^2; m.. for prismatic]; <= 0: met.
        unit: the SI unit of ``amount``.
        relative: ``amount`` over the position range, or over the velocity / acceleration bound.
        time_s: where it happens [s] (0 for the initial conditions).
    """

    joint: str
    quantity: str
    amount: float
    unit: str
    relative: float
    time_s: float

    def as_dict(self) -> dict[str, str | float | None]:
        """For JSON: a non-finite amount (a diverged run) becomes None."""
        return {k: None if v != v or v in (np.inf, -np.inf) else v for k, v in asdict(self).items()}


def continuous_margins(trajectory: Trajectory, limits: JointLimits, n_grid: int = GRID) -> Margins:
    """Margins of any trajectory at every t of its period: the one checker for all methods.

    A dense grid over (0, T_f] locates every local extremum of q, qd and qdd; each is then
    polished by Newton steps on the next derivative (clamped to a grid step), so the extrema
    are exact to round-off for smooth trajectories of either parameterisation.
    """
    period = trajectory.period
    h = period / n_grid
    t = np.asarray(h * np.arange(1, n_grid + 1), dtype=np.float64)
    derivs = _derivatives(trajectory)
    values = derivs(t, 4)
    idx = limits.moving
    highs, lows = [], []
    for level in range(3):
        signal = values[level][idx]
        hi, lo = signal.max(axis=1), signal.min(axis=1)
        for row, joint in enumerate(idx):
            s = signal[row]
            peaks = np.flatnonzero((s >= np.roll(s, 1)) & (s >= np.roll(s, -1)))
            dips = np.flatnonzero((s <= np.roll(s, 1)) & (s <= np.roll(s, -1)))
            for cand, pick in ((peaks, np.max), (dips, np.min)):
                if len(cand) == 0 or len(cand) > 64:
                    continue  # a flat signal: the grid value is exact
                tc = t[cand].copy()
                for _ in range(4):
                    d = derivs(tc, level + 2)
                    slope, curve = d[level + 1][joint], d[level + 2][joint]
                    with np.errstate(divide="ignore", invalid="ignore"):
                        step = np.where(curve != 0, -slope / curve, 0.0)
                    tc = np.clip(tc + np.clip(np.nan_to_num(step), -h, h), h * 1e-9, period)
                refined = pick(derivs(tc, level)[level][joint])
                if pick is np.max:
                    hi[row] = max(hi[row], refined)
                else:
                    lo[row] = min(lo[row], refined)
        highs.append(hi)
        lows.append(lo)
    start = derivs(np.array([0.0]), 2)
    return Margins.from_extrema(limits, highs, lows, start[1][idx, 0], start[2][idx, 0])


def _derivatives(trajectory: Trajectory) -> Callable[[FloatArray, int], list[FloatArray]]:
    if isinstance(trajectory, HybridTrajectory):
        return trajectory.derivatives
    polys = trajectory.signals(4)

    def fourier(t: FloatArray, order: int) -> list[FloatArray]:
        return [p(t) for p in polys[: order + 1]]

    return fourier


def _excess(trajectory: Trajectory, limits: JointLimits, t: FloatArray) -> FloatArray:
    """(8, n_moving, len(t)): value beyond each bound of :data:`BOUNDS` and :data:`STARTS`.

    The initial conditions are |qd(0)| and |qdd(0)| (bound 0) in every column.
    """
    idx = limits.moving
    q, qd, qdd = (v[idx] for v in _derivatives(trajectory)(t, 2))
    start = [np.abs(v[idx, :1]) for v in _derivatives(trajectory)(np.array([0.0]), 2)[1:]]
    q_max, q_min = limits.q_max[idx, None], limits.q_min[idx, None]
    qd_max, qdd_max = limits.qd_max[idx, None], limits.qdd_max[idx, None]
    rows = [q - q_max, q_min - q, qd - qd_max, -qd - qd_max, qdd - qdd_max, -qdd - qdd_max]
    rows += [np.broadcast_to(s, q.shape) for s in start]
    return np.stack(rows)


def _scales(limits: JointLimits) -> FloatArray:
    """(8, n_moving, 1) what each excess is relative to: the range, or the bound."""
    idx = limits.moving
    span, qd, qdd = limits.q_max[idx] - limits.q_min[idx], limits.qd_max[idx], limits.qdd_max[idx]
    return np.stack([span, span, qd, qd, qdd, qdd, qd, qdd])[:, :, None]


def worst_violation(
    trajectory: Trajectory, limits: JointLimits, times: FloatArray | None = None
) -> Violation:
    """The largest excess over the bounds, at ``times`` (sampled) or at every t (None).

    Sampled: the largest absolute excess (the one :data:`SAMPLED_TOL` judges). Continuous: the
    largest excess relative to its range or bound (the continuous judge's tolerances are
    relative); its amount is the exact extremum of :func:`continuous_margins`, its time the
    grid instant nearest the extremum (to T_f / :data:`GRID`).
    """
    scales = _scales(limits)
    if times is not None:
        t_all = np.asarray(times, dtype=np.float64)
        excess = _excess(trajectory, limits, t_all)
        kind, row, col = (int(i) for i in np.unravel_index(int(np.argmax(excess)), excess.shape))
        amount = float(excess[kind, row, col])
    else:
        t_all = np.asarray(trajectory.period / GRID * np.arange(1, GRID + 1), dtype=np.float64)
        m = continuous_margins(trajectory, limits)
        exact = np.concatenate(
            [
                -np.stack([m.pos_um, m.pos_lm, m.vel_um, m.vel_lm, m.acc_um, m.acc_lm]),
                np.abs(np.stack([m.vel_start, m.acc_start])),
            ]
        )
        flat = int(np.argmax(exact / scales[:, :, 0]))
        kind, row = (int(i) for i in np.unravel_index(flat, exact.shape))
        col = int(np.argmax(_excess(trajectory, limits, t_all)[kind, row]))
        amount = float(exact[kind, row])
    joint = int(limits.moving[row])
    base = "m" if limits.prismatic[joint] else "rad"
    unit = base + ("", "", "/s", "/s", "/s^2", "/s^2", "/s", "/s^2")[kind]
    return Violation(
        limits.joint_names[joint],
        (BOUNDS + STARTS)[kind],
        amount,
        unit,
        amount / float(scales[kind, row, 0]),
        0.0 if kind >= len(BOUNDS) else float(t_all[col]),
    )
