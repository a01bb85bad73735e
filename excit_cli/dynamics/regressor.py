"""The body-model regressor: joint torques are linear in the standard dynamic parameters.

For every joint j the standard parameter vector holds, in this order:

- 10 inertial parameters of body j in pinocchio's order [M, MX, MY, MZ, XX, XY, YY, XZ, YZ, ZZ]
  (mass [kg], first moment [kg m], inertia about the joint frame origin [kg m^2]);
- Ia: rotor inertia reflected to the joint (armature) [kg m^2 or kg], column qdd_j;
- fv: viscous friction [N m s/rad or N s/m], column qd_j;
- fc: Coulomb friction [N m or N], column sign(qd_j) with a dead zone;
- fo: a constant torque offset [N m or N] (optional, off by default).

tau = Y(q, qd, qdd) @ x, with Y from pinocchio's joint-torque regressor plus the drive columns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from excit_cli.dynamics.newton_euler import (
    BatchedRegressor,
    Workspace,
    body_coefficients,
    body_columns,
    in_chunks,
    scratch,
)
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import ShapeError

FloatArray = NDArray[np.float64]

INERTIAL = ("M", "MX", "MY", "MZ", "XX", "XY", "YY", "XZ", "YZ", "ZZ")
# |qd| below this counts as standing still for the Coulomb column: at t = T_f the velocity is
# zero by construction, and sign() of its round-off would flip whole rows.
COULOMB_DEAD_ZONE = 1e-9


@dataclass(frozen=True)
class DriveModel:
    """Which drive columns the body model has, besides the 10 inertial ones per joint.

    Attributes:
        armature: rotor inertia column (qdd) per joint; on by default.
        friction: viscous (qd) and Coulomb (sign qd) columns per joint; on by default.
        offset: constant-offset column per joint; off by default.
    """

    armature: bool = True
    friction: bool = True
    offset: bool = False

    def drive_names(self) -> tuple[str, ...]:
        names: list[str] = []
        if self.armature:
            names.append("Ia")
        if self.friction:
            names += ["fv", "fc"]
        if self.offset:
            names.append("fo")
        return tuple(names)

    def per_joint(self) -> int:
        return len(INERTIAL) + len(self.drive_names())


def standard_names(n_joints: int, drives: DriveModel) -> tuple[str, ...]:
    """Names of the standard parameters, e.g. 'XX2' or 'fv1' (joints numbered from 1)."""
    per_joint = INERTIAL + drives.drive_names()
    return tuple(f"{p}{j + 1}" for j in range(n_joints) for p in per_joint)


def coulomb_sign(qd: FloatArray) -> FloatArray:
    """sign(qd) with a dead zone of COULOMB_DEAD_ZONE around zero."""
    return np.where(np.abs(qd) < COULOMB_DEAD_ZONE, 0.0, np.sign(qd))


def drive_columns(qd: FloatArray, qdd: FloatArray, drives: DriveModel) -> FloatArray:
    """Per-joint drive regressor entries.

    Args:
        qd, qdd: (N, n) joint velocities and accelerations.

    Returns:
        (N, n, n_drive) values; entry [s, j, c] multiplies drive parameter c of joint j in
        the torque of joint j (the drive columns are diagonal across joints).
    """
    parts = []
    if drives.armature:
        parts.append(qdd)
    if drives.friction:
        parts += [qd, coulomb_sign(qd)]
    if drives.offset:
        parts.append(np.ones_like(qd))
    if not parts:
        return np.zeros((*qd.shape, 0))
    return np.stack(parts, axis=-1)


def body_regressor(
    robot: Robot, q: FloatArray, qd: FloatArray, qdd: FloatArray, drives: DriveModel
) -> FloatArray:
    """Joint-torque regressor of the body model at N states, one pinocchio call per state.

    Args:
        q, qd, qdd: (N, n) joint positions [rad or m], velocities, accelerations (SI).
        drives: which drive columns to append.

    Returns:
        (N, n, n * drives.per_joint()) regressor; tau[s] = Y[s] @ x_standard.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n = robot.n_joints
    for name, arr in (("q", q), ("qd", qd), ("qdd", qdd)):
        if np.shape(arr) != q.shape or q.shape[1] != n:
            raise ShapeError(f"body_regressor {name}", f"(N, {n})", np.shape(arr))
    qd = np.asarray(qd, dtype=float)
    qdd = np.asarray(qdd, dtype=float)
    return assemble(inertial_regressor(robot, q, qd, qdd), drive_columns(qd, qdd, drives))


def inertial_regressor(
    robot: Robot, q: FloatArray, qd: FloatArray, qdd: FloatArray, data: Any = None
) -> FloatArray:
    """Pinocchio's joint-torque regressor at N states, (N, n, 10 n).

    One C++ call per state (about 3 us each): the reference the batched numpy pass of
    :mod:`excit_cli.dynamics.newton_euler` is tested against (H_b itself is filled by that pass).
    """
    import pinocchio as pin

    model = robot.model
    data = data if data is not None else model.createData()
    n_samples, n = q.shape
    out = np.empty((n_samples, n, 10 * n))
    q_pin = robot.pin_configuration(q.T).T
    regressor = pin.computeJointTorqueRegressor
    for s in range(n_samples):
        out[s] = regressor(model, data, q_pin[s], qd[s], qdd[s])
    return out


@dataclass(frozen=True)
class BodyBlock:
    """Where one body's base columns go in H_b^T.

    Attributes:
        body: the body (joint index).
        columns: its parameter columns 0..9 that are base columns.
        at: (len(columns),) their positions in H_b.
        ancestors: (k,) positions, in the body's ancestor list, of the ancestors with a row.
        rows: (k,) those ancestors' positions in the plan's rows.
        direct: every ancestor in the kernel (held joints are not ancestors there) has a
            row, in the same order, and the body's columns are consecutive: its values go
            straight into H_b^T.
    """

    body: int
    columns: tuple[int, ...]
    at: NDArray[np.intp]
    ancestors: NDArray[np.intp]
    rows: NDArray[np.intp]
    direct: bool


@dataclass(frozen=True)
class ObservationPlan:
    """How to fill H_b's base columns straight from the batched regressor and the drives.

    Attributes:
        robot: the robot.
        rows: (n_rows,) joints whose torques are rows of H_b (the moving joints).
        blocks: the bodies with base columns, and where they go.
        drive_at: (n_drive,) positions in H_b of drive base columns.
        drive_row: (n_drive,) the row (index into ``rows``) each drive column lives in.
        drive_joint: (n_drive,) its joint.
        drive_kind: (n_drive,) 'Ia', 'fv', 'fc' or 'fo'.
        n_base: number of columns.
        kernel: the batched Newton-Euler regressor of the robot.
        order: (n_base,) H_b's columns in the order they are filled: bodies from the last
            to the first, each body's inertial columns then its joint's drive columns. A
            joint's torque only depends on the bodies it carries, so in this order every row
            of H_b is zero past a leading block (``leading``): the Gram matrix is the sum of
            one small product per joint, about half the work of the full product.
        leading: (n_rows,) length of each joint row's leading block.
        ``at`` of the blocks and ``drive_at`` are positions in ``order``.
    """

    robot: Robot
    rows: NDArray[np.intp]
    blocks: tuple[BodyBlock, ...]
    drive_at: NDArray[np.intp]
    drive_row: NDArray[np.intp]
    drive_joint: NDArray[np.intp]
    drive_kind: tuple[str, ...]
    n_base: int
    kernel: BatchedRegressor
    order: NDArray[np.intp]
    leading: NDArray[np.intp]

    @classmethod
    def build(
        cls,
        robot: Robot,
        rows: NDArray[np.intp],
        columns: NDArray[np.intp],
        drives: DriveModel,
        held: dict[int, float] | None = None,
    ) -> ObservationPlan:
        """Plan for standard-parameter ``columns`` (e.g. a base set) and torque ``rows``.

        Args:
            held: joints (without a row) held still at these values [rad or m]; their
                constant transforms are folded in (see :class:`BatchedRegressor`), so the
                states passed later must have them there, at rest.
        """
        width = drives.per_joint()
        names = drives.drive_names()
        if held and set(held) & {int(r) for r in rows}:
            raise ValueError("a held joint cannot have a torque row")
        kernel = BatchedRegressor.from_robot(robot, held)
        ancestors = kernel.ancestors()
        row_of = {int(j): r for r, j in enumerate(rows)}
        inertial: dict[int, list[tuple[int, int]]] = {}
        drive_at, drive_row, drive_joint, drive_kind = [], [], [], []
        for pos, col in enumerate(columns):
            joint, local = divmod(int(col), width)
            if local < 10:
                inertial.setdefault(joint, []).append((local, pos))
            elif joint in row_of:  # a drive of a joint without a row is a zero column
                drive_at.append(pos)
                drive_row.append(row_of[joint])
                drive_joint.append(joint)
                drive_kind.append(names[local - 10])
        ints = lambda v: np.asarray(v, dtype=np.intp)  # noqa: E731
        # Within a body, inertia columns first: one contraction over angular components only.
        key = {p: (-body, 0, c < 4, p) for body, cols in inertial.items() for c, p in cols}
        key.update({p: (-j, 1, False, p) for p, j in zip(drive_at, drive_joint, strict=True)})
        key.update({p: (1, 2, False, p) for p in range(len(columns)) if p not in key})  # zeros
        order = ints(sorted(range(len(columns)), key=key.__getitem__))
        filled_at = np.argsort(order)  # position in ``order`` of each H_b column
        blocks = []
        leading = np.zeros(len(rows), dtype=np.intp)
        for body, cols in sorted(inertial.items()):
            cols.sort(key=lambda cp: key[cp[1]])  # in the order they are filled
            kept = [(k, row_of[j]) for k, j in enumerate(ancestors[body]) if j in row_of]
            at = filled_at[[p for _, p in cols]]
            in_rows = [r for _, r in kept]
            direct = (
                len(kept) == len(ancestors[body])
                and in_rows == list(range(len(kept)))
                and at[-1] + 1 - at[0] == at.size
            )
            block = BodyBlock(
                body,
                tuple(c for c, _ in cols),
                at,
                ints([k for k, _ in kept]),
                ints(in_rows),
                direct,
            )
            blocks.append(block)
            leading[block.rows] = np.maximum(leading[block.rows], block.at.max() + 1)
        drive_filled = filled_at[ints(drive_at)]
        for at, row in zip(drive_filled, drive_row, strict=True):
            leading[row] = max(leading[row], at + 1)
        return cls(
            robot,
            ints(rows),
            tuple(blocks),
            drive_filled,
            ints(drive_row),
            ints(drive_joint),
            tuple(drive_kind),
            len(columns),
            kernel,
            order,
            leading,
        )

    def _fill(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray, work: Workspace | None
    ) -> FloatArray:
        """H_b^T with its rows in ``order``, (n_base, n_rows, N)."""
        n_samples = q.shape[0]
        motion = self.kernel.motion(q, qd, qdd, work)
        coefficients = body_coefficients(motion.vel, motion.acc, work)
        # Every call writes the same entries, so a kept buffer's other entries stay zero.
        out = scratch(work, "stacked", (self.n_base, len(self.rows), n_samples))
        for block in self.blocks:
            twist = motion.twists[block.body]
            if block.direct:
                dest = out[block.at[0] : block.at[-1] + 1, : block.rows.size]
                body_columns(coefficients[block.body], twist, block.columns, dest)
            else:
                values = body_columns(coefficients[block.body], twist, block.columns)
                out[block.at[:, None], block.rows[None, :]] = values[:, block.ancestors]
        drive: dict[str, FloatArray] = {}
        for pos, row, joint, kind in zip(
            self.drive_at, self.drive_row, self.drive_joint, self.drive_kind, strict=True
        ):
            if kind not in drive:
                drive[kind] = _drive_value(kind, qd, qdd)
            out[pos, row] = drive[kind][:, joint]
        return out

    def stacked(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray, work: Workspace | None = None
    ) -> FloatArray:
        """H_b^T at N states, its columns joint-major: (n_base, n_rows, N).

        Its Gram matrix, condition number and R factor are those of H_b (eq. 3): the rows of
        H_b are only taken in another order. Filling it this way needs no transposition.

        Args:
            q, qd, qdd: (N, n) SI.
            work: buffers kept between calls of this plan (the result is a new array).
        """
        return self._fill(q, qd, qdd, work)[np.argsort(self.order)]

    def gram(
        self,
        q: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
        work: Workspace | None = None,
        base_order: bool = True,
    ) -> FloatArray:
        """H_b^T H_b at N states, (n_base, n_base), one product per joint row (``leading``).

        Args:
            q, qd, qdd: (N, n) SI.
            work: buffers kept between calls of this plan.
            base_order: rows and columns in H_b's order; False leaves them in ``order``
                (a symmetric permutation: the same eigenvalues, for cond).
        """
        filled = self._fill(q, qd, qdd, work)
        g = np.zeros((self.n_base, self.n_base))
        for row, size in enumerate(self.leading):
            part = filled[:size, row]
            g[:size, :size] += part @ part.T
        if not base_order:
            return g
        back = np.argsort(self.order)
        return g[back[:, None], back[None, :]]

    def __call__(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """H_b at N states (eq. 3): (N * n_rows, n_base), rows sample-major.

        Long logs are filled in chunks of :data:`~excit_cli.dynamics.newton_euler.CHUNK_SAMPLES`.

        Args:
            q, qd, qdd: (N, n) SI.
        """
        return in_chunks(self._sample_major, q, qd, qdd)

    def _sample_major(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        return self.stacked(q, qd, qdd).transpose(2, 1, 0).reshape(-1, self.n_base)


def _drive_value(kind: str, qd: FloatArray, qdd: FloatArray) -> FloatArray:
    if kind == "Ia":
        return qdd
    if kind == "fv":
        return qd
    if kind == "fc":
        return coulomb_sign(qd)
    return np.ones_like(qd)


def assemble(inertial: FloatArray, drive: FloatArray) -> FloatArray:
    """Interleave per-joint inertial and drive columns into the standard column order.

    Args:
        inertial: (N, n, 10 n) inertial regressor, 10 columns per joint.
        drive: (N, n, n_drive) diagonal drive entries (see :func:`drive_columns`).

    Returns:
        (N, n, n (10 + n_drive)).
    """
    n_samples, n, _ = inertial.shape
    n_drive = drive.shape[2]
    out = np.zeros((n_samples, n, n, 10 + n_drive))
    out[..., :10] = inertial.reshape(n_samples, n, n, 10)
    joints = np.arange(n)
    out[:, joints, joints, 10:] = drive
    return out.reshape(n_samples, n, n * (10 + n_drive))


def standard_parameters(
    robot: Robot, drives: DriveModel, drive_values: dict[str, FloatArray] | None = None
) -> FloatArray:
    """The robot's standard parameter vector from its URDF inertias (and drive values).

    Args:
        drive_values: optional arrays (n,) keyed 'Ia', 'fv', 'fc', 'fo'; missing ones are 0.

    Returns:
        (n * drives.per_joint(),) parameters in the order of :func:`standard_names`.
    """
    drive_values = drive_values or {}
    rows = []
    for j in range(robot.n_joints):
        inertial = np.asarray(robot.model.inertias[j + 1].toDynamicParameters(), dtype=float)
        extra = [
            float(np.asarray(drive_values.get(name, np.zeros(robot.n_joints)))[j])
            for name in drives.drive_names()
        ]
        rows.append(np.concatenate([inertial, extra]))
    return np.concatenate(rows)
