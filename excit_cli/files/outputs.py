"""Output files of ``excit optimize`` (formats in docs/files.md and docs/design.md).

Every file is first written into a staging folder inside the output directory and switched
into place as one set when all of them are complete (:mod:`excit_cli.files.outfolder`), so a failed
run leaves nothing half-written and the folder never mixes two runs.
"""

from __future__ import annotations

import csv
import io
import json
from decimal import Decimal
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import yaml

from excit_cli.arrays import FloatArray
from excit_cli.budgets import CHUNK_ROWS
from excit_cli.domain.limits import JointLimits
from excit_cli.errors import ConfigError, SettingsError
from excit_cli.trajectory.constraints import Margins
from excit_cli.trajectory.fourier import (
    FourierCoefficients,
    check_harmonics_cap,
    check_period,
)
from excit_cli.trajectory.moves import RestToRest
from excit_cli.trajectory.sampling import whole_count
from excit_cli.yamlio import is_number, quote, read_yaml

COEFFICIENTS_SCHEMA = "excit.coefficients/1"
REPORT_SCHEMA = "excit.report/1"


def write_trajectory_csv(
    f: TextIO,
    coeffs: FourierCoefficients,
    joint_names: tuple[str, ...],
    output_period: float,
    cycles: int,
) -> None:
    """Write the trajectory.csv format (see :func:`trajectory_csv`) in chunks of rows."""
    total = whole_count(coeffs.period, output_period, "output period") * cycles
    f.write(motion_header(joint_names))
    for first in range(0, total, CHUNK_ROWS):
        j = np.arange(first, min(first + CHUNK_ROWS, total))
        t = np.asarray(output_period * j, dtype=np.float64)
        write_motion_rows(f, t, *coeffs.evaluate(t), step=output_period)


def trajectory_csv(
    coeffs: FourierCoefficients, joint_names: tuple[str, ...], output_period: float, cycles: int
) -> str:
    """CSV text: header t, then q_<joint>, qd_<joint>, qdd_<joint> per joint; SI, %.17g."""
    buf = io.StringIO()
    write_trajectory_csv(buf, coeffs, joint_names, output_period, cycles)
    return buf.getvalue()


def motion_header(joint_names: tuple[str, ...]) -> str:
    """Header line of the trajectory.csv format."""
    return ",".join(["t"] + [f"{p}_{j}" for j in joint_names for p in ("q", "qd", "qdd")]) + "\n"


def time_format(step: float | None, t: FloatArray) -> str:
    """The printf format of a t column of multiples of ``step`` [s]: its decimals, no more.

    t = j * step carries the round-off of the product (0.001 * 17999 prints as
    17.998999999999999 at 17 digits); the decimals of ``step`` as written (0.001: 3) plus the
    integer digits of the largest t give exactly the decimal j * step. Without a step, 17 digits.
    """
    if step is None or len(t) == 0:
        return "%.17g"
    decimals = max(0, -int(Decimal(repr(float(step))).as_tuple().exponent))
    whole = len(str(int(abs(float(np.max(np.abs(t)))))))
    return f"%.{min(17, whole + decimals)}g"


def write_motion_rows(
    f: TextIO,
    t: FloatArray,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    step: float | None = None,
) -> None:
    """Rows of a motion (q, qd, qdd each (n_joints, rows)) in the trajectory.csv format.

    With ``step`` [s] (t a multiple of it) t is written to the step's decimals, else 17 digits.
    """
    columns = [t]
    for k in range(len(q)):
        columns += [q[k], qd[k], qdd[k]]
    fmt = [time_format(step, t)] + ["%.17g"] * (len(columns) - 1)
    np.savetxt(f, np.column_stack(columns), fmt=fmt, delimiter=",")


def write_move_csv(
    f: TextIO, move: RestToRest, joint_names: tuple[str, ...], step: float, block: int = CHUNK_ROWS
) -> None:
    """Write a rest-to-rest move sampled at ``step`` [s] in the trajectory.csv format, ``block``
    rows at a time (approach.csv, retreat.csv: text as :func:`motion_csv` writes it)."""
    f.write(motion_header(joint_names))
    for rows in move.blocks(step, block):
        write_motion_rows(f, *rows, step=step)


def motion_csv(
    t: FloatArray,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    joint_names: tuple[str, ...],
    step: float | None = None,
) -> str:
    """Rows of a motion (q, qd, qdd each (n_joints, rows)) in the trajectory.csv format."""
    buf = io.StringIO()
    buf.write(motion_header(joint_names))
    write_motion_rows(buf, t, q, qd, qdd, step)
    return buf.getvalue()


def coefficients_document(
    coeffs: FourierCoefficients, limits: JointLimits, run: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The coefficients file as a mapping (SI units throughout).

    Args:
        run: the run's settings (:func:`excit_cli.files.run_record.run_document`), written
            last as ``run``; None writes none.
    """
    joints: dict[str, Any] = {}
    for k, name in enumerate(limits.joint_names):
        if limits.fixed[k]:
            joints[name] = {"fixed": float(coeffs.q0[k])}
        else:
            joints[name] = {
                "a": [float(v) for v in coeffs.a[k]],
                "b": [float(v) for v in coeffs.b[k]],
                "q0": float(coeffs.q0[k]),
                "qd0": float(coeffs.qd0[k]),
                "qdd0": float(coeffs.qdd0[k]),
            }
    return {
        "schema": COEFFICIENTS_SCHEMA,
        "units": {
            "period": "s",
            "omega": "rad/s",
            "a": "rad/s (m/s for prismatic joints)",
            "b": "rad/s (m/s for prismatic joints)",
            "q0": "rad (m)",
            "qd0": "rad/s (m/s)",
            "qdd0": "rad/s^2 (m/s^2)",
            "fixed": "rad (m)",
        },
        "period": float(coeffs.period),
        "omega": float(coeffs.omega),
        "harmonics": coeffs.harmonics,
        "joints": joints,
    } | ({"run": run} if run is not None else {})


def coefficients_yaml(
    coeffs: FourierCoefficients, limits: JointLimits, run: dict[str, Any] | None = None
) -> str:
    # PyYAML writes floats with repr(), which round-trips exactly.
    return yaml.safe_dump(
        coefficients_document(coeffs, limits, run), sort_keys=False, default_flow_style=None
    )


def margins_table(margins: Margins, limits: JointLimits) -> list[dict[str, Any]]:
    """One row per moving joint and quantity, in the limits file's units."""
    rows = []
    scale = limits.display_scale()[limits.moving]
    for i, name in enumerate(margins.joint_names):
        k = limits.joint_names.index(name)
        units = limits.unit_names(k)
        s = scale[i]
        entries = (
            (
                "position",
                units[0],
                None,
                margins.pos_um[i],
                margins.pos_lm[i],
                margins.q_min[i],
                margins.q_max[i],
            ),
            (
                "velocity",
                units[1],
                margins.vel_start[i],
                margins.vel_um[i],
                margins.vel_lm[i],
                -margins.qd_max[i],
                margins.qd_max[i],
            ),
            (
                "acceleration",
                units[2],
                margins.acc_start[i],
                margins.acc_um[i],
                margins.acc_lm[i],
                -margins.qdd_max[i],
                margins.qdd_max[i],
            ),
        )
        for quantity, unit, start, um, lm, lo, hi in entries:
            rows.append(
                {
                    "joint": name,
                    "quantity": quantity,
                    "unit": unit,
                    "at_t0": None if start is None else float(start * s),
                    "lower_bound": float(lo * s),
                    "upper_bound": float(hi * s),
                    "UM": float(um * s),
                    "LM": float(lm * s),
                }
            )
    return rows


def margins_csv(margins: Margins, limits: JointLimits) -> str:
    rows = margins_table(margins, limits)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(v) for k, v in row.items()})
    return buf.getvalue()


def _cell(value: Any) -> Any:
    """A margins.csv cell: floats to 10 digits, no value (position at t=0) empty."""
    if value is None:
        return ""
    return f"{value:.10g}" if isinstance(value, float) else value


def report_json(report: dict[str, Any]) -> str:
    return json.dumps(report, indent=2, allow_nan=False, default=_json_default) + "\n"


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot serialise {type(value).__name__}")


def finite_or_none(value: float) -> float | None:
    """JSON has no inf or NaN."""
    return float(value) if np.isfinite(value) else None


def read_coefficients(path: Path, joint_names: tuple[str, ...]) -> FourierCoefficients:
    """Read a coefficients.yaml for a robot with these joints (in this order).

    Joints given as ``{fixed: value}`` get a = b = 0 and q0 = value.

    Raises:
        ConfigError: malformed file, wrong schema, missing or unknown joints, bad shapes.
    """
    period, harmonics, joints = _coefficients_header(path, read_yaml(path), joint_names)
    n = len(joint_names)
    a, b = np.zeros((n, harmonics)), np.zeros((n, harmonics))
    q0, qd0, qdd0 = np.zeros(n), np.zeros(n), np.zeros(n)
    for k, name in enumerate(joint_names):
        entry = joints[name]
        if isinstance(entry, dict) and "fixed" in entry and len(entry) > 1:
            others = ", ".join(str(x) for x in entry if x != "fixed")[:60]
            raise ConfigError(
                path, f"joints.{name}: a fixed joint takes no other keys (got {others})"
            )
        try:
            _numbers_only(entry)
            if "fixed" in entry:
                q0[k] = float(entry["fixed"])
                continue
            for key, row in (("a", a[k]), ("b", b[k])):
                values = np.asarray(entry[key], dtype=float)
                if values.shape != (harmonics,):  # a single value would fill the whole row
                    raise ValueError(f"{key} has shape {values.shape}")
                row[:] = values
            q0[k], qd0[k], qdd0[k] = float(entry["q0"]), float(entry["qd0"]), float(entry["qdd0"])
            if not all(np.all(np.isfinite(v)) for v in (a[k], b[k], q0[k], qd0[k], qdd0[k])):
                raise ValueError("every value must be a finite number")
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(
                path,
                f"joints.{name}: expected a, b ({harmonics} values each), q0, qd0, qdd0 "
                f"or fixed ({type(exc).__name__}: {exc})",
            ) from exc
    for key, values in (("a", a), ("b", b), ("q0", q0), ("qd0", qd0), ("qdd0", qdd0)):
        _check_size(path, key, values, joint_names)
    return FourierCoefficients(a, b, q0, qd0, qdd0, period)


# As a limits file's positions and bounds (files.limit_values): no joint is farther than 1e6
# rad (or m) or faster than 1e6 rad/s; within it, q, qd, qdd and the torques of every
# trajectory a period and harmonics allow stay finite (1e308 in ``a`` overflowed them).
MAX_COEFFICIENT = 1e6


def _check_size(path: Path, key: str, values: FloatArray, joint_names: tuple[str, ...]) -> None:
    """Refuse a coefficient beyond MAX_COEFFICIENT in size (values: (n,) or (n, L))."""
    big = np.abs(values) > MAX_COEFFICIENT
    if np.any(big):
        k = int(np.nonzero(big)[0][0])
        value = float(values[big][0])
        raise ConfigError(
            path,
            f"joints.{joint_names[k]}: {key} {value:g} is beyond +-{MAX_COEFFICIENT:g} (rad, "
            "rad/s, rad/s^2, or m for a prismatic joint): no joint moves that far or fast",
        )


_JOINT_KEYS = ("a", "b", "q0", "qd0", "qdd0")


def _numbers_only(entry: Any) -> None:
    """A joint entry's keys are its coefficients' and its values numbers, not texts (float()
    would read '0.5' as 0.5) nor booleans.

    Raises:
        TypeError: not a mapping, a value that is no number.
        ValueError: a key that is no coefficient (it would be ignored).
    """
    if not isinstance(entry, dict):
        raise TypeError(f"a {type(entry).__name__}, not a mapping")
    for key, value in entry.items():
        if key not in (*_JOINT_KEYS, "fixed"):
            raise ValueError(f"unknown key {quote(key)}")
        for item in value if isinstance(value, list) else [value]:
            if isinstance(item, bool) or not isinstance(item, int | float):
                raise TypeError(f"{key} holds {quote(item)}, not a number")
            if not is_number(item):
                raise ValueError("every value must be a finite number")


# omega is written as repr(2 pi / period), which reads back to the bit; the tolerance lets a
# file edited by hand at 10 significant digits through and no player-visible speed error.
OMEGA_RTOL = 1e-9


def _check_omega(path: Path, raw: Any, period: float) -> None:
    """Refuse an ``omega`` [rad/s] that is not 2 pi / ``period`` [s] within OMEGA_RTOL.

    A player may take either key for the speed: the two must say the same.
    """
    expected = 2.0 * np.pi / period
    try:
        if isinstance(raw, bool) or not isinstance(raw, int | float):
            raise TypeError("not a number")  # float() would read the text '1.05'
        omega = float(raw)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(path, f"omega: expected a number [rad/s], got {raw!r:.40}") from None
    if not abs(omega - expected) <= OMEGA_RTOL * expected:  # NaN fails too
        faster = omega / expected - 1.0
        how = f"{100 * abs(faster):.3g} % {'faster' if faster > 0 else 'slower'}"
        if not (np.isfinite(omega) and omega > 0):
            how = "backwards or not at all"
        raise ConfigError(
            path,
            f"omega {omega:.10g} rad/s disagrees with period {period:.10g} s (2 pi / period = "
            f"{expected:.10g} rad/s): a player using omega would run {how}; make them agree "
            "or leave omega out",
        )


def _coefficients_header(
    path: Path, data: Any, joint_names: tuple[str, ...]
) -> tuple[float, int, dict[Any, Any]]:
    """The period [s], the harmonics and the joints mapping (one entry per robot joint)."""
    if not isinstance(data, dict) or data.get("schema") != COEFFICIENTS_SCHEMA:
        raise ConfigError(path, f"not a coefficients file (expected schema: {COEFFICIENTS_SCHEMA})")
    try:
        raw_period = data["period"]
        if isinstance(raw_period, bool) or not isinstance(raw_period, int | float):
            raise ConfigError(path, f"period: expected a number [s], got {quote(raw_period)}")
        period = float(raw_period)
        raw_harmonics = data["harmonics"]
        harmonics = int(raw_harmonics)
        joints = data["joints"]
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(path, f"missing or invalid key {exc}") from exc
    if isinstance(raw_harmonics, bool) or harmonics != raw_harmonics:  # 4.7 is not 4
        raise ConfigError(path, f"harmonics: expected a whole number, got {raw_harmonics!r:.40}")
    try:  # before any allocation: harmonics sizes the arrays
        check_period(period)
        check_harmonics_cap(harmonics)
    except SettingsError as exc:
        raise ConfigError(path, str(exc)) from exc
    if harmonics < 1:
        raise ConfigError(path, f"the number of harmonics must be at least 1, got {harmonics}")
    if "omega" in data:
        _check_omega(path, data["omega"], period)
    if not isinstance(joints, dict):
        raise ConfigError(path, "joints: expected a mapping")
    unknown = sorted(set(map(str, joints)) - set(joint_names))
    missing = [j for j in joint_names if j not in joints]
    if unknown or missing:
        detail = (
            f"unknown joint(s) {', '.join(unknown)}"
            if unknown
            else (f"no entry for joint(s) {', '.join(missing)}")
        )
        raise ConfigError(path, f"{detail}; the robot's joints are {', '.join(joint_names)}")
    return period, harmonics, joints
