"""``excit check``: margins of any trajectory file against a limits file.

A ``coefficients.yaml`` is checked in continuous time (the exact extrema of its trigonometric
polynomials); a trajectory CSV (``t, q_<joint>, qd_<joint>, qdd_<joint>``, SI) at its rows and
between them: a player may follow its positions or its velocities, so both are checked. The
differences of rows are bounds too (mean value theorem: a motion through q_i, q_i+1 reaches
|q_i+1 - q_i| / h somewhere between, and qd likewise), and a table whose positions are not the
integral of its velocities is refused (:func:`columns_disagree`, rule in docs/design.md).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.domain.limits import JointLimits
from excit_cli.errors import LogError
from excit_cli.events import Events
from excit_cli.files.limits import HoldSpec
from excit_cli.files.outputs import margins_table, read_coefficients
from excit_cli.regular import require_regular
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
    require_regular(path, LogError)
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

    t, q, qd, qdd = table[:, col["t"]], signal("q"), signal("qd"), signal("qdd")
    h = np.diff(t)
    if not np.all(h > 0):
        line = int(np.flatnonzero(~(h > 0))[0]) + 3  # the second of the two rows; 1 = header
        raise LogError(path, f"t must increase from row to row; line {line} does not")
    disagreement = columns_disagree(t, q, qd, qdd, limits)
    if disagreement is not None:
        raise LogError(path, disagreement)
    idx = limits.moving
    held = []
    for k in np.flatnonzero(limits.fixed):
        if np.any(np.abs(q[:, k] - limits.fixed_value[k]) > 1e-9 * max(1.0, abs(q[0, k]))) or (
            np.any(qd[:, k] != 0)
        ):
            held.append(f"{names[k]}: held by the limits but moves in the trajectory")
    # velocities and accelerations: the columns, and the differences of rows between them
    slope, qd_slope = np.diff(q, axis=0) / h[:, None], np.diff(qd, axis=0) / h[:, None]
    vel, acc = np.vstack([qd, slope])[:, idx], np.vstack([qdd, qd_slope])[:, idx]
    result = Margins.from_extrema(
        limits,
        [q[:, idx].max(axis=0), vel.max(axis=0), acc.max(axis=0)],
        [q[:, idx].min(axis=0), vel.min(axis=0), acc.min(axis=0)],
        qd[0, idx],
        qdd[0, idx],
    )
    return CheckResult(result, False, tuple(held))


def columns_disagree(
    t: FloatArray, q: FloatArray, qd: FloatArray, qdd: FloatArray, limits: JointLimits
) -> str | None:
    """Why the positions are not the integral of the velocities, or None if they are.

    Between rows i and i+1 (h = t_i+1 - t_i) the trapezoid h (qd_i + qd_i+1) / 2 differs from
    the true q_i+1 - q_i by at most L h^2 / 4 for a velocity of Lipschitz constant L (its worst
    case is a tent). L is the largest of the joint's acceleration bound, its qdd column and
    its velocity differences |qd_i+1 - qd_i| / h, so a table a real motion could produce is
    never refused, whatever its margins; 1e-9 (1 + |q|) more covers the written digits.

    Args:
        t: (N,) increasing times [s]; q, qd, qdd: (N, n) [SI].
    """
    if len(t) < 2:
        return None
    h = np.diff(t)[:, None]
    step = np.diff(q, axis=0)
    integral = h * (qd[1:] + qd[:-1]) / 2
    lipschitz = np.maximum(
        limits.qdd_max,
        np.maximum(np.abs(qdd).max(axis=0), (np.abs(np.diff(qd, axis=0)) / h).max(axis=0)),
    )
    tol = lipschitz * h**2 / 4 + 1e-9 * (1 + np.maximum(np.abs(q[1:]), np.abs(q[:-1])))
    excess = np.abs(step - integral) - tol
    excess[:, limits.fixed] = -np.inf  # held joints are compared with their value
    i, k = np.unravel_index(int(np.argmax(excess)), excess.shape)
    if not excess[i, k] > 0:
        return None
    name = limits.joint_names[k]
    return (
        f"q_{name} and qd_{name} disagree between t = {t[i]:.10g} and {t[i + 1]:.10g} s: the "
        f"positions move {step[i, k]:.6g}, the velocities integrate to {integral[i, k]:.6g} "
        f"(tolerance {tol[i, k]:.3g}, SI); a player following one column would not follow "
        "the other: write positions that are the integral of the velocities"
    )


def _check_header(path: Path, header: list[str], names: tuple[str, ...]) -> None:
    """Refuse a trajectory CSV without q, qd and qdd columns for every joint."""
    wanted = ["t"] + [f"{p}_{j}" for j in names for p in ("q", "qd", "qdd")]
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


@dataclass(frozen=True)
class CheckRequest:
    """Everything ``excit check`` is asked to do.

    Attributes:
        trajectory: a coefficients.yaml (checked in continuous time) or a trajectory CSV
            (checked at its rows and between them).
        robot: a shipped robot's name (ignored when ``urdf`` is given; default co605).
        urdf: a URDF path; needs ``limits``.
        limits: a limits YAML; defaults to the robot's config for ``model``.
        model: 'body' or 'payload': which shipped limits are the default.
        hold: ``joint=value,...`` for joints the limits leave out (limits file units).
    """

    trajectory: Path
    robot: str | None = None
    urdf: Path | None = None
    limits: Path | None = None
    model: str = "body"
    hold: HoldSpec | None = None


@dataclass(frozen=True)
class CheckOutcome:
    """A checked trajectory file; nothing is written.

    Attributes:
        result: its margins and the held joints that move.
        limits: the joint limits it was checked against.
        trajectory: the file checked.
    """

    result: CheckResult
    limits: JointLimits
    trajectory: Path

    @property
    def ok(self) -> bool:
        """Every margin is non-negative and every held joint held (else ``excit check`` exits 3)."""
        return self.result.ok

    def document(self) -> dict[str, Any]:
        """The ``excit check --json`` document (schema excit.check/1)."""
        return {
            "schema": CHECK_SCHEMA,
            "file": str(self.trajectory),
            "limits": str(self.limits.path),
            "continuous_time": self.result.continuous,
            "ok": self.result.ok,
            "tolerances": TOLERANCES,
            "violations": self.result.violations(),
            "margins": margins_table(self.result.margins, self.limits),
        }


def run_check(request: CheckRequest, events: Events | None = None) -> CheckOutcome:
    """Load the robot and limits and check the trajectory file against them.

    Args:
        events: the shape of every command; a check tells none (its findings are the outcome).

    Raises:
        ExcitError: a bad robot, limits or trajectory file (robot errors name the default).
    """
    from excit_cli.inputs import default_named, resolve_inputs

    robot, urdf = request.robot, request.urdf
    _, limits = resolve_inputs(robot, urdf, request.limits, request.model, request.hold)
    with default_named(robot, urdf):
        return CheckOutcome(check_file(request.trajectory, limits), limits, request.trajectory)
