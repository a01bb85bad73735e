"""The inputs every command starts from: the robot, its joint limits and its drives.

``--robot NAME`` names a shipped robot (``robots/NAME.urdf``, with ``configs/NAME_body.yaml``,
``configs/NAME_payload.yaml`` and ``robots/NAME.drives.yaml`` where they exist); ``--urdf``
names any URDF, which then needs ``--limits``. ``--limits NAME`` and ``--drives NAME`` may
name a shipped file (``configs/NAME.yaml``, ``robots/NAME.drives.yaml``) from any folder.
Each command resolves these here, never through another command.

Settings given once: :func:`settle` fills the options a command was not given from a cell
config (``--config``) and from the run record of a coefficients file, in that order.
"""

from __future__ import annotations

import contextlib
from collections.abc import Collection, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from excit_cli.domain.limits import JointLimits
from excit_cli.dynamics.drives import DriveValues, load_drives
from excit_cli.dynamics.robot import MAX_URDF_BYTES, Robot, load_robot
from excit_cli.errors import ExcitError, SettingsError
from excit_cli.files.cell_config import read_cell_config
from excit_cli.files.limits import HoldSpec, load_limits, parse_hold
from excit_cli.files.resources import DEFAULT_ROBOT, RobotEntry, data_dir, find_robot
from excit_cli.files.run_record import RUN_KEYS, RunRecord, read_run_record
from excit_cli.regular import file_sha256
from excit_cli.yamlio import read_yaml


def _shipped(robot_name: str | None) -> tuple[RobotEntry, Robot]:
    entry = find_robot(robot_name or DEFAULT_ROBOT)
    assert entry.urdf is not None  # find_robot guarantees it
    return entry, load_robot(entry.urdf)


def resolve_robot(robot_name: str | None, urdf: Path | None) -> tuple[Robot, Path | None]:
    """The robot of ``--robot`` / ``--urdf``, and its shipped drives file if it has one."""
    if urdf is not None:
        return load_robot(urdf), None
    with default_named(robot_name, urdf):
        entry, robot = _shipped(robot_name)
    drives = data_dir("robots") / f"{entry.name}.drives.yaml"
    return robot, drives if drives.is_file() else None


_ABOUT_ROBOT = ("URDF", "the robot's joints", "no bounds for joint")


@contextlib.contextmanager
def default_named(robot_name: str | None, urdf: Path | None) -> Iterator[None]:
    """Errors about the robot raised inside name it when it is the default, not one named.

    (A limits file's joint that 'does not overlap the URDF limits' is then seen to be checked
    against co605, not the robot the user had in mind.)
    """
    try:
        yield
    except ExcitError as exc:
        about_robot = any(w in exc.message for w in _ABOUT_ROBOT)
        if robot_name is None and urdf is None and exc.exit_code != 1 and about_robot:
            exc.message += f" (robot: {DEFAULT_ROBOT} (the default); give --robot or --urdf)"
            exc.args = (exc.message,)
        raise


def shipped_file(path: Path | None, kind: str) -> Path | None:
    """``path``, or the shipped file it names: ``--limits co605_body``, ``--drives co605``.

    A path that exists, or has a suffix or a folder, is taken as it is.
    """
    if path is None or path.exists() or path.suffix or len(path.parts) > 1:
        return path
    folder, suffix = ("configs", ".yaml") if kind == "limits" else ("robots", ".drives.yaml")
    named = data_dir(folder) / f"{path.name}{suffix}"
    return named if named.is_file() else path


def resolve_inputs(
    robot_name: str | None,
    urdf: Path | None,
    limits: Path | None,
    model: str = "body",
    hold: HoldSpec | None = None,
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
    held = parse_hold(hold) if hold else None
    path = Path(shipped_file(limits, "limits") or limits)
    with default_named(robot_name, urdf):  # what does not fit the robot names it
        return robot, load_limits(path, robot, held)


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
    path = shipped_file(drives, "drives") or shipped
    if path is None:
        return DriveValues.zeros(robot.n_joints), None
    return load_drives(path, robot.joint_names), path


# Settings a run record can give, per option name (the record's keys); robot and urdf come as
# a pair.
RECORDED = RUN_KEYS


@dataclass(frozen=True)
class Settled:
    """A command's options once the cell config and the run record filled the missing ones.

    Attributes:
        options: every option of the command, by name (as Typer parsed them, then filled).
        notes: one line saying which settings were taken from which file ('' if none).
        warnings: the URDF or limits file differs from the one the run record names.
    """

    options: dict[str, Any]
    notes: str
    warnings: tuple[str, ...]


def settle(
    options: dict[str, Any],
    given: Collection[str],
    wanted: Sequence[str],
    config: Path | None = None,
    coefficients: Path | None = None,
) -> Settled:
    """Fill the ``wanted`` options not ``given`` on the command line: cell config, then run record.

    Args:
        options: the command's options by name (Typer's values; defaults where not given).
        given: the names of the options given on the command line (they always win).
        wanted: the settings this command takes from the files (e.g. robot, urdf, hold).
        config: a cell config (``--config``), or None.
        coefficients: a coefficients file whose ``run`` record may supply the rest, or None.

    Raises:
        ConfigError: a malformed cell config or run record.
    """
    out, taken = dict(options), {}
    fixed = set(given) | ({"robot", "urdf"} if {"robot", "urdf"} & set(given) else set())
    if config is not None:
        cell = read_cell_config(config)
        if {"robot", "urdf"} & cell.keys():
            cell = {"robot": None, "urdf": None} | cell
        for key, value in cell.items():
            if key in wanted and key in options and key not in fixed:
                out[key], taken[key] = value, str(config)
        fixed |= set(cell)
    record = read_run_record(coefficients) if coefficients is not None else None
    warnings: list[str] = []
    if record is not None:
        for key, value in _recorded(record, out, fixed, wanted).items():
            out[key], taken[key] = value, str(coefficients)
        warnings = _changed_files(record, out, wanted, coefficients)
    # noted: what changed an option of this command (a record's 'model: body' is no news)
    noted = {k: v for k, v in taken.items() if k in options and out[k] != options[k]}
    return Settled(out, _notes(out, noted), tuple(warnings))


def _recorded(
    record: RunRecord, out: dict[str, Any], fixed: set[str], wanted: Sequence[str]
) -> dict[str, Any]:
    """The record's values of the wanted settings not fixed by the command line or config."""
    values: dict[str, Any] = {}
    if "robot" in wanted and "robot" not in fixed:
        values |= {"robot": record.robot, "urdf": None if record.robot else record.urdf.path}
    elif "robot" in fixed and not _same_robot(record, out):
        # another robot was named: the record's limits, holds, frame and pose are the
        # recorded robot's
        fixed = fixed | {"limits", "hold", "payload_frame", "from_pose"}
    if "limits" in wanted and "limits" not in fixed and record.limits is not None:
        values["limits"] = record.limits.path
    if "model" in wanted and "model" not in fixed:
        values["model"] = record.model
    if "payload_frame" in wanted and "payload_frame" not in fixed and record.payload_frame:
        values["payload_frame"] = record.payload_frame
    limits = values.get("limits", out.get("limits"))
    if "hold" in wanted and "hold" not in fixed and record.hold:
        values["hold"] = _recorded_hold(record, limits)
    pose = None if record.from_pose is None else ",".join(map(repr, record.from_pose))
    motion = {
        "margin": record.margin,
        "from_pose": pose,
        "cycles": record.cycles,
        "output_period": record.output_period,
    }
    values |= {k: v for k, v in motion.items() if k in wanted and k not in fixed}
    return {k: v for k, v in values.items() if v is not None or k in ("robot", "urdf")}


def _same_robot(record: RunRecord, out: dict[str, Any]) -> bool:
    """Whether the robot of ``out`` may be the one recorded: the same shipped name, or a URDF
    for a run made from a URDF (an edited copy of it too: its sha256 difference is a warning)."""
    if out.get("urdf") is not None:
        return record.robot is None
    return out.get("robot") is not None and out.get("robot") == record.robot


def _recorded_hold(record: RunRecord, limits: Path | None) -> dict[str, float] | None:
    """The record's holds, for joints the limits file in use leaves out (limits units)."""
    path = shipped_file(limits, "limits") if limits is not None else None
    listed: set[str] = set()
    if path is not None and path.is_file():
        data = read_yaml(path)
        joints = data.get("joints") if isinstance(data, dict) else None
        listed = set(map(str, joints)) if isinstance(joints, dict) else set()
    held = {k: v for k, v in record.hold.items() if k not in listed}
    return held or None


def _changed_files(
    record: RunRecord, out: dict[str, Any], wanted: Sequence[str], where: Path | None
) -> list[str]:
    """Warnings for a URDF (or limits file) whose bytes differ from the recorded ones."""
    used: list[tuple[str, Path | None, str]] = []
    if "robot" in wanted:
        urdf = out.get("urdf")
        if urdf is None:
            with contextlib.suppress(ExcitError):
                urdf = find_robot(out.get("robot") or DEFAULT_ROBOT).urdf
        used.append(("URDF", urdf, record.urdf.sha256))
    if "limits" in wanted and record.limits is not None and out.get("limits") is not None:
        used.append(("limits file", shipped_file(out["limits"], "limits"), record.limits.sha256))
    notes = []
    for kind, path, sha in used:
        if path is None or not Path(path).is_file():
            continue
        if Path(path).stat().st_size > MAX_URDF_BYTES:
            continue  # its reader refuses it (the larger limit, the URDF's), unread here
        if file_sha256(Path(path)) != sha:
            notes.append(
                f"{path}: this {kind} differs from the one {where} was optimised for "
                f"(sha256 {sha[:12]}...); the trajectory may not fit this robot"
            )
    return notes


def _shown(value: Any) -> str:
    """A setting as the notes show it: a typed hold, columns or gains as the option's text."""
    if isinstance(value, Mapping):
        return ",".join(f"{k}={v!r}" for k, v in value.items())
    if isinstance(value, tuple):
        return ",".join(map(repr, value))
    return str(value)


def _notes(out: dict[str, Any], taken: dict[str, str]) -> str:
    """One line: the settings taken, grouped by the file they came from."""
    by_file: dict[str, list[str]] = {}
    for key, source in taken.items():
        if out[key] is None:
            continue
        by_file.setdefault(source, []).append(f"{key.replace('_', ' ')} {_shown(out[key])}")
    return "; ".join(f"from {src}: {', '.join(items)}" for src, items in by_file.items())
