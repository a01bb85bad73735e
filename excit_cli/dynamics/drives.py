"""Drive parameters of a robot (rotor inertia, friction, torque offset), from a sidecar YAML.

Format (``robots/NAME.drives.yaml``)::

    schema: excit.drives/1
    joints:
      joint1: {armature: 0.8, viscous: 2.0, coulomb: 5.0, coulomb_negative: 4.2, offset: -0.3}

armature [kg m^2 or kg] (reflected to the joint), viscous [N m s/rad or N s/m], coulomb [N m or
N] (at positive velocity, and at negative too unless coulomb_negative is given), coulomb_negative
[N m or N] (the Coulomb friction's magnitude at negative velocity), offset [N m or N] (a constant
torque the sensor or the current loop adds). Every value is >= 0 but the offset, which may have
either sign. Joints left out have zeros.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.regressor import coulomb_sign, moving_indicator
from excit_cli.errors import ConfigError
from excit_cli.yamlio import read_yaml

SCHEMA = "excit.drives/1"
_KEYS = ("armature", "viscous", "coulomb", "coulomb_negative", "offset")
_SIGNED = ("offset",)  # the keys that may be negative
# As a log's torques (formats.log_reader.MAX_TORQUE): no drive's armature [kg m^2],
# viscous [N m s/rad] or Coulomb friction and offset [N m] reaches 1e6; past it the simulated
# torques overflow (1e300 wrote NaN).
MAX_VALUE = 1e6


@dataclass(frozen=True)
class DriveValues:
    """Per-joint drive parameters.

    Attributes:
        armature: (n,) rotor inertia reflected to the joint [kg m^2 or kg].
        viscous: (n,) viscous friction [N m s/rad or N s/m].
        coulomb: (n,) Coulomb friction at positive velocity (and negative, see below) [N m or N].
        coulomb_negative: (n,) its magnitude at negative velocity [N m or N]; None: ``coulomb``.
        offset: (n,) constant torque offset [N m or N]; None: zeros.
    """

    armature: FloatArray
    viscous: FloatArray
    coulomb: FloatArray
    coulomb_negative: FloatArray | None = None
    offset: FloatArray | None = None

    @classmethod
    def zeros(cls, n: int) -> DriveValues:
        return cls(np.zeros(n), np.zeros(n), np.zeros(n))

    @property
    def negative(self) -> FloatArray:
        """(n,) the Coulomb magnitude at negative velocity [N m or N]."""
        return self.coulomb if self.coulomb_negative is None else self.coulomb_negative

    @property
    def offsets(self) -> FloatArray:
        """(n,) the torque offsets [N m or N] (zeros if none were given)."""
        return np.zeros_like(self.coulomb) if self.offset is None else self.offset

    def as_standard(self) -> dict[str, FloatArray]:
        """Keyed as the regressor's drive columns: 'Ia', 'fv', 'fc' (the mean of the two
        Coulomb magnitudes), 'fo' and 'fd' (half their difference)."""
        return {
            "Ia": self.armature,
            "fv": self.viscous,
            "fc": 0.5 * (self.coulomb + self.negative),
            "fo": self.offsets,
            "fd": 0.5 * (self.coulomb - self.negative),
        }

    def coulomb_torque(self, qd: FloatArray) -> FloatArray:
        """(N, n) Coulomb friction at (N, n) velocities: +coulomb moving positive, -negative
        moving negative, 0 at rest (the regressor's dead zone)."""
        std = self.as_standard()
        return np.asarray(std["fc"] * coulomb_sign(qd) + std["fd"] * moving_indicator(qd))

    def torque(self, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """Ia qdd + fv qd + Coulomb (direction-dependent) + offset for (N, n) states."""
        return self.armature * qdd + self.viscous * qd + self.coulomb_torque(qd) + self.offsets


def load_drives(path: Path, joint_names: tuple[str, ...]) -> DriveValues:
    """Read a drives YAML.

    Raises:
        ConfigError: malformed file, unknown joints or keys, negative values (but offsets).
    """
    data = read_yaml(path)
    if not isinstance(data, dict) or not isinstance(data.get("joints"), dict):
        raise ConfigError(path, "expected a mapping with 'joints'")
    values = {key: np.zeros(len(joint_names)) for key in _KEYS}
    negative_given = np.zeros(len(joint_names), dtype=bool)
    for name, entry in data["joints"].items():
        if name not in joint_names:
            raise ConfigError(
                path,
                f"joint '{name}' is not in the URDF; its joints are: " + ", ".join(joint_names),
            )
        if not isinstance(entry, dict):
            raise ConfigError(path, f"joints.{name}: expected a mapping of {', '.join(_KEYS)}")
        for key, value in entry.items():
            if key not in _KEYS:
                raise ConfigError(
                    path, f"joints.{name}: unknown key '{key}' (valid: {', '.join(_KEYS)})"
                )
            signed = key in _SIGNED
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not np.isfinite(value)
                or (value < 0 and not signed)
            ):
                wanted = "a finite number" if signed else "a number >= 0"
                raise ConfigError(path, f"joints.{name}.{key}: expected {wanted}, got {value!r}")
            if abs(value) > MAX_VALUE:
                raise ConfigError(
                    path,
                    f"joints.{name}.{key}: {value:g} is beyond {MAX_VALUE:g} in size (SI units), "
                    "far past any drive",
                )
            values[key][joint_names.index(name)] = float(value)
            negative_given[joint_names.index(name)] |= key == "coulomb_negative"
    negative = np.where(negative_given, values["coulomb_negative"], values["coulomb"])
    return DriveValues(
        values["armature"],
        values["viscous"],
        values["coulomb"],
        negative if negative_given.any() else None,
        values["offset"] if np.any(values["offset"] != 0) else None,
    )
