"""Drive parameters of a robot (rotor inertia and friction), from a sidecar YAML.

Format (``robots/NAME.drives.yaml``)::

    schema: excit.drives/1
    joints:
      joint1: {armature: 0.8, viscous: 2.0, coulomb: 5.0}

armature [kg m^2 or kg] (reflected to the joint), viscous [N m s/rad or N s/m],
coulomb [N m or N]. Joints left out have zeros.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.regressor import coulomb_sign
from excit_cli.errors import ConfigError
from excit_cli.files.yamlio import read_yaml

SCHEMA = "excit.drives/1"
_KEYS = ("armature", "viscous", "coulomb")


@dataclass(frozen=True)
class DriveValues:
    """Per-joint drive parameters.

    Attributes:
        armature: (n,) rotor inertia reflected to the joint [kg m^2 or kg].
        viscous: (n,) viscous friction [N m s/rad or N s/m].
        coulomb: (n,) Coulomb friction [N m or N].
    """

    armature: FloatArray
    viscous: FloatArray
    coulomb: FloatArray

    @classmethod
    def zeros(cls, n: int) -> DriveValues:
        return cls(np.zeros(n), np.zeros(n), np.zeros(n))

    def as_standard(self) -> dict[str, FloatArray]:
        """Keyed as the regressor's drive columns ('Ia', 'fv', 'fc')."""
        return {"Ia": self.armature, "fv": self.viscous, "fc": self.coulomb}

    def torque(self, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """Ia qdd + fv qd + fc sign(qd) for (N, n) states, sign with the regressor's dead zone."""
        return self.armature * qdd + self.viscous * qd + self.coulomb * coulomb_sign(qd)


def load_drives(path: Path, joint_names: tuple[str, ...]) -> DriveValues:
    """Read a drives YAML.

    Raises:
        ConfigError: malformed file, unknown joints or keys, negative values.
    """
    data = read_yaml(path)
    if not isinstance(data, dict) or not isinstance(data.get("joints"), dict):
        raise ConfigError(path, "expected a mapping with 'joints'")
    values = {key: np.zeros(len(joint_names)) for key in _KEYS}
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
            if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
                raise ConfigError(
                    path, f"joints.{name}.{key}: expected a number >= 0, got {value!r}"
                )
            values[key][joint_names.index(name)] = float(value)
    return DriveValues(values["armature"], values["viscous"], values["coulomb"])
