"""``excit export``: a coefficients.yaml as what a robot controller plays.

Formats (:mod:`excit_cli.formats`): ``ros2-yaml`` (a trajectory_msgs/msg/JointTrajectory
message as YAML), ``ros2-bag`` (that message in a rosbag2 folder) and ``urscript`` (a UR
program evaluating the series itself with servoj). The trajectory is checked against its
limits first (continuous time, as ``excit check``): a violating one is refused, nothing is
written. ``--from-pose`` adds the approach and retreat moves of ``excit optimize``. The file
(or bag folder) is written through a staging folder and moved into place when complete.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path

from excit_cli.commands.check import check_coefficients
from excit_cli.errors import SettingsError, UnknownChoiceError
from excit_cli.files.limits import HoldSpec
from excit_cli.files.outfolder import atomic_outputs, claim_output_dir
from excit_cli.files.outputs import read_coefficients
from excit_cli.formats.playback import Playback, build_playback
from excit_cli.formats.ros2_bag import (
    DEFAULT_OUT_TOPIC,
    STORAGES,
    check_bag_size,
    check_topic,
    write_trajectory_bag,
)
from excit_cli.formats.ros2_trajectory import write_trajectory_yaml
from excit_cli.formats.urscript import check_servo, urscript
from excit_cli.inputs import resolve_inputs
from excit_cli.trajectory.moves import parse_pose

FORMATS = ("ros2-yaml", "ros2-bag", "urscript")
DEFAULT_PERIOD = 0.008  # [s] optimize's default sample period
URSCRIPT_PERIOD = 0.002  # [s] the e-Series controller's 500 Hz


@dataclass(frozen=True)
class ExportRequest:
    """Everything ``excit export`` is asked to do (each field is the option of its name).

    Attributes:
        coefficients: the coefficients.yaml of an optimize run.
        format: one of :data:`FORMATS`.
        out: the file to write (a folder for ros2-bag; must not exist).
        robot, urdf: a shipped robot's name, or a URDF path (which wins; needs ``limits``).
        limits: a limits YAML; defaults to the robot's config for ``model``.
        model: 'body' or 'payload': which shipped limits are the default.
        hold: ``joint=value,...`` for joints the limits leave out (limits file units).
        from_pose: the robot's current pose ``q1,q2,...`` (limits file units): adds the
            approach and retreat moves.
        margin: the safety margin of the moves, a fraction of each bound in [0, 1).
        output_period: dt [s]; None for the format's default.
        cycles: periods played.
        topic: ros2-bag's topic; None for :data:`DEFAULT_OUT_TOPIC`.
        storage: ros2-bag's storage, 'sqlite3' | 'mcap'.
        lookahead_time: urscript: servoj's lookahead_time [s].
        gain: urscript: servoj's gain.
    """

    coefficients: Path
    format: str
    out: Path
    robot: str | None = None
    urdf: Path | None = None
    limits: Path | None = None
    model: str = "body"
    hold: HoldSpec | None = None
    from_pose: str | None = None
    margin: float = 0.0
    output_period: float | None = None
    cycles: int = 1
    topic: str | None = None
    storage: str = "sqlite3"
    lookahead_time: float = 0.1
    gain: float = 300.0


@dataclass(frozen=True)
class ExportOutcome:
    """What was written.

    Attributes:
        playback: the motion played: approach, cycles, retreat on one time grid.
        path: the file (or bag folder) written.
    """

    playback: Playback
    path: Path

    def summary(self) -> str:
        """What was written and when each part starts [s from the first point]."""
        p = self.playback
        moves = p.approach.duration if p.approach is not None else 0.0
        back = p.retreat.duration if p.retreat is not None else 0.0
        cycles = p.cycles * p.coefficients.period
        return (
            f"wrote {self.path}: {p.rows} points every {p.step:g} s; approach 0 to {moves:g} s, "
            f"trajectory ({p.cycles} cycle(s)) {moves:g} to {moves + cycles:g} s, retreat "
            f"{back:g} s, end at {(p.rows - 1) * p.step:g} s"
        )


def run_export(request: ExportRequest) -> ExportOutcome:
    """Check the trajectory against its limits, sample it, and write it in the format asked.

    Raises:
        ExcitError: bad options, a trajectory outside its limits, or an unwritable output.
    """
    _check_request(request)
    _, limits = resolve_inputs(
        request.robot, request.urdf, request.limits, request.model, request.hold
    )
    coeffs = read_coefficients(request.coefficients, limits.joint_names)
    checked = check_coefficients(coeffs, limits)
    if not checked.ok:
        raise SettingsError(
            f"{request.coefficients}: the trajectory violates its limits "
            f"({checked.violations()[0]}); see excit check; nothing exported"
        )
    pose = parse_pose(request.from_pose, limits) if request.from_pose else None
    default = URSCRIPT_PERIOD if request.format == "urscript" else DEFAULT_PERIOD
    step = default if request.output_period is None else request.output_period
    out = request.out
    # claimed before the sampling: a folder it cannot write fails now (a size refused by
    # build_playback leaves no folder either: the claim removes the folders it made)
    with claim_output_dir(out.parent):
        bag = request.format == "ros2-bag"
        size = partial(check_bag_size, joint_names=limits.joint_names) if bag else None
        playback = build_playback(coeffs, limits, step, request.cycles, pose, request.margin, size)
        with atomic_outputs(out.parent, (out.name,), out) as stage:
            target = stage / out.name
            if request.format == "ros2-bag":
                topic = request.topic or DEFAULT_OUT_TOPIC
                write_trajectory_bag(target, playback, topic, request.storage, out)
            elif request.format == "ros2-yaml":
                with target.open("w") as f:
                    write_trajectory_yaml(f, playback)
            else:
                target.write_text(urscript(playback, request.lookahead_time, request.gain))
    return ExportOutcome(playback, out)


def _check_request(request: ExportRequest) -> None:
    """Refuse contradicting or out-of-range options before any file is read."""
    if request.format not in FORMATS:
        raise UnknownChoiceError("format", request.format, FORMATS)
    if request.storage not in STORAGES:
        raise UnknownChoiceError("storage", request.storage, STORAGES)
    if not 0.0 <= request.margin < 1.0:
        raise SettingsError(f"--margin must be in [0, 1), got {request.margin:g}")
    if request.format == "urscript":
        check_servo(request.lookahead_time, request.gain)
    if request.format != "ros2-bag" and (request.topic is not None or request.storage != "sqlite3"):
        raise SettingsError("--topic and --storage are for --format ros2-bag")
    if request.topic is not None:
        check_topic(request.topic)
    out = request.out
    if request.format == "ros2-bag":
        if out.exists() or out.is_symlink():
            raise SettingsError(f"{out} exists; a bag folder is never overwritten: remove it first")
    elif out.is_dir():
        raise SettingsError(f"{out} is a folder; --out names the file to write")
