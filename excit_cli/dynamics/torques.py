"""Joint torques of the nominal (URDF) model by pinocchio's recursive Newton-Euler."""

from __future__ import annotations

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.robot import Robot


def inverse_dynamics(robot: Robot, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
    """tau = RNEA(q, qd, qdd) at N states, rigid bodies only (no drives).

    Args:
        q, qd, qdd: (N, n) SI.

    Returns:
        (N, n) joint torques [N m] or forces [N].
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    q_pin = robot.pin_configuration(np.asarray(q, dtype=float).T).T
    out = np.empty(np.shape(qd))
    for s in range(len(out)):
        out[s] = pin.rnea(model, data, q_pin[s], qd[s], qdd[s])
    return out
