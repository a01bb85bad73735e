"""The inertial joint-torque regressor for many states at once (numpy over samples).

Same quantity as pinocchio's ``computeJointTorqueRegressor`` (checked against it to 1e-10 in
the tests), computed by a recursive Newton-Euler pass over the joints in which every quantity
is an array over the N samples. Spatial vectors are [linear; angular] in each body's own frame,
as in pinocchio, stored component-major, (6, N), so every numpy operation works on long
contiguous rows. The parent-to-joint transform of every joint is constant (a 6 x 6 matrix M);
only the joint's own motion depends on q: a rotation about its axis u (revolute) or a
translation along it (prismatic). Per body:

1. forward: v_i = X_i v_parent + S_i qd_i, a_i = X_i a_parent + S_i qdd_i + v_i x S_i qd_i,
   with a base acceleration of -g (pinocchio's convention for gravity);
2. A_i(v_i, a_i), (6, 10), with f_i = I_i a_i + v_i x* (I_i v_i) = A_i pi_i and
   pi_i = [m, mc_x, mc_y, mc_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz] about the body origin;
3. Y[j, cols(i)] = S_j^T X*_{j<-i} A_i = (X_{i<-j} S_j)^T A_i: the axis twists of all
   ancestors are carried down the forward pass (21 vectors for a 6-joint chain, instead of
   carrying 150 force columns up).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.robot import Robot


def _skew(u: FloatArray) -> FloatArray:
    """(3,) -> (3, 3) cross-product matrix."""
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def _z_joint_motion(
    buf: FloatArray, slots: int, c: FloatArray, s: FloatArray, qd: FloatArray, qdd: FloatArray
) -> None:
    """Revolute about z, in place in buf (slots + 1, 6, N): slots rotated by -q, own motion."""
    v, a = buf[0], buf[1]  # (6, N) each
    # Rotation by -q about z of the (x, y) pairs of both halves of every slot.
    halves = buf[:slots].reshape(slots, 2, 3, -1)
    x, y = halves[:, :, 0], halves[:, :, 1]
    new_x = c * x
    new_x += s * y
    y *= c
    y -= s * x
    x[...] = new_x
    # S = [0; e_z]: w_z += qd; a += qdd e_z + [v x e_z; w x e_z] qd, x x e_z = (x_y, -x_x, 0).
    v[5] += qd
    a[5] += qdd
    v2, a2 = v.reshape(2, 3, -1), a.reshape(2, 3, -1)
    a2[:, 0] += v2[:, 1] * qd
    a2[:, 1] -= v2[:, 0] * qd


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product of component-major (3, ...) arrays (np.cross is slow on these)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    tmp = np.empty(out.shape[1:])
    for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        np.multiply(a[i], b[j], out=out[k])
        np.multiply(a[j], b[i], out=tmp)
        out[k] -= tmp
    return out


# Buffers reused from one call to the next: fresh large arrays cost a page fault per 4 KiB.
# A workspace belongs to one plan (one ExcitationProblem): its keys are not tied to a plan.
Workspace = dict[str, FloatArray]


def scratch(work: Workspace | None, key: str, shape: tuple[int, ...]) -> FloatArray:
    """A buffer of ``shape`` from the workspace (zeros when first made), or a new one.

    A caller that writes the same entries on every call may rely on the others staying
    zero (which is why a workspace must not be shared between plans).
    """
    if work is None:
        return np.zeros(shape)
    buffer = work.get(key)
    if buffer is None or buffer.shape != shape:
        buffer = work[key] = np.zeros(shape)
    return buffer


# Long logs are turned into H_b this many samples at a time: the pass's intermediate arrays
# grow with the samples (about 4 kB per sample for a 6-joint arm), H_b itself does not wait.
CHUNK_SAMPLES = 4096


def in_chunks(
    fill: Callable[[FloatArray, FloatArray, FloatArray], FloatArray],
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    chunk: int = CHUNK_SAMPLES,
) -> FloatArray:
    """``fill`` (states -> sample-major rows) over consecutive chunks of the samples."""
    n_samples = q.shape[0]
    if n_samples <= chunk:
        return fill(q, qd, qdd)
    first = fill(q[:chunk], qd[:chunk], qdd[:chunk])
    rows = first.shape[0] // chunk  # rows per sample
    out = np.empty((n_samples * rows, first.shape[1]))
    out[: first.shape[0]] = first
    for s in range(chunk, n_samples, chunk):
        e = min(s + chunk, n_samples)
        out[s * rows : e * rows] = fill(q[s:e], qd[s:e], qdd[s:e])
    return out


class BodyMotion(NamedTuple):
    """Motion of every body at N states, from the forward pass.

    Attributes:
        vel: (n, 6, N) spatial velocity [linear; angular] of each body in its frame [m/s, rad/s].
        acc: (n, 6, N) spatial acceleration, gravity included as a base acceleration of -g.
        twists: per body k, (d_k, 6, N): the axis twist of each of its d_k ancestor joints
            (itself last), expressed in body k's frame.
        ancestors: per body k, its ancestor joints, root first, itself last.
    """

    vel: FloatArray
    acc: FloatArray
    twists: tuple[FloatArray, ...]
    ancestors: tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class BatchedRegressor:
    """Constant joint data of a robot; call it on (N, n) states.

    Attributes:
        parents: (n,) parent joint index (-1 for the base).
        placement: (n, 6, 6) motion transform from the parent frame to the joint frame at
            q = 0 (M = [[R^T, -R^T [t]x], [0, R^T]] for the URDF placement (R, t)).
        axis: (n, 3) joint axis u in the joint frame.
        revolute: (n,) True for revolute/continuous joints, False for prismatic.
        gravity: (3,) gravity in the base frame [m/s^2].
        held: (n,) joints held still at a fixed value: their motion is folded into their
            ``placement`` (a constant transform), and they are nobody's ancestor row (they
            have no torque row and no twist in :class:`BodyMotion`). States passed in must
            have them at that value, at rest.
        z_axis: (n,) joints whose axis is the frame's z axis (the common case, written out).
        own_twist: (n, 6) each joint's axis twist S in its own frame.
        ancestry: what :meth:`ancestors` returns, worked out once.
    """

    parents: NDArray[np.intp]
    placement: FloatArray
    axis: FloatArray
    revolute: NDArray[np.bool_]
    gravity: FloatArray
    held: NDArray[np.bool_]
    z_axis: NDArray[np.bool_] = field(init=False, repr=False)
    own_twist: FloatArray = field(init=False, repr=False)
    ancestry: tuple[tuple[int, ...], ...] = field(init=False, repr=False)

    def ancestors(self) -> tuple[tuple[int, ...], ...]:
        """Per joint, its ancestor joints that are not held, root first, itself last."""
        return self.ancestry

    def _ancestry(self) -> tuple[tuple[int, ...], ...]:
        out: list[tuple[int, ...]] = []
        for k, parent in enumerate(self.parents):
            own = () if self.held[k] else (k,)
            out.append((*out[parent], *own) if parent >= 0 else own)
        return tuple(out)

    def __post_init__(self) -> None:
        object.__setattr__(self, "ancestry", self._ancestry())
        object.__setattr__(self, "z_axis", np.all(self.axis == np.array([0.0, 0.0, 1.0]), axis=1))
        own = np.zeros((len(self.axis), 6))
        own[self.revolute, 3:] = self.axis[self.revolute]
        own[~self.revolute, :3] = self.axis[~self.revolute]
        object.__setattr__(self, "own_twist", own)

    @classmethod
    def from_robot(cls, robot: Robot, held: dict[int, float] | None = None) -> BatchedRegressor:
        """The kernel of a robot; ``held`` maps joints held still to their value [rad or m]."""
        model = robot.model
        n = robot.n_joints
        placement, axis = np.zeros((n, 6, 6)), np.zeros((n, 3))
        revolute = np.array([k != "prismatic" for k in robot.kinds])
        for k in range(n):
            joint = model.joints[k + 1]
            data = joint.createData()
            q0 = np.zeros(joint.nq)
            if joint.nq == 2:  # continuous joints are (cos, sin) in pinocchio
                q0[0] = 1.0
            joint.calc(data, q0)
            s = np.asarray(data.S).ravel()
            axis[k] = s[3:] if revolute[k] else s[:3]
            rt = np.asarray(model.jointPlacements[k + 1].rotation).T
            t = np.asarray(model.jointPlacements[k + 1].translation)
            placement[k, :3, :3] = placement[k, 3:, 3:] = rt
            placement[k, :3, 3:] = -rt @ _skew(t)
        parents = np.array([model.parents[k + 1] - 1 for k in range(n)], dtype=np.intp)
        gravity = np.asarray(model.gravity.linear, dtype=float).copy()
        free = cls(parents, placement, axis, revolute, gravity, np.zeros(n, dtype=bool))
        if not held:
            return free
        folded = placement.copy()
        for k, value in held.items():
            # The joint's own motion is linear in the motion vectors: apply it to the columns.
            columns = folded[k][:, :, None].copy()  # (6, 6, 1)
            free._general_joint_motion(k, columns, np.array([value]))
            folded[k] = columns[:, :, 0]
        mask = np.zeros(n, dtype=bool)
        mask[list(held)] = True
        return cls(parents, folded, axis, revolute, gravity, mask)

    def motion(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray, work: Workspace | None = None
    ) -> BodyMotion:
        """Forward pass: every body's motion and the axis twists of its ancestors.

        Each body keeps one buffer of motion vectors, (slots, 6, N): its velocity, its
        acceleration, then the twists of its ancestors (its own last). A child's first slots
        are its parent's whole buffer times the constant placement (one product), then the
        joint's own motion (about z: one rotation of the (x, y) pairs of both halves).

        Args:
            q, qd, qdd: (N, n) joint positions [rad or m], velocities, accelerations.
            work: buffers kept between calls (see :func:`scratch`); the result then lives in
                them and is overwritten by the next call with the same workspace.
        """
        n_samples, n = q.shape
        q, qd, qdd = q.T, qd.T, qdd.T  # (n, N) rows
        cos, sin = np.cos(q), np.sin(q)
        base = np.zeros((2, 6, n_samples))
        base[1, :3] = -self.gravity[:, None]
        buffers: list[FloatArray] = []
        for k in range(n):
            parent = self.parents[k]
            source = base if parent < 0 else buffers[parent]
            slots = source.shape[0]
            if self.held[k]:  # a constant transform, no motion of its own, no twist
                buf = scratch(work, f"motion{k}", source.shape)
                np.matmul(self.placement[k], source, out=buf)
                buffers.append(buf)
                continue
            buf = scratch(work, f"motion{k}", (slots + 1, 6, n_samples))
            placed = buf[:slots]
            buf[slots] = self.own_twist[k][:, None]
            np.matmul(self.placement[k], source, out=placed)
            if self.revolute[k] and self.z_axis[k]:
                _z_joint_motion(buf, slots, cos[k], sin[k], qd[k], qdd[k])
            else:
                self._general_joint_motion(k, placed.transpose(1, 0, 2), q[k])
                self._axis_joint_motion(k, buf[0], buf[1], qd[k], qdd[k])
            buffers.append(buf)
        vel = scratch(work, "vel", (n, 6, n_samples))
        acc = scratch(work, "acc", (n, 6, n_samples))
        for k, buf in enumerate(buffers):
            vel[k], acc[k] = buf[0], buf[1]
        return BodyMotion(vel, acc, tuple(b[2:] for b in buffers), self.ancestors())

    def _axis_joint_motion(
        self, k: int, v: FloatArray, a: FloatArray, qd: FloatArray, qdd: FloatArray
    ) -> None:
        """Add joint k's own motion about or along its axis u to v and a (6, N), in place."""
        uu = self.axis[k][:, None]
        if self.revolute[k]:
            v[3:] += uu * qd
            a[3:] += uu * qdd
            # v x S qd with S = [0; u]: [v_lin x u; w x u] qd.
            a[:3] += _cross(v[:3], uu) * qd
            a[3:] += _cross(v[3:], uu) * qd
        else:
            v[:3] += uu * qd
            a[:3] += uu * qdd
            # v x S qd with S = [u; 0]: [w x u; 0] qd.
            a[:3] += _cross(v[3:], uu) * qd

    def __call__(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """Inertial regressor at N states.

        Args:
            q, qd, qdd: (N, n) joint positions [rad or m], velocities, accelerations.

        Returns:
            (N, n, 10 n) with tau_rigid[s] = Y[s] @ pi (pi: 10 parameters per body).
        """
        n_samples, n = q.shape
        motion = self.motion(q, qd, qdd)
        coefficients = body_coefficients(motion.vel, motion.acc)
        out = np.zeros((n, n, 10, n_samples))
        for body, joints in enumerate(motion.ancestors):
            values = body_columns(coefficients[body], motion.twists[body], range(10))
            out[list(joints), body] = values.transpose(1, 0, 2)
        return out.transpose(3, 0, 1, 2).reshape(n_samples, n, 10 * n)

    def _general_joint_motion(self, k: int, comp: FloatArray, q: FloatArray) -> None:
        """Joint k's own motion, any axis, on placed motion vectors (6, slots, N), in place."""
        u = self.axis[k][:, None, None]
        if self.revolute[k]:
            # Rotation by -q about u (the transpose of the joint rotation), on both halves:
            # R^T x = c x - s (u x x) + (1 - c) (u . x) u.
            c, s = np.cos(q), np.sin(q)
            for half in (comp[:3], comp[3:]):
                dot = (u * half).sum(axis=0)
                half[:] = c * half - s * _cross(u, half) + (1.0 - c) * dot * u
        else:
            # Child origin moved by d = u q: v_lin += w x d.
            comp[:3] += _cross(comp[3:], u) * q


# Twist components: 0-2 linear, 3-5 angular (pinocchio's [linear; angular] order).
# Columns 4..9 (the inertia) only see the angular components.
_FIRST_INERTIA = 4


def body_coefficients(
    vel: FloatArray, acc: FloatArray, work: Workspace | None = None
) -> FloatArray:
    """The rows S^T A_i of every body as dense coefficients of the twist components.

    A_i maps the body's 10 parameters to its spatial force f = I a + v x* (I v) about its
    origin. With w, alpha the angular velocity and acceleration, v the linear velocity and
    a_c = a + w x v the classical acceleration of the origin (gravity included), the value
    for a twist S = [s; u] is

    - mass: s . a_c;
    - first moment h: s x alpha + w x (w x s) + a_c x u  (i.e. M s + [a_c]x u with
      M = -[alpha]x + w w^T - |w|^2 1);
    - inertia about the origin, [xx, xy, yy, xz, yz, zz]: u^T E_p alpha + (u x w)^T E_p w.

    Args:
        vel, acc: (m, 6, N) motion of m bodies (rows of :attr:`BodyMotion.vel` and ``acc``).
        work: buffers kept between calls (the structural zeros are written once).

    Returns:
        (m, 10, 6, N): entry [i, c, k] multiplies twist component k in column c of body i.
    """
    m, _, n_samples = vel.shape
    out = scratch(work, f"coefficients{m}", (10, 6, m, n_samples))
    vx, vy, vz = vel[:, 0], vel[:, 1], vel[:, 2]
    wx, wy, wz = vel[:, 3], vel[:, 4], vel[:, 5]
    ax = acc[:, 0] + wy * vz - wz * vy
    ay = acc[:, 1] + wz * vx - wx * vz
    az = acc[:, 2] + wx * vy - wy * vx
    alx, aly, alz = acc[:, 3], acc[:, 4], acc[:, 5]
    xx, yy, zz = wx * wx, wy * wy, wz * wz
    xy, xz, yz = wx * wy, wx * wz, wy * wz
    out[0, 0], out[0, 1], out[0, 2] = ax, ay, az
    out[1, 0], out[1, 1], out[1, 2], out[1, 4], out[1, 5] = -(yy + zz), xy + alz, xz - aly, -az, ay
    out[2, 0], out[2, 1], out[2, 2], out[2, 3], out[2, 5] = xy - alz, -(xx + zz), yz + alx, az, -ax
    out[3, 0], out[3, 1], out[3, 2], out[3, 3], out[3, 4] = xz + aly, yz - alx, -(xx + yy), -ay, ax
    out[4, 3], out[4, 4], out[4, 5] = alx, xz, -xy
    out[5, 3], out[5, 4], out[5, 5] = aly - xz, alx + yz, xx - yy
    out[6, 3], out[6, 4], out[6, 5] = -yz, aly, xy
    out[7, 3], out[7, 4], out[7, 5] = alz + xy, zz - xx, alx - yz
    out[8, 3], out[8, 4], out[8, 5] = yy - zz, alz - xy, aly + xz
    out[9, 3], out[9, 4], out[9, 5] = yz, -xz, alz
    return out.transpose(2, 0, 1, 3)


def body_columns(
    coefficients: FloatArray,
    twist: FloatArray,
    columns: Sequence[int],
    out: FloatArray | None = None,
) -> FloatArray:
    """S_j^T A[:, c] of one body for every ancestor twist S_j and column c.

    This is Y[j, 10 i + c] of the joint-torque regressor for body i: the torque of joint j per
    unit parameter c of the body (zero for joints that are not its ancestors): the dense
    coefficients contracted with the twists in one pass (measured 2.6x faster here than a
    multiply-add per term); a run of inertia columns (c >= 4) only needs the angular
    components.

    Args:
        coefficients: (10, 6, N) the body's entry of :func:`body_coefficients`.
        twist: (d, 6, N) the body's ancestor twists (:attr:`BodyMotion.twists`).
        columns: parameter columns 0..9 wanted.
        out: (len(columns), d, N) array or view to write into.

    Returns:
        (len(columns), d, N), ``out`` if given.
    """
    if out is None:
        out = np.empty((len(columns), twist.shape[0], twist.shape[2]))
    start = 0
    for angular, group in itertools.groupby(columns, key=lambda c: c >= _FIRST_INERTIA):
        run = list(group)
        first = 3 if angular else 0
        if run == list(range(run[0], run[-1] + 1)):
            coef = coefficients[run[0] : run[-1] + 1, first:]
        else:
            coef = coefficients[run, first:]
        np.einsum("ckn,dkn->cdn", coef, twist[:, first:], out=out[start : start + len(run)])
        start += len(run)
    return out
