"""Joint limits: the bounds of every joint an excitation trajectory must stay within (paper
Tables I and XIII), SI units. Read from a limits file by :mod:`excit_cli.files.limits`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.regular import file_sha256


@dataclass(frozen=True)
class JointLimits:
    """Bounds of every robot joint, SI units, in the robot's joint order.

    Attributes:
        joint_names: (n,) the robot's joints.
        fixed: (n,) True for joints held still.
        fixed_value: (n,) position of held joints [rad or m]; NaN for moving joints.
        q_min, q_max: (n,) position interval of moving joints [rad or m]; for held joints
            both equal the held value.
        qd_max: (n,) velocity bound [rad/s or m/s]; 0 for held joints.
        qdd_max: (n,) acceleration bound [rad/s^2 or m/s^2]; 0 for held joints.
        units: "deg" or "rad", the file's units (used again for reports).
        prismatic: (n,) True for prismatic joints (always in m, whatever ``units``).
        path: the limits file, if any.
        warnings: messages about bounds that were narrowed.
    """

    joint_names: tuple[str, ...]
    fixed: NDArray[np.bool_]
    fixed_value: FloatArray
    q_min: FloatArray
    q_max: FloatArray
    qd_max: FloatArray
    qdd_max: FloatArray
    units: str
    prismatic: NDArray[np.bool_]
    path: Path | None = None
    warnings: tuple[str, ...] = ()

    @property
    def moving(self) -> NDArray[np.intp]:
        """Indices of the joints that move."""
        return np.flatnonzero(~self.fixed)

    @property
    def centre(self) -> FloatArray:
        """(n,) centre of each position interval (eq. 27) [rad or m]."""
        return 0.5 * (self.q_min + self.q_max)

    def display_scale(self) -> FloatArray:
        """(n,) factor from SI to the file's units (180/pi for revolute joints in deg)."""
        factor = 180.0 / math.pi if self.units == "deg" else 1.0
        return np.where(self.prismatic, 1.0, factor)

    def unit_names(self, joint: int) -> tuple[str, str, str]:
        """Position, velocity and acceleration units of one joint, as shown to the user."""
        base = "m" if self.prismatic[joint] else self.units
        return base, f"{base}/s", f"{base}/s^2"

    def sha256(self) -> str | None:
        return file_sha256(self.path) if self.path else None
