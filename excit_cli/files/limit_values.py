"""One value of a limits YAML entry: numbers, intervals and bounds, file units to SI.

The accepted ranges are those of :mod:`excit_cli.files.limits` (its docstring says why):
every value is compared in the file's units before any conversion, so a huge YAML integer is
refused instead of overflowing.
"""

from __future__ import annotations

import difflib
import math
from typing import Any

from excit_cli.errors import ConfigError
from excit_cli.yamlio import quote

MAX_POSITION = 1e6  # [rad or m]
MIN_WIDTH = 1e-6  # narrowest position interval [rad or m]
BOUND_RANGE = (1e-6, 1e6)  # velocity [rad/s or m/s] and acceleration [rad/s^2 or m/s^2] bounds


def reject_unknown(where: Any, mapping: dict[Any, Any], valid: tuple[str, ...], what: str) -> None:
    """Refuse a key not in ``valid``, naming the closest valid one."""
    for key in mapping:
        if key not in valid:
            close = difflib.get_close_matches(str(key), valid, n=1)
            hint = f"did you mean '{close[0]}'?" if close else f"valid: {', '.join(valid)}"
            raise ConfigError(where, f"unknown {what} {quote(key)} ({hint})")


def raw_number(where: Any, key: str, value: Any) -> int | float:
    """A finite YAML number as read (an int may be far beyond float range)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(where, f"{key}: expected a number, got {quote(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(where, f"{key}: expected a finite number, got {quote(value)}")
    return value


def number(where: Any, key: str, value: Any, unit: str, accepted: tuple[float, float]) -> float:
    """A finite number within ``accepted`` (file units), compared before any conversion."""
    raw = raw_number(where, key, value)
    low, high = float(accepted[0]), float(accepted[1])  # numpy scalars overflow on big ints
    if not low <= raw <= high:  # exact for ints of any size, so no overflow here
        raise ConfigError(
            where,
            f"{key}: {quote(raw)} {unit} is outside the accepted range [{low:.6g}, {high:.6g}] "
            f"{unit}",
        )
    return float(raw)


def interval(where: Any, key: str, value: Any, unit: str, most: float) -> tuple[float, float]:
    """An interval [min, max] (file units) with both ends within +-``most``."""
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ConfigError(where, f"{key}: expected an interval [min, max], got {quote(value)}")
    lo, hi = (number(where, key, v, unit, (-most, most)) for v in value)
    if not lo < hi:
        raise ConfigError(where, f"{key}: min {lo:g} must be below max {hi:g}")
    return lo, hi


def position_interval(
    where: Any, key: str, value: Any, unit: str, to_si: float
) -> tuple[float, float]:
    """A position interval [min, max] in file units to SI."""
    lo, hi = interval(where, key, value, unit, MAX_POSITION / to_si)
    if (hi - lo) * to_si < MIN_WIDTH:
        raise ConfigError(
            where,
            f"{key}: [{lo:.10g}, {hi:.10g}] {unit} is narrower than the accepted "
            f"{MIN_WIDTH / to_si:.6g} {unit}; hold the joint with {{fixed: value}} instead",
        )
    return lo * to_si, hi * to_si


def bound(where: Any, key: str, value: Any, unit: str, to_si: float) -> tuple[float, list[str]]:
    """A symmetric bound given as a scalar or an interval [-v, v] (in file units)."""
    notes: list[str] = []
    accepted = (BOUND_RANGE[0] / to_si, BOUND_RANGE[1] / to_si)
    if isinstance(value, list | tuple):
        lo, hi = interval(where, key, value, unit, accepted[1])
        if not lo < 0 < hi:
            raise ConfigError(where, f"{key}: the interval [{lo:g}, {hi:g}] must contain 0")
        bound = number(where, key, min(-lo, hi), unit, accepted)
        if -lo != hi:
            notes.append(
                f"{key}: [{lo:g}, {hi:g}] is not symmetric; narrowed to "
                f"[{-bound:g}, {bound:g}] {unit}"
            )
        return bound, notes
    raw = raw_number(where, key, value)
    if not raw > 0:
        raise ConfigError(where, f"{key}: the bound must be positive, got {quote(raw)}")
    return number(where, key, raw, unit, accepted), notes
