"""The CSV that Universal Robots' RTDE recorder writes, read by its header names.

UR's RTDE client library (``rtde/csv_writer.py`` of UniversalRobots/RTDE_Python_Client_Library,
used by its ``examples/record.py``) writes one header line of the recipe's field names, a
vector field as ``<name>_0`` ... ``<name>_5``, fields separated by spaces. The fields used
(names from UR's RTDE guide, units SI): ``timestamp`` [s since the controller started],
``actual_q_k`` [rad], ``actual_qd_k`` [rad/s] (kept when present), and as the torque of joint
k either ``actual_current_k`` [A], with ``--torque-scale`` giving each joint's torque constant
[N m/A], or, without it, ``target_moment_k`` [N m] (the controller's own model torque, not a
measurement). Index k is the k-th movable URDF joint in model order (base to tool on every UR
URDF). The file then goes through the log CSV reader with this mapping, so every check and
line number is the CSV's; with ``--columns`` it is read with that mapping instead.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

from excit_cli.errors import LogError
from excit_cli.formats.csv_log import read_csv
from excit_cli.formats.log_samples import LogQuery, LogSamples

UR_JOINTS = 6
_FIRST_BYTES = 1 << 20


def rtde_header(path: Path) -> list[str] | None:
    """The header fields if ``path`` is an RTDE recorder CSV (``timestamp``, ``actual_q_0``)."""
    try:
        with path.open("rb") as f:
            # utf-8-sig: a byte-order mark (spreadsheet exports) is no part of "timestamp"
            head = f.read(_FIRST_BYTES).decode("utf-8-sig", errors="replace")
    except OSError:
        return None  # the CSV reader reports it
    for line in head.splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            fields = [x for x in re.split(r"[\s,;]+", line.strip()) if x]
            return fields if {"timestamp", "actual_q_0"} <= set(fields) else None
    return None


def rtde_columns(
    path: Path, header: list[str], joint_names: Sequence[str], scaled: bool
) -> dict[str, str]:
    """The ``--columns`` mapping of an RTDE recorder CSV for these joints.

    Args:
        scaled: ``--torque-scale`` was given: the torques are ``actual_current_k`` times it.

    Raises:
        LogError: not six joints, or the torque fields are missing.
    """
    names = tuple(joint_names)
    if len(names) != UR_JOINTS:
        raise LogError(
            path,
            f"an RTDE log has {UR_JOINTS} joints (actual_q_0..5) but the robot has "
            f"{len(names)} ({', '.join(names)})",
        )
    fields = set(header)
    torque = "actual_current" if scaled else "target_moment"
    if not all(f"{torque}_{k}" in fields for k in range(UR_JOINTS)):
        hint = (
            "record actual_current in the RTDE recipe"
            if scaled
            else "record target_moment, or actual_current with --torque-scale k1,...,k6 [N m/A]"
        )
        raise LogError(path, f"the RTDE log has no {torque}_0..5 columns; {hint}")
    mapping = {"t": "timestamp"}
    for k, name in enumerate(names):
        mapping[f"q_{name}"] = f"actual_q_{k}"
        mapping[f"tau_{name}"] = f"{torque}_{k}"
    if all(f"actual_qd_{k}" in fields for k in range(UR_JOINTS)):
        mapping.update({f"qd_{name}": f"actual_qd_{k}" for k, name in enumerate(names)})
    return mapping


class RtdeLog:
    """The reader of UR RTDE recorder CSVs (:mod:`excit_cli.formats.rtde`)."""

    name = "rtde"
    description = "UR RTDE recorder CSV (timestamp, actual_q_0..5, actual_current or target_moment)"

    def sniff(self, path: Path) -> float:
        """1 for a file whose header has ``timestamp`` and ``actual_q_0``, else 0."""
        return 1.0 if path.is_file() and rtde_header(path) is not None else 0.0

    def read(self, path: Path, query: LogQuery) -> LogSamples:
        """The samples of the recorder's fields; with ``--columns``, of those it maps."""
        if query.columns is not None:
            return read_csv(path, query, query.columns)
        header = rtde_header(path)
        if header is None:  # --log-format rtde on another file
            raise LogError(path, "not an RTDE recorder CSV (no timestamp and actual_q_0 fields)")
        return read_csv(path, query, rtde_columns(path, header, query.joint_names, query.scaled))


READER = RtdeLog()
