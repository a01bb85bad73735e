"""When a joint counts as moving in a log: one threshold for every step of identification.

A joint whose position spans less than :data:`STILL` over a log (or its processed period) is
still: it has no velocity to condition or sign for friction, no onset to pair runs by, nothing
to repeat from period to period, and it is held unless declared otherwise.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray

STILL = 1e-3  # [rad or m]


def moving_joints(q: FloatArray) -> NDArray[np.bool_]:
    """(n,) True for the joints whose positions q (N, n) [rad or m] span more than STILL."""
    return np.asarray(np.ptp(q, axis=0) > STILL)
