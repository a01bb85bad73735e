"""The classical base-parameter set: which standard columns of the regressor stay independent.

cond(H_b) depends on which columns are kept, so the set must be deterministic. It is found by
a QR decomposition *without* pivoting of the regressor at random states, over Khalil's column
order: for every joint XX, XY, XZ, YZ, ZZ, MX, MY, then its drive columns (Ia, fv, fc, fo);
after all joints, every joint's YY, MZ, M. A column is kept when its R diagonal is above a
relative tolerance; the dropped ones regroup into the kept ones (a kept parameter with others
grouped into it gets the suffix 'R', as in 'ZZ1R'). On co605 this gives the paper's 52.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.domain.limits import JointLimits
from excit_cli.dynamics.regressor import INERTIAL, DriveModel, body_regressor, standard_names
from excit_cli.dynamics.robot import Robot

# Fixed so that the same task always yields the same base set (and hence the same cond).
BASE_SEED = 20250101
_FIRST = ("XX", "XY", "XZ", "YZ", "ZZ", "MX", "MY")
_LAST = ("YY", "MZ", "M")
# A column is independent of the ones before it if the part of it they do not explain is
# above this fraction of its norm; exact dependencies leave ~1e-15.
_RELATIVE_TOL = 1e-8


@dataclass(frozen=True)
class BaseParameters:
    """A base-parameter set of a standard parameter vector.

    Attributes:
        columns: (n_base,) indices of the kept standard columns, in Khalil order.
        names: (n_base,) base-parameter names ('ZZ1R', 'XY2', 'fv3', ...).
        regroup: (n_base, n_std) K with x_base = K @ x_standard and Y @ x = Y[:, columns] @
            x_base for every state the task allows.
        standard_names: (n_std,) names of the standard parameters.
    """

    columns: NDArray[np.intp]
    names: tuple[str, ...]
    regroup: FloatArray
    standard_names: tuple[str, ...]

    @property
    def n_base(self) -> int:
        return len(self.columns)


def khalil_order(n_joints: int, drives: DriveModel) -> NDArray[np.intp]:
    """Permutation of the standard columns into Khalil's grouping order."""
    per_joint = INERTIAL + drives.drive_names()
    width = len(per_joint)
    order: list[int] = []
    for j in range(n_joints):
        order += [j * width + per_joint.index(p) for p in _FIRST + drives.drive_names()]
    for j in range(n_joints):
        order += [j * width + per_joint.index(p) for p in _LAST]
    return np.array(order, dtype=np.intp)


def random_task_states(
    limits: JointLimits, n_samples: int, rng: np.random.Generator
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Random states the task allows: moving joints inside their bounds, fixed joints still.

    Returns:
        q, qd, qdd, each (n_samples, n_joints), SI.
    """
    n = len(limits.joint_names)
    u = rng.uniform(size=(3, n_samples, n))
    q = limits.q_min + u[0] * (limits.q_max - limits.q_min)
    qd = (2.0 * u[1] - 1.0) * limits.qd_max
    qdd = (2.0 * u[2] - 1.0) * limits.qdd_max
    fixed = limits.fixed
    q[:, fixed] = limits.fixed_value[fixed]
    qd[:, fixed] = 0.0
    qdd[:, fixed] = 0.0
    return q, qd, qdd


def select_base_parameters(
    robot: Robot, limits: JointLimits, drives: DriveModel, n_samples: int | None = None
) -> BaseParameters:
    """Find the base-parameter set of the body model for a task (its fixed joints matter).

    Args:
        n_samples: random states used; default 40 per joint (at least 200).
    """
    rng = np.random.default_rng(BASE_SEED)
    n = robot.n_joints
    n_samples = n_samples or max(200, 40 * n)
    q, qd, qdd = random_task_states(limits, n_samples, rng)
    full = body_regressor(robot, q, qd, qdd, drives)
    return base_from_regressor(full[:, limits.moving, :].reshape(-1, full.shape[2]), n, drives)


def base_from_regressor(rows: FloatArray, n_joints: int, drives: DriveModel) -> BaseParameters:
    """Base parameters of a stacked regressor (rows, n_std) by unpivoted QR in Khalil order."""
    order = khalil_order(n_joints, drives)
    w = rows[:, order]
    if not np.all(np.isfinite(w)):  # numpy's QR, unlike scipy's, would return NaN silently
        raise ValueError("internal error: the regressor has non-finite entries")
    norms = np.linalg.norm(w, axis=0)
    r = np.linalg.qr(w, mode="r")
    diag = np.abs(np.diag(r))
    scale = norms.max()
    keep = (diag > _RELATIVE_TOL * norms) & (norms > 1e-12 * scale)
    kept, dropped = order[keep], order[~keep]
    names_std = standard_names(n_joints, drives)
    beta: FloatArray = np.zeros((len(kept), len(dropped)))
    if len(dropped):
        beta = np.asarray(
            np.linalg.lstsq(rows[:, kept], rows[:, dropped], rcond=None)[0], dtype=np.float64
        )
        beta[np.abs(beta) < 1e-9] = 0.0
    regroup = np.zeros((len(kept), rows.shape[1]))
    regroup[np.arange(len(kept)), kept] = 1.0
    regroup[:, dropped] = beta
    names = tuple(
        names_std[c] + ("R" if np.any(beta[i] != 0.0) else "") for i, c in enumerate(kept)
    )
    return BaseParameters(kept, names, regroup, names_std)
