"""A log's clock: the sample period fitted to the stamps, and the uniform grid it gives.

Controllers sample at a fixed rate, but their stamps jitter (the instant a sample is taken or
stamped varies by microseconds) and a row may be missing (a dropped sample, a damaged row
skipped). The sample period is then the slope of the line through the stamps against the
samples' indices (least squares): each stamp's index counts the nominal steps since the first
one (each step rounded to whole median steps, so a missing row is a step of two), so neither
a gap nor the jitter biases it, and its error falls as N^-1.5 (a 500 Hz log of 15,000 rows
with 20 us uniform jitter: about 1e-8 of the step), where the median step is off by about
1e-4 of it (docs/design.md, "Jittered clocks").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from excit_cli.arrays import FloatArray, IndexArray
from excit_cli.domain.logs import MIN_ROWS
from excit_cli.errors import LogError

# A sample spacing varying by more than this fraction of the sample period is controller
# jitter: index-based processing (period averaging, central differences) would then mix up
# phases, so the signals are resampled onto a uniform grid.
RESAMPLE_JITTER = 0.01
# Stamps within this fraction of a step of the ideal grid differ only by the round-off of
# writing them out; they are replaced by the exact grid so that dt is exact downstream.
SNAP_JITTER = 1e-6
# A resampled grid holds at most this many samples per row read (memory stays bounded by the
# file's size: only the spacing of irregular stamps, not one stamp, decides the grid's size).
RESAMPLE_BUDGET = 2


@dataclass(frozen=True)
class Clock:
    """The line through a log's stamps.

    Attributes:
        start: the line at index 0, the first sample's nominal instant [s].
        step: the sample period [s], the line's slope.
        step_std: its standard error [s] (0 for stamps exactly on a line).
        index: (N,) each stamp's sample index, 0 for the first (a missing row skips one).
    """

    start: float
    step: float
    step_std: float
    index: IndexArray


# A step within this of a half-integer number of median steps cannot be counted on its own:
# two neighbours jittered in opposite directions by a quarter step each make 1.5 steps.
AMBIGUOUS_STEP = 0.15
PHASE_GAIN = 0.05  # how fast the tracked phase follows each stamp (tracking_index)


def fit_clock(t: FloatArray) -> Clock:
    """The sample period of increasing stamps ``t`` (N,) [s], N >= 2: a line through them."""
    steps = np.diff(t)
    median = float(np.median(steps))
    ratio = steps / median
    if np.any(np.abs(ratio - np.floor(ratio) - 0.5) < AMBIGUOUS_STEP):
        index = tracking_index(t, median)
    else:
        index = np.concatenate([[0], np.cumsum(np.maximum(np.rint(ratio), 1))]).astype(np.intp)
    k = index - index.mean()
    centred = t - t.mean()
    kk = float(k @ k)
    step = float(k @ centred) / kk
    residual = centred - step * k
    dof = max(t.shape[0] - 2, 1)
    start = float(t.mean() - step * index.mean())
    return Clock(start, step, math.sqrt(float(residual @ residual) / dof / kk), index)


def tracking_index(t: FloatArray, step: float) -> IndexArray:
    """(N,) each stamp's sample index, counted against a tracked phase, not the last stamp.

    Counting each step on its own (rounded to whole steps) miscounts a step of 1.5 (a stamp
    late by a quarter step after one early by as much) as two, and every later index is then
    one off: the line's slope was 0.045 % off on a 125 Hz log with 2 ms of jitter. Here the
    nominal instant of the last sample is tracked, moved by a fraction PHASE_GAIN of each
    stamp's deviation (so it averages the jitter out), and each stamp counts the whole steps
    from it: right while the jitter stays below half a step.
    """
    index = np.zeros(t.shape[0], dtype=np.intp)
    phase, k = float(t[0]), 0
    for i in range(1, t.shape[0]):
        count = max(round((float(t[i]) - phase) / step), 1)
        k += count
        phase += count * step
        phase += PHASE_GAIN * (float(t[i]) - phase)
        index[i] = k
    return index


def uniform(
    path: Path, t: FloatArray, blocks: dict[str, FloatArray]
) -> tuple[FloatArray, dict[str, FloatArray], bool]:
    """The signals on a uniform grid of the clock's step, and whether they were resampled.

    Positions and logged derivatives are smooth, so a cubic spline keeps them to O(dt^4);
    torques carry sensor noise that a spline would ring on, so they are interpolated linearly
    (on stamps jittered by 1 % of a step, each grid instant lies within 1 % of a step of one
    sample, so the noise is all but unchanged; docs/design.md, "Jittered clocks").
    """
    clock = fit_clock(t)
    h = clock.step
    steps = np.diff(t)
    if np.max(np.abs(steps - h)) > RESAMPLE_JITTER * h:
        grid = _grid(t, clock)
        count = grid.shape[0]
        if count < MIN_ROWS:
            raise LogError(
                path, f"only {count} samples remain after resampling; at least {MIN_ROWS} needed"
            )
        budget = RESAMPLE_BUDGET * t.shape[0]
        if count > budget:
            raise LogError(
                path,
                f"resampling the irregular time stamps onto a uniform grid of the fitted step "
                f"{h:g} s would make {count} samples from {t.shape[0]} rows (the budget is "
                f"{RESAMPLE_BUDGET} x the rows, {budget}); check the logger's clock, or cut "
                "a regular stretch with --start/--end",
            )
        out = {}
        for name, values in blocks.items():
            if name == "tau":
                out[name] = _linear(grid, t, values)
            else:
                out[name] = CubicSpline(t, values, axis=0)(grid)
        return grid, out, True
    # a step the stamps hold (the median) gives the exact grid t[0] + k (t[1] - t[0])
    median = float(np.median(steps))
    ideal = t[0] + median * np.arange(t.shape[0])
    if np.max(np.abs(t - ideal)) < SNAP_JITTER * median:
        t = ideal
    return t, blocks, False  # the arrays are read_log's own: no copy


def _grid(t: FloatArray, clock: Clock) -> FloatArray:
    """The nominal sample instants of jittered stamps (the line's, so no row is lost at the
    ends), or, when the stamps stray from the line by half a step at either end (a rate
    that varies), the grid of the fitted step from the first stamp."""
    h, last = clock.step, int(clock.index[-1])
    line = clock.start + h * np.arange(last + 1)
    if abs(line[0] - t[0]) <= h / 2 and abs(line[-1] - t[-1]) <= h / 2:
        return line
    # 1e-9 steps of slack so that a last stamp at the grid up to round-off is kept.
    return t[0] + h * np.arange(math.floor((t[-1] - t[0]) / h + 1e-9) + 1)


def _linear(grid: FloatArray, t: FloatArray, values: FloatArray) -> FloatArray:
    """(M, n) ``values`` (N, n) at stamps ``t`` interpolated linearly at ``grid`` (M,),
    extrapolated from the two end samples for a grid instant just outside the stamps."""
    i = np.clip(np.searchsorted(t, grid) - 1, 0, t.shape[0] - 2)
    w = ((grid - t[i]) / (t[i + 1] - t[i]))[:, None]
    return np.asarray(values[i] * (1.0 - w) + values[i + 1] * w, dtype=np.float64)
