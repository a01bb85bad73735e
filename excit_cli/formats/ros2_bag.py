"""ROS 2 bags (rosbag2, sqlite3 or mcap storage) through the pure-Python ``rosbags`` package.

Out (here): one ``trajectory_msgs/msg/JointTrajectory`` message holding the whole motion (the
ros2-yaml export's message), for ``ros2 bag play`` onto the controller's topic. Written as
rosbag2 format version 8 with the ROS 2 Humble message definitions.

In (:mod:`excit_cli.formats.ros2_bag_log`): the ``sensor_msgs/msg/JointState`` messages on a
topic. Both use the names, the topic check and the message definitions here.
"""

from __future__ import annotations

import errno
import re
import struct
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from excit_cli.budgets import human_bytes, room_left
from excit_cli.choices import DEFAULT_TOPIC
from excit_cli.errors import OutputError, SettingsError, UnknownChoiceError
from excit_cli.formats.export_format import DEFAULT_PERIOD, ExportOptions
from excit_cli.formats.playback import NS_PER_S, Playback
from excit_cli.yamlio import quote

JOINT_STATE = "sensor_msgs/msg/JointState"
TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
STORAGES = ("sqlite3", "mcap")
# ros2_control's joint_trajectory_controller subscribes here (its name in most set-ups).
DEFAULT_OUT_TOPIC = "/joint_trajectory_controller/joint_trajectory"
BAG_VERSION: Literal[8] = 8


# A ROS 2 topic name as a bag records it (fully qualified or relative, substitutions expanded):
# tokens of letters, digits and '_', none starting with a digit, separated by single '/'.
_TOPIC = re.compile(r"/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*")


def check_topic(topic: str) -> None:
    """Refuse a ``--topic`` that no ROS 2 topic can have (``''``, ``'/a b'``, ``'/x/'``).

    Raises:
        SettingsError: the name and the rules.
    """
    if _TOPIC.fullmatch(topic) is None:
        raise SettingsError(
            f"--topic {quote(topic)} is not a ROS 2 topic name (tokens of letters, digits and "
            "'_' separated by '/', none starting with a digit, no '/' at the end), e.g. "
            f"{DEFAULT_TOPIC}"
        )


def typestore() -> Any:
    """rosbags' message definitions of ROS 2 Humble."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def is_bag(path: Path) -> bool:
    """A rosbag2 folder (it has metadata.yaml), or a lone .mcap or .db3 storage file."""
    if path.is_dir():
        return (path / "metadata.yaml").is_file()
    return path.suffix.lower() in (".mcap", ".db3")


# SQLite's largest blob (SQLITE_MAX_LENGTH, 1e9 bytes by default); the bag's one message is
# held whole by the writer and by ros2 bag play, so mcap storage keeps the same bound. At 6
# joints that is 5.6 million points (13 min at 8 ms, 3 h at 2 ms cycles... of a 1 kHz grid).
MAX_MESSAGE_BYTES = 1_000_000_000


def write_trajectory_bag(path: Path, playback: Playback, topic: str, storage: str) -> None:
    """Write ``playback`` as one JointTrajectory message on ``topic`` into the bag ``path``.

    Raises:
        OSError: the file system refused a write (a full disk, a file size limit), SQLite's
            errors among them (a full disk is its "database or disk is full", a file size
            limit its "disk I/O error"), with the room there is
            (:func:`~excit_cli.budgets.room_left`): the output folder reports it (it names
            the bag the user asked for, not its staging path).
        OutputError: rosbags refused the bag.
    """
    import sqlite3

    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.errors import WriterError

    store = typestore()
    data = trajectory_cdr(playback)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    try:
        with Writer(path, version=BAG_VERSION, storage_plugin=plugin) as writer:
            connection = writer.add_connection(topic, TRAJECTORY, typestore=store)
            writer.write(connection, 0, memoryview(data))
    except sqlite3.Error as exc:  # raised by the commit as the writer closes
        room = room_left(path.parent)
        raise OSError(errno.EIO, f"SQLite: {exc}" + (f"; {room}" if room else "")) from exc
    except WriterError as exc:
        raise OutputError(f"{path.name}: cannot write the bag ({exc})") from exc


def message_bytes(rows: int, joint_names: Sequence[str]) -> int:
    """The size of the JointTrajectory message of ``rows`` points [bytes] (CDR, as written)."""
    prefix, point = len(_prefix(joint_names, rows)), 32 + 24 * len(joint_names)
    return prefix + point * rows + (4 if rows and (prefix - 4) % 8 == 0 else 0)


def check_bag_size(rows: int, joint_names: Sequence[str]) -> None:
    """Refuse a motion whose one message would be larger than :data:`MAX_MESSAGE_BYTES`.

    Raises:
        SettingsError: the size and the limit, and how many points fit.
    """
    names = tuple(joint_names)
    size = message_bytes(rows, names)
    if size > MAX_MESSAGE_BYTES:
        fit = (MAX_MESSAGE_BYTES - message_bytes(0, joint_names) - 4) // (32 + 24 * len(names))
        raise SettingsError(
            f"--format ros2-bag: {rows} points make a JointTrajectory message of about "
            f"{human_bytes(size)}; the limit is {human_bytes(MAX_MESSAGE_BYTES)} (SQLite's "
            f"largest blob), {fit} points of {len(joint_names)} joints: use a longer "
            "--output-period or fewer --cycles"
        )


def trajectory_cdr(playback: Playback) -> bytearray:
    """The JointTrajectory message of ``playback``, serialised as rosbags' ``serialize_cdr``
    does (little-endian CDR), its points filled by numpy instead of one object each.

    Each point is four float64 sequences (positions, velocities, accelerations; effort empty)
    and a Duration. A sequence's count is 4-aligned and its doubles 8-aligned (relative to the
    end of the 4-byte encapsulation header); an empty one is not padded. A point starting at
    an offset of 4 mod 8 takes 32 + 24 n bytes and the next one starts at 4 mod 8 again; one
    starting at 0 mod 8 (possibly the first) takes 4 more.
    """
    names, n, rows = playback.joint_names, len(playback.joint_names), playback.rows
    prefix = _prefix(names, rows)
    data = bytearray(message_bytes(rows, names))
    first = len(data) - len(prefix) - (32 + 24 * n) * (rows - 1)
    data[: len(prefix)] = prefix
    times = playback.time_ns()
    values = (playback.q, playback.qd, playback.qdd)
    for start, stride, chosen in (
        (len(prefix), first, slice(0, 1)),
        (len(prefix) + first, 32 + 24 * n, slice(1, rows)),
    ):
        count = len(range(rows)[chosen])
        if count == 0:
            continue
        offset = start
        for field in values:
            _strided(data, offset, stride, (count,), "<u4")[:] = n
            offset += 4
            offset += (-(offset - 4)) % 8  # the doubles are 8-aligned
            _strided(data, offset, stride, (count, n), "<f8")[:] = field[:, chosen].T
            offset += 8 * n
        _strided(data, offset, stride, (count,), "<u4")[:] = 0  # effort: none
        sec, nanosec = np.divmod(times[chosen], NS_PER_S)
        _strided(data, offset + 4, stride, (count,), "<i4")[:] = sec
        _strided(data, offset + 8, stride, (count,), "<u4")[:] = nanosec
    return data


def _strided(
    data: bytearray, offset: int, stride: int, shape: tuple[int, ...], dtype: str
) -> NDArray[Any]:
    """A view of ``data``: ``shape[0]`` items ``stride`` bytes apart from ``offset``."""
    strides = (stride, np.dtype(dtype).itemsize)[: len(shape)]
    return np.ndarray(shape, dtype=dtype, buffer=data, offset=offset, strides=strides)


def _prefix(joint_names: Sequence[str], rows: int) -> bytes:
    """The message up to its first point: encapsulation, header, joint names, point count."""
    out = bytearray(b"\x00\x01\x00\x00")  # CDR, little-endian
    out += struct.pack("<iiI", 0, 0, 1) + b"\x00"  # stamp 0, frame_id ''
    out += b"\x00" * (-(len(out) - 4) % 4)
    out += struct.pack("<I", len(joint_names))
    for name in joint_names:
        raw = name.encode() + b"\x00"
        out += struct.pack("<I", len(raw)) + raw
        out += b"\x00" * (-(len(out) - 4) % 4)
    return bytes(out + struct.pack("<I", rows))


class Ros2Bag:
    """``--format ros2-bag``: the JointTrajectory message in a rosbag2 folder."""

    name = "ros2-bag"
    description = "the JointTrajectory message in a rosbag2 folder (ros2 bag play)"
    period = DEFAULT_PERIOD

    def own_options(self, options: ExportOptions) -> tuple[str, ...]:
        """--topic and --storage, if either is given."""
        given = options.topic is not None or options.storage != STORAGES[0]
        return ("--topic", "--storage") if given else ()

    def check(self, options: ExportOptions, out: Path) -> None:
        """Refuse an unknown storage, a topic no ROS 2 topic can have, and an ``out`` that
        exists (a bag folder is never overwritten)."""
        if options.storage not in STORAGES:
            raise UnknownChoiceError("storage", options.storage, STORAGES)
        if options.topic is not None:
            check_topic(options.topic)
        if out.exists() or out.is_symlink():
            raise SettingsError(f"{out} exists; a bag folder is never overwritten: remove it first")

    def row_check(self, joint_names: Sequence[str]) -> Callable[[int], None] | None:
        """:func:`check_bag_size`: the one message's size."""
        return partial(check_bag_size, joint_names=joint_names)

    def write(self, target: Path, playback: Playback, options: ExportOptions) -> None:
        """Write the bag folder ``target``."""
        write_trajectory_bag(target, playback, options.topic or DEFAULT_OUT_TOPIC, options.storage)


EXPORT = Ros2Bag()
