"""Joint limits for an excitation task (paper Tables I and XIII), read from YAML.

File format (docs/files.md, "Files and units"; docs/design.md, "Files, units and exit codes")::

    schema: excit.limits/1        # optional
    units: deg                    # deg or rad; revolute joints only, prismatic are always m
    joints:
      joint1: {fixed: 82}                                   # held still (Table XIII)
      joint3: {position: [160, 200], velocity: 230, acceleration: [-780, 780]}

Velocity and acceleration are a bound or a symmetric interval. Everything is converted to SI
here; the rest of the code never sees degrees.

Accepted ranges (SI: rad or m, per s, per s^2): velocity and acceleration bounds in
[1e-6, 1e6], positions within +-1e6 and position intervals at least 1e-6 wide. No robot has
limits outside these, and inside them every quantity the regressor builds (qd^2, qdd, their
products with link parameters) and cond(H_b) stay far from float64's 1e-308..1e308, where a
bound of 1e-300 gave a cond of 1e303 and a bound of 1e308 an overflow.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.domain.limits import JointLimits
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import ConfigError, SettingsError
from excit_cli.files.limit_values import (
    MAX_POSITION,
    bound,
    number,
    position_interval,
    reject_unknown,
)
from excit_cli.options import parse_number, split_items
from excit_cli.yamlio import is_number, quote, read_yaml

_TOP_KEYS = ("schema", "units", "joints")
_MOVING_KEYS = ("position", "velocity", "acceleration")
_UNITS = ("deg", "rad")
SCHEMA = "excit.limits/1"


def load_limits(
    path: str | Path, robot: Robot, hold: dict[str, float] | None = None
) -> JointLimits:
    """Read a limits YAML and check it against the robot.

    Args:
        hold: joints to hold still at these values (file units), as if the file said
            ``{fixed: value}``: for joints the file leaves out (a gripper's fingers).

    Raises:
        ConfigError: malformed file, unknown keys, missing or unknown joints, non-numeric or
            inconsistent values, held values outside the URDF limits, mimic joints that move.
    """
    path = Path(path)
    data = read_yaml(path)
    return parse_limits(data, robot, path, hold)


# --hold: its text ``joint=value,...``, or typed (a cell config's, a run record's mapping)
HoldSpec = str | Mapping[str, float]


def parse_hold(text: HoldSpec) -> dict[str, float]:
    """``joint=value,joint=value`` (the ``--hold`` option) to a mapping; a mapping (a cell
    config's, a run record's, an API caller's) is taken as it is, its values checked as numbers
    (a text such as '82' is refused, never read as one).

    Raises:
        SettingsError: an empty item, malformed text, a value that is not a finite number, a
            joint twice.
    """
    if not isinstance(text, str):
        return _typed_hold(text)
    out: dict[str, float] = {}
    for part in split_items(text, "--hold"):
        name, sep, value = part.partition("=")
        if not sep or not name.strip():
            raise SettingsError(
                f"--hold: expected joint=value pairs separated by commas, got {quote(part)}"
            )
        if name.strip() in out:
            raise SettingsError(f"--hold: {quote(name.strip())} is given twice")
        out[name.strip()] = parse_number(value, "--hold", name.strip())
    return out


def _typed_hold(hold: Mapping[str, float]) -> dict[str, float]:
    out: dict[str, float] = {}
    for name, value in hold.items():
        if not isinstance(name, str) or not name:
            raise SettingsError(f"hold: {quote(name)} is not a joint name")
        if not is_number(value):
            raise SettingsError(f"hold: {name} = {quote(value)} is not a finite number")
        out[name] = float(value)
    return out


def parse_limits(
    data: Any, robot: Robot, path: Path | None = None, hold: dict[str, float] | None = None
) -> JointLimits:
    """Check a parsed limits document against the robot (see :func:`load_limits`)."""
    where: Any = path if path is not None else "limits"
    if not isinstance(data, dict):
        raise ConfigError(where, "expected a mapping with keys 'units' and 'joints'")
    units, joints = _document(where, _with_hold(where, data, hold))
    _check_joint_names(where, joints, robot)
    n = robot.n_joints
    prismatic = robot.is_prismatic()
    to_si = np.where(prismatic, 1.0, math.pi / 180.0 if units == "deg" else 1.0)
    fixed = np.zeros(n, dtype=bool)
    fixed_value = np.full(n, np.nan)
    q_min, q_max = np.zeros(n), np.zeros(n)
    qd_max, qdd_max = np.zeros(n), np.zeros(n)
    notes: list[str] = []
    for k, name in enumerate(robot.joint_names):
        entry = joints[name]
        if not isinstance(entry, dict):
            raise ConfigError(
                where,
                f"joints.{name}: expected a mapping such as {{fixed: 0}} or "
                "{position: [lo, hi], velocity: v, acceleration: a}",
            )
        unit = "m" if prismatic[k] else units
        if "fixed" in entry:
            fixed[k] = True
            fixed_value[k] = q_min[k] = q_max[k] = _held(where, entry, robot, k, to_si[k], unit)
            continue
        bounds = _moving(where, entry, robot, k, to_si[k], unit, notes)
        q_min[k], q_max[k], qd_max[k], qdd_max[k] = bounds
    if fixed.all():
        raise ConfigError(where, "every joint is held fixed; at least one joint must move")
    _check_mimics(where, robot, fixed_value, fixed, to_si, units)
    return JointLimits(
        joint_names=robot.joint_names,
        fixed=fixed,
        fixed_value=fixed_value,
        q_min=q_min,
        q_max=q_max,
        qd_max=qd_max,
        qdd_max=qdd_max,
        units=units,
        prismatic=prismatic,
        path=path,
        warnings=tuple(notes),
    )


def _with_hold(where: Any, data: dict[Any, Any], hold: dict[str, float] | None) -> Any:
    """The document with ``--hold`` joints added as ``{fixed: value}`` entries."""
    if not hold or not isinstance(data.get("joints"), dict):
        return data
    listed = [j for j in hold if j in data["joints"]]
    if listed:
        raise SettingsError(
            f"--hold: {quote(listed[0])} has an entry in {where}; --hold is only for joints "
            "the limits file leaves out (edit its entry to {fixed: value} to hold it)"
        )
    return {**data, "joints": {**data["joints"], **{j: {"fixed": v} for j, v in hold.items()}}}


def _document(where: Any, data: dict[Any, Any]) -> tuple[str, dict[Any, Any]]:
    """The units and the joints mapping of a document whose top level is checked.

    A mapping with none of the keys is another kind of file: said without quoting it (a
    --limits naming some other file must not print its contents).
    """
    if not any(key in data for key in _TOP_KEYS):
        raise ConfigError(where, f"not a limits file (expected keys {', '.join(_TOP_KEYS)})")
    reject_unknown(where, data, _TOP_KEYS, "top-level key")
    schema = data.get("schema", SCHEMA)
    if schema != SCHEMA:
        raise ConfigError(where, f"schema: {quote(schema)} is not supported; valid: {SCHEMA}")
    units = data.get("units", "rad")
    if not isinstance(units, str) or units not in _UNITS:
        raise ConfigError(where, f"units: {quote(units)} is not one of {', '.join(_UNITS)}")
    joints = data.get("joints")
    if not isinstance(joints, dict) or not joints:
        raise ConfigError(where, "joints: expected a mapping from joint name to its bounds")
    return units, joints


def _check_joint_names(where: Any, joints: dict[Any, Any], robot: Robot) -> None:
    """Every joint of the file is in the URDF, and every URDF joint is in the file."""
    unknown = [str(j) for j in joints if j not in robot.joint_names]
    if unknown:
        close = difflib.get_close_matches(unknown[0], robot.joint_names, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise ConfigError(
            where,
            f"joint {quote(unknown[0])} is not in the URDF{hint}; its joints are: "
            + ", ".join(robot.joint_names),
        )
    missing = [j for j in robot.joint_names if j not in joints]
    if missing:
        raise ConfigError(
            where,
            "no bounds for joint(s) " + ", ".join(missing) + "; give each a position/velocity/"
            "acceleration entry or hold it still with {fixed: value} (or --hold joint=value)",
        )


def _held(
    where: Any, entry: dict[Any, Any], robot: Robot, k: int, to_si: float, unit: str
) -> float:
    """The position [rad or m] of a ``{fixed: value}`` joint, inside its URDF limits."""
    key = f"joints.{robot.joint_names[k]}"
    if len(entry) != 1:
        others = ", ".join(str(x) for x in entry if x != "fixed")[:60]
        raise ConfigError(where, f"{key}: a fixed joint takes no other keys (got {others})")
    most = MAX_POSITION / to_si
    shown = number(where, f"{key}.fixed", entry["fixed"], unit, (-most, most))
    value = shown * to_si
    if robot.is_locked()[k] and abs(value - robot.lower[k]) > 1e-12:
        raise ConfigError(where, f"{key}.fixed: {shown} {unit}; " + _locked(robot, k, to_si, unit))
    if not robot.lower[k] - 1e-12 <= value <= robot.upper[k] + 1e-12:
        raise ConfigError(
            where,
            f"{key}.fixed: {shown:g} {unit} is outside the URDF limits "
            f"[{robot.lower[k] / to_si:.6g}, {robot.upper[k] / to_si:.6g}] {unit}",
        )
    return value


def _moving(
    where: Any,
    entry: dict[Any, Any],
    robot: Robot,
    k: int,
    to_si: float,
    unit: str,
    notes: list[str],
) -> tuple[float, float, float, float]:
    """(q_min, q_max, qd_max, qdd_max) of a moving joint, SI, the URDF's bounds winning.

    Bounds narrowed to the URDF's are said in ``notes``.
    """
    name = robot.joint_names[k]
    key = f"joints.{name}"
    if robot.is_locked()[k]:
        raise ConfigError(where, f"{key}: " + _locked(robot, k, to_si, unit))
    if name in robot.mimic:
        raise ConfigError(
            where,
            f"{key}: '{name}' is a URDF mimic joint of '{robot.mimic[name][0]}'; moving mimic "
            "joints is not supported, hold it with {fixed: value}",
        )
    reject_unknown(where, entry, _MOVING_KEYS, f"key of {key}")
    for required in _MOVING_KEYS:
        if required not in entry:
            raise ConfigError(where, f"{key}: missing '{required}'")
    lo, hi = position_interval(where, f"{key}.position", entry["position"], unit, to_si)
    if lo < robot.lower[k] or hi > robot.upper[k]:
        new_lo, new_hi = max(lo, robot.lower[k]), min(hi, robot.upper[k])
        if not new_lo < new_hi:
            raise ConfigError(
                where,
                f"{key}.position: the interval does not overlap the URDF limits "
                f"[{robot.lower[k] / to_si:.6g}, {robot.upper[k] / to_si:.6g}] {unit}",
            )
        notes.append(
            f"{key}.position is wider than the URDF limits; using the intersection "
            f"[{new_lo / to_si:.6g}, {new_hi / to_si:.6g}] {unit} (the URDF wins)"
        )
        lo, hi = new_lo, new_hi
    vel, note = bound(where, f"{key}.velocity", entry["velocity"], unit + "/s", to_si)
    notes.extend(note)
    vel *= to_si
    if vel > robot.velocity_limit[k]:
        notes.append(
            f"{key}.velocity {vel / to_si:.6g} {unit}/s exceeds the URDF velocity limit; "
            f"using {robot.velocity_limit[k] / to_si:.6g} {unit}/s (the URDF wins)"
        )
        vel = robot.velocity_limit[k]
    acc, note = bound(where, f"{key}.acceleration", entry["acceleration"], unit + "/s^2", to_si)
    notes.extend(note)
    return lo, hi, vel, acc * to_si


def _check_mimics(
    where: Any,
    robot: Robot,
    fixed_value: FloatArray,
    fixed: NDArray[np.bool_],
    to_si: FloatArray,
    units: str,
) -> None:
    """A URDF mimic joint is held at its master's held value times its multiplier plus offset."""
    prismatic = robot.is_prismatic()
    for name, (master, multiplier, offset) in robot.mimic.items():
        k, m = robot.index(name), robot.index(master)
        if not fixed[m]:
            raise ConfigError(
                where,
                f"joints.{master}: '{name}' mimics it in the URDF, so it cannot move while its "
                "mimic is held; hold both with {fixed: value}",
            )
        expected = multiplier * fixed_value[m] + offset
        if abs(fixed_value[k] - expected) > 1e-9 * max(1.0, abs(expected)):
            unit = "m" if prismatic[k] else units
            raise ConfigError(
                where,
                f"joints.{name}.fixed: the URDF makes it mimic {master} ({multiplier:g} x "
                f"{master} + {offset:g}), so it must be held at {expected / to_si[k]:.6g} {unit}",
            )


def _locked(robot: Robot, k: int, to_si: float, unit: str) -> str:
    """Why a joint the URDF locks (lower == upper) must be held at that value.

    Only said of a joint the limits file lists, so its entry is the place to hold it (--hold
    is for joints the file leaves out).
    """
    name, value = robot.joint_names[k], repr(float(robot.lower[k] / to_si))
    return (
        f"the URDF locks '{name}' at {value} {unit} (lower = upper); hold it there with "
        f"{{fixed: {value}}}"
    )
