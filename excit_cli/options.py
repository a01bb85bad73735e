"""Numbers given on the command line: one policy for every option that takes them.

Comma-separated lists (``--from-pose``, ``--payload-com``, ``--payload-inertia``,
``--torque-scale``, ``--hold`` and its values, ``--methods``) refuse empty items (a doubled
or trailing comma is a typo, not a missing value) and values that are not finite numbers;
every message names the option and the item. Seeds are checked here too, and the names a
file puts into option text (:func:`option_name`), and so are the physical magnitudes
(:class:`Bound`): masses, lengths, inertias, noise, gains, rates, cutoffs are accepted within
ranges no robot leaves, so that nothing derived from them overflows or degenerates (a payload
of 1e300 kg looped inside LAPACK, one of 1e-300 kg broke the solver's start); docs/exit-codes.md
("Bounds") lists them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from excit_cli.errors import SettingsError
from excit_cli.yamlio import quote

MAX_SEED = 2**32 - 1


def option_name(value: object) -> str:
    """Why ``value`` cannot be a name inside an option's text ('' if it can).

    A cell config's ``hold`` and ``columns`` and a run record's ``hold`` become ``--hold`` and
    ``--columns`` texts, ``name=value`` items separated by commas: a name holding ',' or '='
    would be read as several items (``joint1=82,joint2`` as two holds). A line break or
    another control character would split a message or a CSV header; spaces at either end
    would be stripped.
    """
    if isinstance(value, str) and any(c in ",=" for c in value):
        return "',' and '=' separate the option's items"
    return printable_name(value)


def printable_name(value: object) -> str:
    """Why ``value`` cannot be a name in a message or a CSV header ('' if it can): not a
    non-empty text, a line break or another control character, spaces at either end."""
    if not isinstance(value, str) or not value.strip():
        return "expected a non-empty text"
    if not value.isprintable():
        return "it holds a line break or another control character"
    if value != value.strip():
        return "it starts or ends with a space"
    return ""


def parse_number(text: str, option: str, label: str) -> float:
    """One finite number of an option; ``label`` names the item in messages (a joint, 'x').

    Raises:
        SettingsError: empty, not a number, or not finite (nan, inf).
    """
    item = text.strip()
    if not item:
        raise SettingsError(f"{option}: {label} is empty")
    try:
        value = float(item)
    except ValueError:
        raise SettingsError(f"{option}: {label} = {quote(item)} is not a number") from None
    if not math.isfinite(value):
        raise SettingsError(f"{option}: {label} = {item} is not a finite number")
    return value


def empty_item(option: str, label: str) -> SettingsError:
    """The one refusal of an empty item in a comma-separated option."""
    return SettingsError(f"{option}: {label} is empty (a doubled or trailing comma?)")


def _label(k: int, names: Sequence[str] | None) -> str:
    return names[k] if names is not None and k < len(names) else f"item {k + 1}"


def split_items(text: str, option: str, names: Sequence[str] | None = None) -> list[str]:
    """``a,b,...`` to its items, stripped; ``names`` say what each item is, for the messages.

    Raises:
        SettingsError: an empty item (the first one, by its name or position).
    """
    items = [item.strip() for item in text.split(",")]
    for k, item in enumerate(items):
        if not item:
            raise empty_item(option, _label(k, names))
    return items


def parse_numbers(
    text: str, option: str, count: int | None = None, names: Sequence[str] | None = None
) -> list[float]:
    """``v1,v2,...`` to finite numbers.

    Args:
        count: how many numbers are expected (None: any number, at least one).
        names: what each item is (joints, 'x', 'y', 'z'), for the messages.

    Raises:
        SettingsError: a wrong count, an empty item, or an item that is not a finite number.
    """
    items = split_items(text, option, names)
    if count is not None and len(items) != count:
        listed = f" ({', '.join(names)})" if names else ""
        raise SettingsError(f"{option}: expected {count} numbers{listed}, got {len(items)}")
    return [parse_number(item, option, _label(k, names)) for k, item in enumerate(items)]


def check_seed(seed: int, option: str = "--seed") -> int:
    """A seed numpy takes, in the documented range 0..2^32 - 1.

    Raises:
        SettingsError: outside the range.
    """
    if not 0 <= seed <= MAX_SEED:
        raise SettingsError(f"{option} must be in 0..{MAX_SEED} (2^32 - 1), got {seed}")
    return seed


class Bound(NamedTuple):
    """The closed range a physical magnitude is accepted in, SI units.

    Attributes:
        low, high: the range [low, high].
        unit: its unit as messages show it ('kg', 'rad or m'; '' for a fraction or a count).
        above_low: ``low`` itself is refused too (a distance of 0 [m] bounds nothing).
    """

    low: float
    high: float
    unit: str = ""
    above_low: bool = False

    def check(self, value: float, option: str, label: str | None = None) -> float:
        """``value``, refused when outside the range or not finite.

        Args:
            label: the item of a list option ('x', a joint), named after the option.

        Raises:
            SettingsError: naming the option, the range with its unit, and the value.
        """
        low_ok = value > self.low if self.above_low else value >= self.low
        if math.isfinite(value) and low_ok and value <= self.high:
            return value
        what = option if label is None else f"{option}: {label}"
        unit = f" [{self.unit}]" if self.unit else ""
        span = (
            f"above {self.low:g} and at most {self.high:g}"
            if self.above_low
            else f"between {self.low:g} and {self.high:g}"
        )
        raise SettingsError(f"{what} must be {span}{unit}, got {value:g}")

    def check_all(self, values: Sequence[float], option: str, names: Sequence[str]) -> None:
        """Each of ``values`` (``names``: the items, for the message) within the range."""
        for k, value in enumerate(values):
            self.check(value, option, _label(k, names))


# The bounds below hold every robot arm and its logs with room to spare; past them an input is
# a typo or an attack, and the numbers derived from it (torques, squares in the regressor, the
# solver's scaling) stop being finite or meaningful.
# A payload: 1 g (below it a payload's torque is below any drive's resolution) to 10 t (the
# largest arms carry 2.3 t); its com within 10 m of its frame (the longest arms reach 4 m); its
# inertia entries up to 1e4 kg m^2 (10 t at 1 m).
PAYLOAD_MASS = Bound(1e-3, 1e4, "kg")
PAYLOAD_COM = Bound(-10.0, 10.0, "m")
PAYLOAD_INERTIA = Bound(-1e4, 1e4, "kg m^2")
COM_DISTANCE = Bound(0.0, 10.0, "m", above_low=True)
# Drive gains (N m or N per logged unit): from a current logged in mA on a small drive to a
# raw encoder-count scale, 1e-6 to 1e6.
GAIN = Bound(1e-6, 1e6)
# Simulated noise and field-log effects: a position noise std or resolution up to 1 rad (or
# m) is already no sensor; torque noise up to 10 times the RMS torque and a load friction up to
# 10 times the Coulomb friction bury any signal; logged velocities noisier than 100 rad/s
# (or m/s) are faster than any joint.
POSITION_NOISE = Bound(0.0, 1.0, "rad or m")
TORQUE_NOISE = Bound(0.0, 10.0)
VELOCITY_NOISE = Bound(0.0, 100.0, "rad/s or m/s")
LOAD_FRICTION = Bound(0.0, 10.0)
# Rates and filters: controllers log at 1 Hz to 100 kHz; a single run's low-pass cutoff at
# least 0.01 Hz (the fundamental of a 100 s motion: below it the filter removes the motion and
# the Butterworth design degenerates) and at most 1e5 Hz; a decimation up to 10 000 (100 kHz to
# 10 Hz).
RATE = Bound(1.0, 1e5, "Hz")
CUTOFF = Bound(0.01, 1e5, "Hz")
DECIMATION = Bound(1, 10_000)
# Tolerances of checks that refuse data contradicting the inputs: past these the check passes
# anything and is off (--pair-tolerance 1e300 paired any two runs). Paired runs may differ by
# at most a tenth of each joint's range RMS (two unrelated motions differ by about half of it;
# a tenth already passes a sinusoid shifted by 4.5 % of its period); a held joint may be logged
# at most 0.1 rad (5.7 deg) or 0.1 m from its hold (its gravity torque already turned by up to
# 10 %, sin 0.1).
PAIRING = Bound(0.0, 0.1, "fraction of each joint's range", above_low=True)
HOLD_DISTANCE = Bound(0.0, 0.1, "rad; m if prismatic", above_low=True)
HOLD_DISTANCE_DEG = Bound(0.0, round(math.degrees(0.1), 2), "deg; m if prismatic", above_low=True)
# lmi's prior weight w (identification.lmi.prior_scale): along the data's weakest seen direction
# the prior takes w / (1 + w) of the way to the URDF; at 1e3 the data keep a thousandth there, and
# past it the fit is the URDF whatever the log says (1e300 overflowed the solver's scaling).
PRIOR_WEIGHT = Bound(0.0, 1e3)
