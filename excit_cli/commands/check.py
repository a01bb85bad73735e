"""``excit check``: margins of any trajectory file against a limits file.

A ``coefficients.yaml`` is checked in continuous time (the exact extrema of its trigonometric
polynomials); a trajectory CSV (``t, q_<joint>, qd_<joint>, qdd_<joint>``, SI) only at its rows,
which is all a sampled file can tell.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.errors import LogError
from excit_cli.files.limits import JointLimits
from excit_cli.files.outputs import margins_table, read_coefficients
from excit_cli.trajectory.constraints import BOUND_TOL, START_TOL, Margins, margins
from excit_cli.trajectory.fourier import FourierCoefficients


@dataclass(frozen=True)
class CheckResult:
    """Margins of a trajectory file.

    Attributes:
        margins: per moving joint, SI.
        continuous: True when checked in continuous time (coefficients), False for samples.
        fixed_violations: held joints that move or sit away from their value.
    """

    margins: Margins
    continuous: bool
    fixed_violations: tuple[str, ...]

    def violations(self) -> list[str]:
        return self.margins.violations() + list(self.fixed_violations)

    @property
    def ok(self) -> bool:
        return not self.violations()


def check_file(path: Path, limits: JointLimits) -> CheckResult:
    """Check a coefficients.yaml (continuous time) or a trajectory CSV (its rows).

    Raises:
        ExcitError: unreadable or malformed file.
    """
    if path.suffix.lower() in (".yaml", ".yml"):
        return check_coefficients(read_coefficients(path, limits.joint_names), limits)
    return _check_csv(path, limits)


def check_coefficients(coeffs: FourierCoefficients, limits: JointLimits) -> CheckResult:
    """Check coefficients already read (continuous time), and that held joints stay held."""
    held = []
    for k in np.flatnonzero(limits.fixed):
        name = limits.joint_names[k]
        if (
            np.any(coeffs.a[k] != 0)
            or np.any(coeffs.b[k] != 0)
            or coeffs.qd0[k] != 0
            or (coeffs.qdd0[k] != 0)
        ):
            held.append(f"{name}: held by the limits but moves in the trajectory")
        elif abs(coeffs.q0[k] - limits.fixed_value[k]) > 1e-9 * max(1.0, abs(coeffs.q0[k])):
            held.append(
                f"{name}: held at {coeffs.q0[k]:.6g} instead of {limits.fixed_value[k]:.6g} (SI)"
            )
    return CheckResult(margins(coeffs, limits), True, tuple(held))


def _check_csv(path: Path, limits: JointLimits) -> CheckResult:
    try:
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            rows = [row for _, row in zip(range(2), reader, strict=False)]
            if len(rows) < 2:
                raise LogError(path, "expected a header and at least one row")
            header = [h.strip() for h in rows[0]]
            _check_header(path, header, limits.joint_names)  # before the other rows are read
            rows += reader
    except OSError as exc:
        raise LogError(path, f"cannot read the file ({exc.strerror})") from exc
    except UnicodeDecodeError as exc:
        raise LogError(
            path, f"cannot read the file (not UTF-8 text: {exc.reason}); give a UTF-8 CSV file"
        ) from exc
    except csv.Error as exc:
        raise LogError(
            path,
            f"line {reader.line_num} cannot be split into fields ({exc}); write one row per line",
        ) from exc
    names = limits.joint_names
    try:
        table = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=float)
    except ValueError as exc:
        raise LogError(path, f"non-numeric value ({exc})") from exc
    if table.ndim != 2 or table.shape[1] != len(header) or not np.all(np.isfinite(table)):
        raise LogError(path, "every row needs a finite number in every column")
    col = {h: i for i, h in enumerate(header)}

    def signal(prefix: str) -> FloatArray:
        return np.column_stack([table[:, col[f"{prefix}_{j}"]] for j in names])

    q, qd, qdd = signal("q"), signal("qd"), signal("qdd")
    idx = limits.moving
    held = []
    for k in np.flatnonzero(limits.fixed):
        if np.any(np.abs(q[:, k] - limits.fixed_value[k]) > 1e-9 * max(1.0, abs(q[0, k]))) or (
            np.any(qd[:, k] != 0)
        ):
            held.append(f"{names[k]}: held by the limits but moves in the trajectory")
    result = Margins.from_extrema(
        limits,
        [s[:, idx].max(axis=0) for s in (q, qd, qdd)],
        [s[:, idx].min(axis=0) for s in (q, qd, qdd)],
        qd[0, idx],
        qdd[0, idx],
    )
    return CheckResult(result, False, tuple(held))


def _check_header(path: Path, header: list[str], names: tuple[str, ...]) -> None:
    """Refuse a trajectory CSV without q, qd and qdd columns for every joint."""
    wanted = [f"{p}_{j}" for j in names for p in ("q", "qd", "qdd")]
    missing = [c for c in wanted if c not in header]
    if missing:
        raise LogError(
            path,
            "missing column(s) "
            + ", ".join(missing[:6])
            + (" ..." if len(missing) > 6 else "")
            + "; a trajectory CSV has q_<joint>, qd_<joint>, qdd_<joint> per joint",
        )


TOLERANCES = {
    "position": f"{BOUND_TOL:g} of the range",
    "velocity_acceleration": f"{BOUND_TOL:g} of the bound",
    "start": f"{START_TOL:g} of the bound",
}

CHECK_SCHEMA = "excit.check/1"


def run_check(
    trajectory: Path,
    robot: str | None,
    urdf: Path | None,
    limits: Path | None,
    model: str | None = None,
    hold: str | None = None,
) -> tuple[CheckResult, JointLimits]:
    """Load the robot and limits (``--robot``, ``--urdf``, ``--limits``...) and check a file.

    Raises:
        ExcitError: a bad robot, limits or trajectory file (robot errors name the default).
    """
    from excit_cli.inputs import default_named, resolve_inputs

    _, joint_limits = resolve_inputs(robot, urdf, limits, model or "body", hold)
    with default_named(robot, urdf):
        return check_file(trajectory, joint_limits), joint_limits


def check_document(result: CheckResult, trajectory: Path, limits: JointLimits) -> dict[str, Any]:
    """The ``excit check --json`` document (schema excit.check/1) of a checked file."""
    return {
        "schema": CHECK_SCHEMA,
        "file": str(trajectory),
        "limits": str(limits.path),
        "continuous_time": result.continuous,
        "ok": result.ok,
        "tolerances": TOLERANCES,
        "violations": result.violations(),
        "margins": margins_table(result.margins, limits),
    }
