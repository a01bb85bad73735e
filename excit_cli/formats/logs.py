"""Which reader a log goes to: a ROS 2 bag, a UR RTDE recorder CSV, or excit's log CSV.

:func:`excit_cli.formats.log_reader.read_log` calls :func:`read_any` for the samples
of a log; whatever the format, they then pass the same checks (time, window, gaps,
magnitudes, uniform grid, units, drive gains).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from excit_cli.errors import LogError
from excit_cli.formats.log_file import Numbers
from excit_cli.formats.ros2_bag import is_bag, read_joint_states
from excit_cli.formats.rtde import rtde_columns, rtde_header

Samples = tuple[Numbers, tuple[str, ...], list[str]]
CsvReader = Callable[[Path, tuple[str, ...], Mapping[str, str] | None], Samples]


def read_any(
    path: Path,
    names: tuple[str, ...],
    columns: Mapping[str, str] | None,
    topic: str,
    scaled: bool,
    read_csv: CsvReader,
) -> Samples:
    """The samples of ``path`` in read_log's groups (t, q, tau, optional qd/qdd).

    Args:
        topic: the JointState topic of a bag.
        scaled: ``--torque-scale`` was given (an RTDE log's torques are then its currents).
        read_csv: read_log's own CSV reader, given a column mapping.

    Raises:
        LogError: ``--columns`` with a bag, or anything its reader refuses.
    """
    if path.exists() and is_bag(path):
        if columns is not None:
            raise LogError(path, "--columns is for CSV logs; a bag's joints are matched by name")
        return read_joint_states(path, names, topic)
    if columns is None and path.is_file():
        header = rtde_header(path)
        if header is not None:
            return read_csv(path, names, rtde_columns(path, header, names, scaled))
    return read_csv(path, names, columns)
