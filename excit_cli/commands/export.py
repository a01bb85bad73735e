"""``excit export``: a coefficients.yaml as what a robot controller plays.

Formats (:data:`excit_cli.formats.exports.EXPORT_FORMATS`): ``ros2-yaml`` (a
trajectory_msgs/msg/JointTrajectory message as YAML), ``ros2-bag`` (that message in a rosbag2
folder), ``urscript`` (a UR program evaluating the series itself with servoj). The trajectory
is checked against its limits first (continuous time, as ``excit check``): a violating one is
refused, nothing is written. ``--from-pose`` adds the approach and retreat moves of ``excit
optimize``. The file (or bag folder) is written through a staging folder and moved into place
when complete.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from excit_cli.commands.check import check_coefficients
from excit_cli.errors import SettingsError
from excit_cli.events import Events
from excit_cli.files.limits import HoldSpec
from excit_cli.files.outfolder import atomic_outputs, claim_output_dir
from excit_cli.files.outputs import read_coefficients
from excit_cli.formats.export_format import ExportFormat, ExportOptions
from excit_cli.formats.exports import check_export_options, get_export_format
from excit_cli.formats.playback import Playback, build_playback
from excit_cli.inputs import resolve_inputs
from excit_cli.trajectory.moves import parse_pose


@dataclass(frozen=True)
class ExportRequest:
    """Everything ``excit export`` is asked to do (each field is the option of its name).

    Attributes:
        coefficients: the coefficients.yaml of an optimize run.
        format: a name of :data:`excit_cli.formats.exports.EXPORT_FORMATS`.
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
        topic: ros2-bag's topic; None for its default (``formats.ros2_bag.DEFAULT_OUT_TOPIC``).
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

    @property
    def options(self) -> ExportOptions:
        """The options that belong to one format or another."""
        return ExportOptions(self.topic, self.storage, self.lookahead_time, self.gain)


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


def run_export(request: ExportRequest, events: Events | None = None) -> ExportOutcome:
    """Check the trajectory against its limits, sample it, and write it in the format asked.

    Args:
        events: the shape of every command; an export tells none (a trajectory outside its
            limits is refused, not warned about).

    Raises:
        ExcitError: bad options, a trajectory outside its limits, or an unwritable output.
    """
    chosen = _check_request(request)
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
    step = chosen.period if request.output_period is None else request.output_period
    out = request.out
    # claimed before the sampling: a folder it cannot write fails now (a size refused by
    # build_playback leaves no folder either: the claim removes the folders it made)
    with claim_output_dir(out.parent):
        size = chosen.row_check(limits.joint_names)
        playback = build_playback(coeffs, limits, step, request.cycles, pose, request.margin, size)
        with atomic_outputs(out.parent, (out.name,), out) as stage:
            chosen.write(stage / out.name, playback, request.options)
    return ExportOutcome(playback, out)


def _check_request(request: ExportRequest) -> ExportFormat:
    """The format asked, after refusing contradicting or out-of-range options (before any
    file is read)."""
    chosen = get_export_format(request.format)
    if not 0.0 <= request.margin < 1.0:
        raise SettingsError(f"--margin must be in [0, 1), got {request.margin:g}")
    check_export_options(chosen, request.options)
    chosen.check(request.options, request.out)
    return chosen
