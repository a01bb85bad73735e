"""``excit check``: margins of any trajectory file against a limits file.

A ``coefficients.yaml`` is checked in continuous time (the exact extrema of its trigonometric
polynomials); a trajectory CSV (``t, q_<joint>, qd_<joint>, qdd_<joint>``, SI) only at its rows,
which is all a sampled file can tell.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from excit_cli.errors import LogError
from excit_cli.files.limits import JointLimits
from excit_cli.files.outputs import read_coefficients
from excit_cli.trajectory.constraints import BOUND_TOL, START_TOL, Margins, margins

FloatArray = NDArray[np.float64]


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
        coeffs = read_coefficients(path, limits.joint_names)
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
                    f"{name}: held at {coeffs.q0[k]:.6g} instead of "
                    f"{limits.fixed_value[k]:.6g} (SI)"
                )
        return CheckResult(margins(coeffs, limits), True, tuple(held))
    return _check_csv(path, limits)


def _check_csv(path: Path, limits: JointLimits) -> CheckResult:
    try:
        with path.open(newline="") as f:
            rows = list(csv.reader(f))
    except OSError as exc:
        raise LogError(path, f"cannot read the file ({exc.strerror})") from exc
    if len(rows) < 2:
        raise LogError(path, "expected a header and at least one row")
    header = [h.strip() for h in rows[0]]
    names = limits.joint_names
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
    result = Margins(
        joint_names=tuple(names[k] for k in idx),
        pos_um=limits.q_max[idx] - q[:, idx].max(axis=0),
        pos_lm=q[:, idx].min(axis=0) - limits.q_min[idx],
        vel_um=limits.qd_max[idx] - qd[:, idx].max(axis=0),
        vel_lm=qd[:, idx].min(axis=0) + limits.qd_max[idx],
        acc_um=limits.qdd_max[idx] - qdd[:, idx].max(axis=0),
        acc_lm=qdd[:, idx].min(axis=0) + limits.qdd_max[idx],
        vel_start=qd[0, idx],
        acc_start=qdd[0, idx],
        q_max=limits.q_max[idx],
        q_min=limits.q_min[idx],
        qd_max=limits.qd_max[idx],
        qdd_max=limits.qdd_max[idx],
    )
    return CheckResult(result, False, tuple(held))


TOLERANCES = {
    "position": f"{BOUND_TOL:g} of the range",
    "velocity_acceleration": f"{BOUND_TOL:g} of the bound",
    "start": f"{START_TOL:g} of the bound",
}
