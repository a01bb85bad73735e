"""The inputs every command starts from: the robot, its joint limits and its drives.

``--robot NAME`` names a shipped robot (``robots/NAME.urdf``, with ``configs/NAME_body.yaml``,
``configs/NAME_payload.yaml`` and ``robots/NAME.drives.yaml`` where they exist); ``--urdf``
names any URDF, which then needs ``--limits``. Each command resolves these here, never through
another command.
"""

from __future__ import annotations

from pathlib import Path

from excit_cli.dynamics.drives import DriveValues, load_drives
from excit_cli.dynamics.robot import Robot, load_robot
from excit_cli.errors import SettingsError
from excit_cli.files.limits import JointLimits, load_limits, parse_hold
from excit_cli.files.resources import DEFAULT_ROBOT, RobotEntry, data_dir, find_robot


def _shipped(robot_name: str | None) -> tuple[RobotEntry, Robot]:
    entry = find_robot(robot_name or DEFAULT_ROBOT)
    assert entry.urdf is not None  # find_robot guarantees it
    return entry, load_robot(entry.urdf)


def resolve_robot(robot_name: str | None, urdf: Path | None) -> tuple[Robot, Path | None]:
    """The robot of ``--robot`` / ``--urdf``, and its shipped drives file if it has one."""
    if urdf is not None:
        return load_robot(urdf), None
    entry, robot = _shipped(robot_name)
    drives = data_dir("robots") / f"{entry.name}.drives.yaml"
    return robot, drives if drives.is_file() else None


def resolve_inputs(
    robot_name: str | None,
    urdf: Path | None,
    limits: Path | None,
    model: str = "body",
    hold: str | None = None,
) -> tuple[Robot, JointLimits]:
    """Load the robot and its limits from ``--robot`` / ``--urdf`` / ``--limits``.

    Without ``--limits`` a shipped robot uses ``configs/NAME_body.yaml`` (or
    ``NAME_payload.yaml`` for the payload model).

    Raises:
        SettingsError: ``--urdf`` without ``--limits``, or a robot without such a config.
    """
    if urdf is not None:
        if limits is None:
            raise SettingsError(
                "--urdf needs --limits: a URDF has no acceleration limits, so excit cannot "
                "choose safe bounds for you (see configs/ for examples)"
            )
        robot = load_robot(urdf)
    else:
        entry, robot = _shipped(robot_name)
        if limits is None:
            limits = _shipped_config(entry, model)
    return robot, load_limits(limits, robot, parse_hold(hold) if hold else None)


def _shipped_config(entry: RobotEntry, model: str) -> Path:
    config = entry.body_config
    if model == "payload":
        config = data_dir("configs") / f"{entry.name}_payload.yaml"
        config = config if config.is_file() else None
    if config is None:
        raise SettingsError(f"robot '{entry.name}' ships no {model} config; pass --limits")
    return config


def resolve_drives(
    robot: Robot, drives: Path | None, shipped: Path | None
) -> tuple[DriveValues, Path | None]:
    """The drive values of ``--drives`` (else the robot's shipped file, else zeros) and their file.

    Raises:
        ConfigError: a malformed drives file, or one naming joints the robot lacks.
    """
    path = drives or shipped
    if path is None:
        return DriveValues.zeros(robot.n_joints), None
    return load_drives(path, robot.joint_names), path
