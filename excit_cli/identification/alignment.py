"""Pairing two runs of one trajectory: onsets, sub-sample time offset, common window, one grid.

The loaded and unloaded runs of a payload identification (and of ``excit calibrate``) are
recorded apart, each on its own clock. They are paired in four steps (docs/design.md,
"Pairing runs"):

1. the motion onset of each run: the first sample where a moving joint has left its starting
   position by :data:`ONSET_FRACTION` of its range (a rest lead-in is skipped);
2. the lag, unloaded clock minus loaded clock at the same point of the motion: the onsets'
   difference, then the whole-sample lag within :data:`SEARCH_STEPS` samples that best matches
   the positions (if even that matches badly, an onset was not the motion's, e.g. a window cut
   into the motion: every lag with an overlap of a quarter of the loaded run is searched), then
   a bounded scalar minimisation of the mismatch to a fraction of a sample (the unloaded
   positions are a cubic spline, so any lag can be evaluated);
3. the common window, in the loaded run's clock (``start``/``end`` of the loaded log cut it
   further);
4. the unloaded run resampled (cubic splines) onto the loaded run's grid in that window.

The aligned positions are then compared: a joint whose RMS mismatch exceeds ``tolerance`` of
its motion range means the runs are not the same motion, and nothing is identified from them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

from excit_cli.arrays import FloatArray
from excit_cli.choices import PAIR_TOLERANCE
from excit_cli.domain.logs import JointLog
from excit_cli.errors import LogError, PairingError
from excit_cli.identification.motion import STILL

ONSET_FRACTION = 0.01  # of a joint's range: the motion has started
SEARCH_STEPS = 10  # whole samples searched either side of the onsets' difference
NEAR_TOLERANCE = 0.5  # a mismatch above this fraction of the tolerance is warned about
# Near the onsets' lag, a mean squared mismatch above this (relative to the ranges: 3 % RMS)
# means an onset was not the motion's (a lead-in cut off): every lag is then searched.
GLOBAL_SEARCH_COST = 0.03**2
GLOBAL_STEPS = 1000
GLOBAL_ROWS = 400  # loaded rows the global search compares
# [-] the two runs' sample steps may differ by this fraction: two controllers' clocks differ by
# parts per million, a jittered log's mean step by far less than this; a run logged at another
# rate was recorded with another setting (and filtered with other edges), not paired
RATE_TOLERANCE = 0.01


@dataclass(frozen=True)
class Alignment:
    """How two runs were paired.

    Attributes:
        lag_s: unloaded clock minus loaded clock at the same point of the motion [s].
        onsets_s: (loaded, unloaded) motion onsets, each in its own clock [s].
        window_s: (start, end) of the common window in the loaded run's clock [s].
        rms_mismatch: (n,) RMS of loaded minus aligned unloaded positions [rad or m].
        motion_range: (n,) each joint's range of motion in the window [rad or m].
        tolerance: the mismatch allowed, a fraction of each moving joint's range.
    """

    lag_s: float
    onsets_s: tuple[float, float]
    window_s: tuple[float, float]
    rms_mismatch: FloatArray
    motion_range: FloatArray
    tolerance: float

    @property
    def moving(self) -> FloatArray:
        """(n,) True for the joints compared (those that move)."""
        return np.asarray(self.motion_range > STILL)

    def worst(self) -> tuple[int, float]:
        """The moving joint with the largest mismatch and that mismatch, a fraction of range."""
        ratio = np.where(self.moving, self.rms_mismatch / np.maximum(self.motion_range, 1e-300), 0)
        k = int(np.argmax(ratio))
        return k, float(ratio[k])


def motion_onset(log: JointLog) -> float:
    """The time [s] a run starts moving: a joint leaves its start by ONSET_FRACTION of range.

    Raises:
        LogError: no joint moves in the log.
    """
    span = log.q.max(axis=0) - log.q.min(axis=0)
    moving = span > STILL
    if not np.any(moving):
        raise LogError(log.path, "no joint moves in the log: it cannot be paired with another run")
    start = np.median(log.q[: max(3, min(10, len(log.t) // 100))], axis=0)
    left = np.abs(log.q - start)[:, moving] > ONSET_FRACTION * span[moving]
    return float(log.t[int(np.argmax(np.any(left, axis=1)))])


def _cost(t: FloatArray, q: FloatArray, spline: CubicSpline, span: FloatArray, lag: float) -> float:
    """Mean squared mismatch, each joint relative to its range, where the runs overlap."""
    shifted = t + lag
    inside = (shifted >= spline.x[0]) & (shifted <= spline.x[-1])
    if inside.sum() < max(10, len(t) // 4):
        return float("inf")
    diff = (q[inside] - spline(shifted[inside])) / span
    return float(np.mean(diff**2))


def find_lag(loaded: JointLog, unloaded: JointLog) -> tuple[float, tuple[float, float]]:
    """(lag [s], (loaded onset, unloaded onset) [s]): unloaded clock minus loaded clock."""
    onsets = (motion_onset(loaded), motion_onset(unloaded))
    span = loaded.q.max(axis=0) - loaded.q.min(axis=0)
    moving = span > STILL
    spline = CubicSpline(unloaded.t, unloaded.q[:, moving], axis=0)

    def cost(lag: float) -> float:
        return _cost(loaded.t, loaded.q[:, moving], spline, span[moving], lag)

    dt = unloaded.dt
    steps = np.arange(-SEARCH_STEPS, SEARCH_STEPS + 1, dtype=np.float64)
    best = _best_on_grid(cost, onsets[1] - onsets[0] + dt * steps)
    if cost(best) > GLOBAL_SEARCH_COST:  # an onset inside a cut-off lead-in: search every lag
        every = max(1, len(loaded.t) // GLOBAL_ROWS)

        def coarse(lag: float) -> float:
            t, q = loaded.t[::every], loaded.q[::every, moving]
            return _cost(t, q, spline, span[moving], lag)

        best = _best_on_grid(cost, _global_search(loaded, unloaded, coarse) + dt * steps)
    found = minimize_scalar(
        cost, bounds=(best - dt, best + dt), method="bounded", options={"xatol": 1e-4 * dt}
    )
    return float(found.x), onsets


def _best_on_grid(cost: Callable[[float], float], grid: FloatArray) -> float:
    return float(grid[int(np.argmin([cost(lag) for lag in grid]))])


def _global_search(loaded: JointLog, unloaded: JointLog, cost: Callable[[float], float]) -> float:
    """The best lag over every overlap of at least a quarter of the loaded run.

    A grid of GLOBAL_STEPS lags (at least one sample apart), then whole samples around the
    best of it; ``cost`` may see a subsample of the loaded run (the caller refines).
    """
    quarter = 0.25 * (loaded.t[-1] - loaded.t[0])
    lo, hi = unloaded.t[0] - loaded.t[-1] + quarter, unloaded.t[-1] - loaded.t[0] - quarter
    dt = unloaded.dt
    step = max(dt, (hi - lo) / GLOBAL_STEPS)
    coarse = _best_on_grid(cost, np.arange(lo, hi + step, step))
    return _best_on_grid(cost, coarse + dt * np.arange(-np.ceil(step / dt), np.ceil(step / dt) + 1))


def pair_runs(
    loaded: JointLog,
    unloaded: JointLog,
    tolerance: float = PAIR_TOLERANCE,
    start: float | None = None,
    end: float | None = None,
) -> tuple[JointLog, JointLog, Alignment]:
    """Both runs on the loaded run's grid over their common window, and how they were paired.

    Args:
        loaded, unloaded: the two runs, each on its own (uniform) clock.
        tolerance: RMS position mismatch allowed, a fraction of each moving joint's range.
        start, end: cut the loaded run further, in its own clock [s].

    Raises:
        LogError: the runs logged at rates more than :data:`RATE_TOLERANCE` apart (both
            figures), the window is too short, or the aligned positions differ by more than
            the tolerance (the figure and the joint in the message).
    """
    _check_rates(loaded, unloaded)
    lag, onsets = find_lag(loaded, unloaded)
    lo = max(loaded.t[0], unloaded.t[0] - lag, -np.inf if start is None else start)
    hi = min(loaded.t[-1], unloaded.t[-1] - lag, np.inf if end is None else end)
    keep = (loaded.t >= lo - 1e-9) & (loaded.t <= hi + 1e-9)
    if keep.sum() < 10:
        raise LogError(
            unloaded.path,
            f"the runs overlap on {max(hi - lo, 0):.3g} s only once paired (lag {lag:.4g} s); "
            "give the unloaded run of the same trajectory, or widen --start/--end",
        )
    t = loaded.t[keep]
    paired_loaded = _cut(loaded, keep)
    paired_unloaded = _resampled(unloaded, t, lag)
    span = paired_loaded.q.max(axis=0) - paired_loaded.q.min(axis=0)
    mismatch = np.sqrt(np.mean((paired_loaded.q - paired_unloaded.q) ** 2, axis=0))
    alignment = Alignment(lag, onsets, (float(t[0]), float(t[-1])), mismatch, span, tolerance)
    _check_mismatch(unloaded, alignment)
    return paired_loaded, paired_unloaded, alignment


def _check_rates(loaded: JointLog, unloaded: JointLog) -> None:
    """Refuse runs whose sample steps differ by more than :data:`RATE_TOLERANCE`: the fit
    subtracts them sample for sample, after filtering each at its own rate."""
    mine, theirs = unloaded.dt, loaded.dt
    if abs(mine - theirs) <= RATE_TOLERANCE * theirs:
        return

    def rate(dt: float) -> str:
        return f"every {1000 * dt:.4g} ms ({1 / dt:.4g} Hz)"

    raise LogError(
        unloaded.path,
        f"the unloaded run is logged {rate(mine)}, the loaded run {loaded.path} {rate(theirs)}: "
        "the runs are paired sample for sample, so log both at the same rate",
    )


def _cut(log: JointLog, keep: np.ndarray) -> JointLog:
    qd = None if log.qd is None else log.qd[keep]
    qdd = None if log.qdd is None else log.qdd[keep]
    # replace, not a new JointLog: the skipped rows and warnings of the reading stay with it
    return dataclasses.replace(log, t=log.t[keep], q=log.q[keep], tau=log.tau[keep], qd=qd, qdd=qdd)


def _resampled(log: JointLog, t: FloatArray, lag: float) -> JointLog:
    """The log at times ``t + lag`` of its clock, stamped ``t`` (cubic splines)."""

    def at(values: FloatArray | None) -> FloatArray | None:
        if values is None:
            return None
        return np.asarray(CubicSpline(log.t, values, axis=0)(t + lag), dtype=np.float64)

    q, tau = at(log.q), at(log.tau)
    assert q is not None and tau is not None
    return dataclasses.replace(
        log, t=t, q=q, tau=tau, qd=at(log.qd), qdd=at(log.qdd), resampled=True
    )


def _check_mismatch(unloaded: JointLog, alignment: Alignment) -> None:
    k, ratio = alignment.worst()
    if ratio > alignment.tolerance:
        name, rms = unloaded.joint_names[k], float(alignment.rms_mismatch[k])
        raise PairingError(
            unloaded.path,
            f"not the same motion as the loaded run: once paired (lag {alignment.lag_s:.4g} s), "
            f"{name}'s positions differ by {rms:.3g} RMS, {100 * ratio:.2f} % of its range "
            f"(tolerance {100 * alignment.tolerance:g} %); give the unloaded run of the same "
            "trajectory, or raise --pair-tolerance",
            name,
            rms,
            ratio,
            alignment.tolerance,
        )


def alignment_warnings(alignments: list[Alignment], names: tuple[str, ...]) -> list[str]:
    """The :func:`near_tolerance_warning` of each pair that has one."""
    notes = (near_tolerance_warning(a, names) for a in alignments)
    return [note for note in notes if note is not None]


def near_tolerance_warning(alignment: Alignment, names: tuple[str, ...]) -> str | None:
    """A warning when the mismatch is above NEAR_TOLERANCE of the tolerance, else None."""
    k, ratio = alignment.worst()
    if ratio <= NEAR_TOLERANCE * alignment.tolerance:
        return None
    return (
        f"the paired runs' positions differ by {100 * ratio:.2f} % of {names[k]}'s range, near "
        f"the tolerance of {100 * alignment.tolerance:g} %: check that both runs are the same "
        "trajectory"
    )
