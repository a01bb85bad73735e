"""Whole steps per period: the one rule for sample, output and logged sample periods.

A trajectory sampled (or a log averaged) period by period needs a whole number of samples per
period: a fractional remainder would slide the phase of later periods against the first one.
"""

from __future__ import annotations

import numpy as np

from excit_cli.errors import SettingsError

# A whole number of steps per period, to a relative tolerance. A step the user gives (sample or
# output period) misses a whole divisor only by float round-off (6 / 0.008 is 750 to 1e-16), so
# STEP_TOLERANCE is tight. A log's step is measured: the mean spacing of timestamps that were
# written as text, so the rounding of its first and last stamp divided by the log's length
# (1e-6 s over 20 s is 5e-8 relative) would fail the tight tolerance on a good log.
STEP_TOLERANCE = 1e-9
LOGGED_STEP_TOLERANCE = 1e-6
# A jittered clock's fitted step is only as exact as the line through its stamps (2 ms of
# jitter on 8 ms over 3,000 stamps: 3e-6 relative). A log whose samples per period miss a
# whole number by so little that its periods drift by under LOG_DRIFT of a sample over the
# whole log is periodic in that whole number: folding it on it costs nothing.
LOG_DRIFT = 0.05  # [samples]


def steps_per_period(period: float, step: float, tolerance: float = STEP_TOLERANCE) -> int | None:
    """Number of steps of ``step`` in ``period`` [s], or None if it is not a whole number.

    A naive ``period % step == 0`` rejects 6 / 0.008 (750 up to round-off), so the ratio is
    compared with its nearest integer to within ``tolerance`` relative.
    """
    ratio = period / step
    count = round(ratio)
    return int(count) if count >= 1 and abs(ratio - count) <= tolerance * ratio else None


def whole_count(period: float, step: float, what: str = "sample period") -> int:
    """Number of steps of ``step`` in ``period``, which must be a whole number.

    Raises:
        SettingsError: if the ratio is not a whole number (:func:`steps_per_period`) or the
            inputs are not positive.
    """
    if not (np.isfinite(period) and period > 0):
        raise SettingsError(f"the period must be a positive number of seconds, got {period}")
    if not (np.isfinite(step) and step > 0):
        raise SettingsError(f"the {what} must be a positive number of seconds, got {step}")
    count = steps_per_period(period, step)
    if count is None:
        article = "an" if what[0] in "aeiou" else "a"
        raise SettingsError(
            f"the {what} {step:g} s does not divide the period {period:g} s "
            f"({period / step:.6g} steps); choose {article} {what} that fits a whole number of "
            "times"
        )
    return count
