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

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from excit_cli.robot import Robot

FloatArray = NDArray[np.float64]


def _skew(u: FloatArray) -> FloatArray:
    """(3,) -> (3, 3) cross-product matrix."""
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product of component-major (3, ...) arrays (np.cross is slow on these)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    tmp = np.empty(out.shape[1:])
    for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        np.multiply(a[i], b[j], out=out[k])
        np.multiply(a[j], b[i], out=tmp)
        out[k] -= tmp
    return out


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
    """

    parents: NDArray[np.intp]
    placement: FloatArray
    axis: FloatArray
    revolute: NDArray[np.bool_]
    gravity: FloatArray

    @property
    def _z_axis(self) -> NDArray[np.bool_]:
        return np.all(self.axis == np.array([0.0, 0.0, 1.0]), axis=1)

    @classmethod
    def from_robot(cls, robot: Robot) -> BatchedRegressor:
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
        return cls(parents, placement, axis, revolute, gravity)

    def __call__(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """Inertial regressor at N states.

        Args:
            q, qd, qdd: (N, n) joint positions [rad or m], velocities, accelerations.

        Returns:
            (N, n, 10 n) with tau_rigid[s] = Y[s] @ pi (pi: 10 parameters per body).
        """
        n_samples, n = q.shape
        q, qd, qdd = q.T, qd.T, qdd.T  # (n, N) rows
        cos, sin = np.cos(q), np.sin(q)
        vel = np.empty((n, 6, n_samples))
        acc = np.empty((n, 6, n_samples))
        base_vel = np.zeros((6, n_samples))
        base_acc = np.zeros((6, n_samples))
        base_acc[:3] = -self.gravity[:, None]
        # twists[k]: (6, depth, N), the axis twist of every ancestor joint of body k (itself
        # last) expressed in body k's frame; ancestors[k] lists those joints.
        twists: list[FloatArray] = []
        ancestors: list[list[int]] = []
        for k in range(n):
            parent = self.parents[k]
            v_parent = base_vel if parent < 0 else vel[parent]
            a_parent = base_acc if parent < 0 else acc[parent]
            u = self.axis[k]
            own = np.zeros((6, 1, n_samples))
            own[3:, 0] = u[:, None] if self.revolute[k] else 0.0
            own[:3, 0] = 0.0 if self.revolute[k] else u[:, None]
            # One transform for the parent's velocity, acceleration and ancestor twists.
            inherited = [v_parent[:, None], a_parent[:, None]]
            if parent >= 0:
                inherited.append(twists[parent])
            moved = self._to_child(k, np.concatenate(inherited, axis=1), cos[k], sin[k], q[k])
            v, a = moved[:, 0], moved[:, 1]
            twists.append(np.concatenate([moved[:, 2:], own], axis=1))
            ancestors.append([*ancestors[parent], k] if parent >= 0 else [k])
            if self.revolute[k]:
                v[3:] += u[:, None] * qd[k]
                a[3:] += u[:, None] * qdd[k]
                # v x S qd with S = [0; u]: [v_lin x u; w x u] qd.
                a[:3] += _cross(v[:3], u[:, None]) * qd[k]
                a[3:] += _cross(v[3:], u[:, None]) * qd[k]
            else:
                v[:3] += u[:, None] * qd[k]
                a[:3] += u[:, None] * qdd[k]
                # v x S qd with S = [u; 0]: [w x u; 0] qd.
                a[:3] += _cross(v[3:], u[:, None]) * qd[k]
            vel[k], acc[k] = v, a

        # Y[j, cols(i)] = S_j^T X*_{j<-i} A_i = (X_{i<-j} S_j)^T A_i for every pair (j, i) of
        # an ancestor j and body i, all pairs at once.
        pair_joint = np.concatenate([np.asarray(a_, dtype=np.intp) for a_ in ancestors])
        pair_body = np.concatenate(
            [np.full(len(a_), i, dtype=np.intp) for i, a_ in enumerate(ancestors)]
        )
        twist = np.concatenate(twists, axis=1)  # (6, P, N)
        body_vel, body_acc = vel[pair_body], acc[pair_body]  # (P, 6, N)
        values = _pair_regressor(
            twist[:3],
            twist[3:],
            np.moveaxis(body_vel[:, :3], 1, 0),
            np.moveaxis(body_vel[:, 3:], 1, 0),
            np.moveaxis(body_acc[:, :3], 1, 0),
            np.moveaxis(body_acc[:, 3:], 1, 0),
        )  # (10, P, N)
        out = np.zeros((n_samples, n, n, 10))
        out[:, pair_joint, pair_body, :] = values.transpose(2, 1, 0)
        return out.reshape(n_samples, n, 10 * n)

    def _to_child(
        self, k: int, m: FloatArray, c: FloatArray, s: FloatArray, q: FloatArray
    ) -> FloatArray:
        """Motion vectors (6, ..., N) from the parent frame to body k's frame."""
        out = (self.placement[k] @ m.reshape(6, -1)).reshape(m.shape)
        u = self.axis[k].reshape((3,) + (1,) * (m.ndim - 1))
        if self.revolute[k] and self._z_axis[k]:
            # Rotation by -q about z, on both halves (the common case, written out).
            for first in (0, 3):
                x0, x1 = out[first].copy(), out[first + 1]
                out[first] = c * x0 + s * x1
                out[first + 1] = c * x1 - s * x0
        elif self.revolute[k]:
            # Rotation by -q about u (the transpose of the joint rotation), on both halves:
            # R^T x = c x - s (u x x) + (1 - c) (u . x) u.
            for half in (out[:3], out[3:]):
                dot = (u * half).sum(axis=0)
                half[:] = c * half - s * _cross(u, half) + (1.0 - c) * dot * u
        else:
            # Child origin moved by d = u q: v_lin += w x d.
            out[:3] += _cross(out[3:], u) * q
        return out


def _bilinear(x: FloatArray, y: FloatArray) -> list[FloatArray]:
    """x^T E_p y for the six symmetric basis matrices E_p (Ixx, Ixy, Iyy, Ixz, Iyz, Izz)."""
    return [
        x[0] * y[0],
        x[0] * y[1] + x[1] * y[0],
        x[1] * y[1],
        x[0] * y[2] + x[2] * y[0],
        x[1] * y[2] + x[2] * y[1],
        x[2] * y[2],
    ]


def _pair_regressor(
    s_lin: FloatArray,
    s_ang: FloatArray,
    v: FloatArray,
    w: FloatArray,
    a: FloatArray,
    alpha: FloatArray,
) -> FloatArray:
    """S^T A(v, a) for a joint twist S and a body's motion, all (3, P, N), in the body frame.

    A maps the 10 parameters to the body's spatial force f = I a + v x* (I v). With the
    classical acceleration a_c = a + w x v, the row S^T A is
    mass: s_lin . a_c; first moment: s_lin x alpha + w x (w x s_lin) + a_c x s_ang;
    inertia: B(s_ang, alpha) + B(s_ang x w, w) with B_p(x, y) = x^T E_p y.

    Returns:
        (10, P, N).
    """
    a_c = a + _cross(w, v)
    mass = (s_lin * a_c).sum(axis=0)
    moment = _cross(s_lin, alpha) + _cross(w, _cross(w, s_lin)) + _cross(a_c, s_ang)
    inertia = [
        p + r for p, r in zip(_bilinear(s_ang, alpha), _bilinear(_cross(s_ang, w), w), strict=True)
    ]
    return np.stack([mass, *moment, *inertia])
