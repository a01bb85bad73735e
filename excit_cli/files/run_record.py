"""The ``run`` section of ``coefficients.yaml``: what an optimised trajectory was made for.

``excit optimize`` records the robot (its name, or none for ``--urdf``), the URDF and limits
files (absolute path and sha256), the joints ``--hold`` held (limits file units), the model,
the payload frame, and what its moves and CSVs were made with: the safety margin (a fraction of
each bound), ``--from-pose`` (limits file units, as given), the cycles and the output period
[s] (None: not given). ``check``, ``simulate``, ``identify``, ``export`` (and any later command)
take these from the coefficients file unless they are given (:func:`excit_cli.inputs.settle`).
A file written before the record existed has no ``run`` section and reads as no record; one
written before the margin, pose, cycles and output period were recorded reads them as not
given.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from excit_cli.choices import MODELS
from excit_cli.errors import ConfigError
from excit_cli.files.limits import HoldSpec, parse_hold
from excit_cli.files.resources import DEFAULT_ROBOT
from excit_cli.options import option_name
from excit_cli.yamlio import quote, read_yaml

RUN_KEYS = (
    "robot",
    "urdf",
    "limits",
    "hold",
    "model",
    "payload_frame",
    "margin",
    "from_pose",
    "cycles",
    "output_period",
)


@dataclass(frozen=True)
class FileRef:
    """A file a run read: its path (absolute in a run record) and the sha256 (hex) of its bytes
    then (of a ROS 2 bag folder: of its files' names and bytes in order)."""

    path: Path
    sha256: str


class OptimizeInputs(NamedTuple):
    """The files an optimize run read, their paths as given.

    Attributes:
        urdf: the URDF file.
        limits: the limits file (None: limits read from no file).
    """

    urdf: FileRef
    limits: FileRef | None


@dataclass(frozen=True)
class RunRecord:
    """The settings of the optimize run that wrote a coefficients file.

    Attributes:
        robot: the shipped robot's name, or None for a run given ``--urdf``.
        urdf: the URDF file read.
        limits: the limits file read.
        hold: joints ``--hold`` held, name -> value [limits file units].
        model: 'body' or 'payload'.
        payload_frame: the payload frame's name (payload model), else None.
        margin: the safety margin, a fraction of each bound (None: not recorded).
        from_pose: ``--from-pose`` as given, one value per joint or per moving joint [limits
            file units] (None: not given).
        cycles: the periods written to trajectory.csv (None: not recorded).
        output_period: ``--output-period`` [s] (None: not given).
    """

    robot: str | None
    urdf: FileRef
    limits: FileRef | None
    hold: dict[str, float]
    model: str
    payload_frame: str | None
    margin: float | None = None
    from_pose: tuple[float, ...] | None = None
    cycles: int | None = None
    output_period: float | None = None


@dataclass(frozen=True)
class Motion:
    """What an optimize run's moves and CSVs were made with (its options of these names).

    Attributes:
        margin: the safety margin, a fraction of each bound.
        from_pose: ``--from-pose`` text 'q1,q2,...' [limits file units], or None.
        cycles: periods written to trajectory.csv.
        output_period: ``--output-period`` [s], or None.
    """

    margin: float = 0.0
    from_pose: str | None = None
    cycles: int = 1
    output_period: float | None = None


def run_document(
    files: OptimizeInputs,
    model: str,
    payload_frame: str | None,
    robot: str | None,
    urdf: Path | None,
    hold: HoldSpec | None,
    motion: Motion | None = None,
) -> dict[str, Any]:
    """The ``run`` section for an optimize run.

    Args:
        files: the URDF and limits files it read.
        model, payload_frame: its model ('body' or 'payload') and payload frame (None: body).
        robot, urdf, hold: the run's ``--robot``, ``--urdf`` and ``--hold`` (text).
        motion: its margin, pose, cycles and output period (default: the options' defaults).
    """
    motion = motion or Motion()
    held = parse_hold(hold) if hold else {}

    def ref(entry: FileRef | None) -> dict[str, str] | None:
        if entry is None:
            return None
        return {"path": str(entry.path.resolve()), "sha256": entry.sha256}

    return {
        "robot": None if urdf is not None else robot or DEFAULT_ROBOT,
        "urdf": ref(files.urdf),
        "limits": ref(files.limits),
        "hold": held,
        "model": model,
        "payload_frame": payload_frame,
        "margin": motion.margin,
        "from_pose": None
        if motion.from_pose is None
        else [float(v) for v in motion.from_pose.split(",")],
        "cycles": motion.cycles,
        "output_period": motion.output_period,
    }


def read_run_record(path: Path) -> RunRecord | None:
    """The ``run`` section of a coefficients file, or None if it has none (an older file).

    Raises:
        ConfigError: the file cannot be read, or its ``run`` section is malformed.
    """
    data = read_yaml(path)
    run = data.get("run") if isinstance(data, dict) else None
    if run is None:
        return None
    if not isinstance(run, dict):
        raise ConfigError(path, "run: expected a mapping (the settings of the optimize run)")
    unknown = sorted(set(map(str, run)) - set(RUN_KEYS))
    if unknown:
        raise ConfigError(
            path, f"run: unknown key(s) {', '.join(unknown)}; valid: {', '.join(RUN_KEYS)}"
        )
    urdf = _ref(path, run.get("urdf"), "urdf")
    if urdf is None:
        raise ConfigError(path, "run.urdf: expected {path, sha256}")
    model = run.get("model", "body")
    if model not in MODELS:
        raise ConfigError(
            path, f"run.model: expected one of {', '.join(MODELS)}, got {quote(model)}"
        )
    return RunRecord(
        robot=_text(path, run.get("robot"), "robot"),
        urdf=urdf,
        limits=_ref(path, run.get("limits"), "limits"),
        hold=_hold(path, run.get("hold")),
        model=str(model),
        payload_frame=_text(path, run.get("payload_frame"), "payload_frame"),
        margin=_number(path, run.get("margin"), "margin"),
        from_pose=_pose(path, run.get("from_pose")),
        cycles=_cycles(path, run.get("cycles")),
        output_period=_number(path, run.get("output_period"), "output_period"),
    )


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number(path: Path, value: Any, key: str) -> float | None:
    if value is None:
        return None
    if not _is_number(value):
        raise ConfigError(path, f"run.{key}: expected a number, got {quote(value)}")
    return float(value)


def _pose(path: Path, value: Any) -> tuple[float, ...] | None:
    if value is None:
        return None
    if not isinstance(value, list) or not value or not all(map(_is_number, value)):
        raise ConfigError(path, f"run.from_pose: expected a list of numbers, got {quote(value)}")
    return tuple(float(v) for v in value)


def _cycles(path: Path, value: Any) -> int | None:
    if value is None:
        return None
    if not isinstance(value, int) or isinstance(value, bool):
        raise ConfigError(path, f"run.cycles: expected a whole number, got {quote(value)}")
    return value


def _text(path: Path, value: Any, key: str) -> str | None:
    if value is None or isinstance(value, str):
        return value
    raise ConfigError(path, f"run.{key}: expected a name, got {quote(value)}")


def _ref(path: Path, value: Any, key: str) -> FileRef | None:
    if value is None:
        return None
    if (
        not isinstance(value, dict)
        or set(value) != {"path", "sha256"}
        or not all(isinstance(v, str) for v in value.values())
    ):
        raise ConfigError(path, f"run.{key}: expected {{path, sha256}}, got {quote(value)}")
    return FileRef(Path(value["path"]), value["sha256"])


def _hold(path: Path, value: Any) -> dict[str, float]:
    if value is None:
        return {}
    ok = isinstance(value, dict) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value.values()
    )
    if not ok:
        raise ConfigError(path, f"run.hold: expected joint: value pairs, got {quote(value)}")
    for joint in value:  # joint names: as a URDF's (dynamics.urdf_check), none holds , or =
        problem = option_name(joint)
        if problem:
            raise ConfigError(path, f"run.hold: {quote(joint)} is not a joint name ({problem})")
    return {str(k): float(v) for k, v in value.items()}
