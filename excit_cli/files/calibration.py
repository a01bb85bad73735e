"""``calibration.yaml`` of ``excit calibrate`` (schema excit.calibration/2): write and read.

Every command's ``--torque-scale`` takes either a comma list k1,k2,... or such a file; the
file's ``torque_scale`` maps joint names to gains (tau = k x logged value). Its ``robot``
records the robot calibrated (the URDF's robot name, the URDF's sha256, the joints): gains
belong to one robot's drives, and a file of another robot is refused where it is read. A
file of schema excit.calibration/1 (before the record) is read with a warning.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import yaml

from excit_cli.errors import ConfigError, SettingsError
from excit_cli.options import GAIN, parse_numbers
from excit_cli.yamlio import is_number, quote, read_yaml

# Where a run's nominal drive gains come from: none given (1), a comma list, or a
# calibration.yaml of ``excit calibrate``.
GainSource = Literal["none", "list", "calibration"]

if TYPE_CHECKING:
    from excit_cli.dynamics.robot import Robot

CALIBRATION_SCHEMA = "excit.calibration/2"
# Read too: written before the robot record; its robot cannot be checked (a warning says so)
OLD_SCHEMAS = ("excit.calibration/1",)
CALIBRATION_UNITS = {
    "torque_scale": "N m (or N) per logged unit: tau = k x logged value",
    "torque_scale_std": "same as torque_scale",
    "eps_r": "fraction",
    "lag_s": "s",
    "window_s": "s, in the loaded log's clock",
    "rms_position_mismatch": "rad (revolute) or m (prismatic)",
    "payload_mass": "kg",
}


def looks_like_file(text: str) -> bool:
    """True when a ``--torque-scale`` text names a file rather than a comma list."""
    item = text.strip()
    return item.endswith((".yaml", ".yml")) or Path(item).is_file()


def robot_record(name: str, urdf_sha256: str, joints: Sequence[str]) -> dict[str, Any]:
    """The file's ``robot``: what a reader compares with its own robot (its name, its URDF's
    sha256 and its joints)."""
    return {"name": name, "urdf_sha256": urdf_sha256, "joints": list(joints)}


def calibration_yaml(doc: dict[str, Any]) -> str:
    """The file's text: ``doc`` (see :func:`excit_cli.commands.calibrate`) after schema/units."""
    full = {"schema": CALIBRATION_SCHEMA, "units": CALIBRATION_UNITS} | doc
    return str(yaml.safe_dump(full, sort_keys=False, default_flow_style=None))


# --torque-scale: its text (gains or a calibration file), or typed (a cell config's)
TorqueScaleSpec = str | Path | Sequence[float]


def torque_scale_option(
    text: TorqueScaleSpec | None, robot: Robot
) -> tuple[list[float] | None, list[str], GainSource]:
    """``--torque-scale``: (its gains, a calibration file's warnings, where they come from:
    'none', 'list' or 'calibration').

    Args:
        text: the option's text (gains ``k1,k2,...`` or a calibration file), or typed (a cell
            config's): a Path is a calibration file, a sequence the gains.

    Raises:
        SettingsError: a folder (its calibration.yaml is meant), or a gain of the list that is
            not a number within :data:`~excit_cli.options.GAIN`.
        ConfigError: a calibration file refused by :func:`read_torque_scale`.
    """
    if text is None:
        return None, [], "none"
    if isinstance(text, Path):
        text = str(text)
    if not isinstance(text, str):
        gains = list(text)
        for k, gain in enumerate(gains):
            if not is_number(gain):
                raise SettingsError(f"torque_scale: gain {k + 1} = {quote(gain)} is not a number")
        GAIN.check_all([float(g) for g in gains], "--torque-scale", robot.joint_names)
        return [float(g) for g in gains], [], "list"
    if Path(text.strip()).is_dir():
        folder = Path(text.strip())
        raise SettingsError(
            f"--torque-scale: {folder} is a folder; give its calibration file "
            f"({folder / 'calibration.yaml'}) or the gains k1,k2,..."
        )
    if looks_like_file(text):
        return (*read_torque_scale(text, robot), "calibration")
    gains = parse_numbers(text, "--torque-scale")  # their count: against the joints read
    GAIN.check_all(gains, "--torque-scale", robot.joint_names)
    return gains, [], "list"


def read_torque_scale(path: str | Path, robot: Robot) -> tuple[list[float], list[str]]:
    """The gains of a calibration file, in the robot's joint order, and its warnings.

    Warnings: a file without the robot record (schema excit.calibration/1), or one recorded
    with another URDF of the same robot name and joints (an edited copy: the drives may be
    the same).

    Raises:
        ConfigError: not such a file, another robot's (name or joints), a joint missing, or a
            gain that is not a positive number.
    """
    path = Path(path.strip() if isinstance(path, str) else path)
    doc = read_yaml(path)
    schema = doc.get("schema") if isinstance(doc, dict) else None
    if not isinstance(doc, dict) or schema not in (CALIBRATION_SCHEMA, *OLD_SCHEMAS):
        raise ConfigError(
            path,
            f"not a calibration file (expected schema: {CALIBRATION_SCHEMA}, written by "
            "excit calibrate); --torque-scale takes such a file or a list k1,k2,...",
        )
    if schema == CALIBRATION_SCHEMA:
        warnings = _robot_warnings(path, doc.get("robot"), robot)
    else:
        warnings = [
            f"{path}: a calibration file of schema {schema} records no robot: it is taken as "
            f"{robot.name}'s (run excit calibrate again to record the robot)"
        ]
    gains = doc.get("torque_scale")
    if not isinstance(gains, dict):
        raise ConfigError(path, "torque_scale must map each joint to its gain")
    joint_names = robot.joint_names
    out = []
    for name in joint_names:
        value = gains.get(name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            shown = "missing" if value is None else repr(value)
            raise ConfigError(
                path,
                f"torque_scale of {name} is {shown}; every joint needs a positive gain "
                f"(joints: {', '.join(joint_names)})",
            )
        try:
            out.append(GAIN.check(float(value), f"torque_scale of {name}"))
        except SettingsError as exc:
            raise ConfigError(path, exc.message) from None
    return out, warnings


def _robot_warnings(path: Path, record: Any, robot: Robot) -> list[str]:
    """Refuse a record of another robot; warn of the same robot with another URDF."""
    keys = {"name", "urdf_sha256", "joints"}
    if (
        not isinstance(record, dict)
        or set(record) != keys
        or not all(isinstance(record[k], str) for k in ("name", "urdf_sha256"))
        or not isinstance(record["joints"], list)
        or not all(isinstance(j, str) for j in record["joints"])
    ):
        raise ConfigError(
            path,
            "robot must be {name, urdf_sha256, joints: [names]} (the robot excit calibrate "
            "calibrated)",
        )
    name, joints = record["name"], record["joints"]
    if name != robot.name:
        raise ConfigError(
            path,
            f"a calibration of robot {name}, not of {robot.name} ({robot.path.name}): drive "
            "gains belong to the robot they were calibrated on",
        )
    missing = [j for j in robot.joint_names if j not in joints]
    extra = [j for j in joints if j not in robot.joint_names]
    if missing or extra:  # the gains are keyed by joint: their order does not matter
        differ = "; ".join(
            part
            for part in (
                f"{robot.name} has {', '.join(missing)}, the file not" if missing else "",
                f"the file has {', '.join(extra)}, {robot.name} not" if extra else "",
            )
            if part
        )
        raise ConfigError(
            path,
            f"calibrated on robot {name} with other joints ({differ}): drive gains belong to "
            "the joints they were calibrated on",
        )
    if record["urdf_sha256"] != robot.sha256():
        return [
            f"{path}: calibrated with another URDF of {name} (sha256 "
            f"{record['urdf_sha256'][:12]}..., this one {robot.sha256()[:12]}...): its gains "
            "are taken, the joints being the same"
        ]
    return []
