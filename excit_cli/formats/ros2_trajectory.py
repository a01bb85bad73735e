"""``trajectory_msgs/msg/JointTrajectory`` as the YAML that ``ros2 topic pub`` takes.

The document is the message itself (``header``, ``joint_names``, ``points``), so it is the
message argument of ``ros2 topic pub`` and the ``trajectory`` field of a
``control_msgs/action/FollowJointTrajectory`` goal. Joint names and their order are the URDF's
movable joints (held ones included, at their value); positions [rad or m], velocities [/s],
accelerations [/s^2]; ``time_from_start`` {sec, nanosec} is exact: n * dt in integer
nanoseconds. The header stamp is zero, which ros2_control's joint_trajectory_controller reads as
"start on arrival". Floats are written with ``repr`` (they read back exactly) and always
carry a decimal point, so YAML 1.1 readers (PyYAML) read ``1.0e-05`` as a number too.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TextIO

from excit_cli.arrays import FloatArray
from excit_cli.formats.export_format import DEFAULT_PERIOD, ExportOptions, check_file_out
from excit_cli.formats.playback import NS_PER_S, Playback

MESSAGE_TYPE = "trajectory_msgs/msg/JointTrajectory"


def yaml_float(value: float) -> str:
    """A float YAML 1.1 and 1.2 both read as this exact number (``repr`` with a point)."""
    text = repr(float(value))
    if "e" in text and "." not in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def _flow(values: FloatArray) -> str:
    return "[" + ", ".join(yaml_float(v) for v in values) + "]"


def _name(text: str) -> str:
    """A joint name as a YAML double-quoted string (URDF names may hold any character)."""
    escaped = text.replace("\\", "\\\\").replace('"', '\\"')
    return f'"{escaped}"'


def trajectory_lines(playback: Playback) -> Iterator[str]:
    """The YAML document, line by line (each ends with a newline)."""
    yield f"# {MESSAGE_TYPE} written by excit: positions rad (m), velocities rad/s (m/s),\n"
    yield "# accelerations rad/s^2 (m/s^2), time_from_start from the first point\n"
    yield "header:\n  stamp: {sec: 0, nanosec: 0}\n  frame_id: ''\n"
    yield "joint_names: [" + ", ".join(_name(n) for n in playback.joint_names) + "]\n"
    yield "points:\n"
    times = playback.time_ns()
    q, qd, qdd = playback.q, playback.qd, playback.qdd
    for r in range(playback.rows):
        sec, nanosec = divmod(int(times[r]), NS_PER_S)
        yield (
            f"- positions: {_flow(q[:, r])}\n"
            f"  velocities: {_flow(qd[:, r])}\n"
            f"  accelerations: {_flow(qdd[:, r])}\n"
            "  effort: []\n"
            f"  time_from_start: {{sec: {sec}, nanosec: {nanosec}}}\n"
        )


def write_trajectory_yaml(f: TextIO, playback: Playback) -> None:
    """Write the JointTrajectory YAML of ``playback`` to ``f``."""
    f.writelines(trajectory_lines(playback))


class Ros2Yaml:
    """``--format ros2-yaml``: the JointTrajectory message as YAML, one file."""

    name = "ros2-yaml"
    description = "trajectory_msgs/msg/JointTrajectory as YAML (ros2 topic pub, action goals)"
    period = DEFAULT_PERIOD

    def own_options(self, options: ExportOptions) -> tuple[str, ...]:
        """None: it takes no option of its own."""
        return ()

    def check(self, options: ExportOptions, out: Path) -> None:
        """Refuse an ``out`` that is a folder."""
        check_file_out(out)

    def row_check(self, joint_names: Sequence[str]) -> Callable[[int], None] | None:
        """None: a YAML file has no bound of its own."""
        return None

    def write(self, target: Path, playback: Playback, options: ExportOptions) -> None:
        """Write the YAML document to ``target``."""
        with target.open("w") as f:
            write_trajectory_yaml(f, playback)


EXPORT = Ros2Yaml()
