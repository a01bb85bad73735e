"""ROS 2 bags (rosbag2, sqlite3 or mcap storage) through the pure-Python ``rosbags`` package.

Out: one ``trajectory_msgs/msg/JointTrajectory`` message holding the whole motion (the
ros2-yaml export's message), for ``ros2 bag play`` onto the controller's topic. Written as
rosbag2 format version 8 with the ROS 2 Humble message definitions.

In: every ``sensor_msgs/msg/JointState`` message on a topic, joints matched by name to the
URDF (other joints in the messages are ignored; messages naming none of the URDF's joints, a
gripper's publisher say, are skipped; one naming a URDF joint twice is refused). Time is the
header stamp, counted from the first kept message in integer nanoseconds (t = 0 there); if
every stamp is zero (a publisher that leaves them unset), the bag's receive times are used
instead. ``position`` and ``effort`` must hold every URDF joint's value; ``velocity`` is kept
when every message has it. The values go into arrays allocated once for the topic's message
count, then through read_log's checks as a CSV's rows do, a message's 1-based index on the
topic standing for the line number in messages.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from excit_cli.budgets import human_bytes
from excit_cli.errors import LogError, OutputError, SettingsError
from excit_cli.formats.log_file import Numbers
from excit_cli.formats.playback import NS_PER_S, Playback
from excit_cli.regular import require_regular
from excit_cli.yamlio import quote

JOINT_STATE = "sensor_msgs/msg/JointState"
TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
STORAGES = ("sqlite3", "mcap")
DEFAULT_TOPIC = "/joint_states"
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


def _typestore() -> Any:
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
        OutputError: the bag cannot be written.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.errors import WriterError

    store = _typestore()
    data = trajectory_cdr(playback)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    try:
        with Writer(path, version=BAG_VERSION, storage_plugin=plugin) as writer:
            connection = writer.add_connection(topic, TRAJECTORY, typestore=store)
            writer.write(connection, 0, memoryview(data))
    except (WriterError, OSError) as exc:
        raise OutputError(f"{path}: cannot write the bag ({exc})") from exc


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


def read_joint_states(
    path: Path, joint_names: Sequence[str], topic: str
) -> tuple[Numbers, tuple[str, ...], list[str]]:
    """The samples of the JointState messages on ``topic``, in read_log's groups.

    Returns:
        (t (N, 1) [s], q (N, n), tau (N, n) and, if every message has it, qd (N, n); the
        optional groups found; a label per column for messages).

    Raises:
        LogError: an unreadable bag, no such topic, another message type, or joints missing.
    """
    names = tuple(joint_names)
    states = _messages(path, names, topic)
    rows = states.rows
    if rows < 2:
        raise LogError(
            path,
            f"{rows} JointState message(s) on {topic} name the URDF's joints "
            f"({', '.join(names)}); at least 2 are needed",
        )
    ns = states.stamps[:rows] if states.stamps[:rows].any() else states.received[:rows]
    t = ((ns - ns[0]) / 1e9).reshape(-1, 1)
    arrays = [t, states.q[:rows], states.tau[:rows]]
    optional: tuple[str, ...] = ()
    if states.velocity:
        arrays.append(states.qd[:rows])
        optional = ("qd",)
    labels = ["header.stamp"] + [
        f"{field}[{name}]"
        for field in ("position", "effort", "velocity")[: 2 + len(optional)]
        for name in names
    ]
    numbers = Numbers(tuple(np.ascontiguousarray(a) for a in arrays), np.arange(1, rows + 1))
    return numbers, optional, labels


class _States:
    """The kept messages' values, in arrays allocated once for the topic's message count.

    (Per message 16 + 24 n bytes: a list of per-message arrays took about 0.8 kB.) A bag
    holding more messages than its metadata counts (or a compressed mcap holding more than
    its bytes bound) makes the arrays grow by half.
    """

    def __init__(self, capacity: int, n: int) -> None:
        capacity = max(capacity, 2)
        self.rows, self.velocity = 0, True  # velocity: every kept message has every joint's
        self.stamps = np.empty(capacity, dtype=np.int64)  # header stamps [ns]
        self.received = np.empty(capacity, dtype=np.int64)  # the bag's receive times [ns]
        self.q, self.qd, self.tau = (np.empty((capacity, n)) for _ in range(3))

    def add(self, stamp: int, received: int, values: tuple[Any, Any, Any]) -> None:
        if self.rows == len(self.stamps):
            self._grow(self.rows + self.rows // 2)
        r = self.rows
        self.stamps[r], self.received[r] = stamp, received
        self.q[r], self.tau[r] = values[0], values[2]
        if values[1] is None:
            self.velocity = False
        elif self.velocity:
            self.qd[r] = values[1]
        self.rows += 1

    def _grow(self, capacity: int) -> None:
        for name in ("stamps", "received", "q", "qd", "tau"):
            old = getattr(self, name)
            new = np.empty((capacity, *old.shape[1:]), dtype=old.dtype)
            new[: self.rows] = old[: self.rows]
            setattr(self, name, new)


def _messages(path: Path, names: tuple[str, ...], topic: str) -> _States:
    """The stamps [ns] and (position, velocity, effort) in URDF order of the kept messages."""
    from rosbags.rosbag2 import Reader

    parts = sorted(path.iterdir()) if path.is_dir() else [path]
    for part in parts:
        require_regular(part, LogError)  # sqlite3 or mcap would wait on a FIFO forever
    # a message with position and effort for n joints holds at least 16 n bytes: a count in
    # metadata.yaml beyond the bag's bytes allocates no more than those bytes allow
    most = sum(p.stat().st_size for p in parts) // (16 * len(names))
    store = _typestore()
    try:
        with Reader(path) as reader:
            connections = _topic_connections(path, reader.connections, topic)
            count = sum(int(c.msgcount) for c in connections)
            states = _States(min(count, most), len(names))
            order: dict[tuple[str, ...], list[int] | None] = {}
            for index, (_, when, raw) in enumerate(reader.messages(connections), start=1):
                msg = store.deserialize_cdr(raw, JOINT_STATE)
                key = tuple(msg.name)
                if key not in order:
                    order[key] = _match(path, names, key, index)
                pick = order[key]
                if pick is None:
                    continue
                stamp = int(msg.header.stamp.sec) * 1_000_000_000 + msg.header.stamp.nanosec
                states.add(stamp, int(when), _values(path, msg, pick, index, len(key)))
    except LogError:
        raise
    except Exception as exc:  # rosbags raises its own errors, KeyError, struct.error, ...
        detail = " ".join(str(exc).split())  # rosbags' YAML errors span several lines
        raise LogError(path, f"cannot read the ROS 2 bag ({type(exc).__name__}: {detail})") from exc
    return states


def _topic_connections(path: Path, connections: Sequence[Any], topic: str) -> list[Any]:
    chosen = [c for c in connections if c.topic == topic]
    if not chosen:
        found = sorted({f"{c.topic} ({c.msgtype})" for c in connections}) or ["none"]
        raise LogError(
            path,
            f"no topic {topic} in the bag; its topics: {', '.join(found)} (choose with --topic)",
        )
    other = [c.msgtype for c in chosen if c.msgtype != JOINT_STATE]
    if other:
        raise LogError(path, f"{topic} carries {other[0]}, not {JOINT_STATE}")
    return chosen


def _match(
    path: Path, names: tuple[str, ...], key: tuple[str, ...], index: int
) -> list[int] | None:
    """Where each URDF joint is in a message's ``name`` list; None if it names none of them.

    A URDF joint named twice is refused: which of its values is meant cannot be known.
    """
    found = [key.index(n) if n in key else -1 for n in names]
    if all(k < 0 for k in found):
        return None
    twice = [n for n in names if key.count(n) > 1]
    if twice:
        raise LogError(
            path,
            f"JointState message {index} names {twice[0]} {key.count(twice[0])} times (it names "
            f"{_shown(key)}); each joint must be named once",
        )
    missing = [n for n, k in zip(names, found, strict=True) if k < 0]
    if missing:
        raise LogError(
            path,
            f"JointState message {index} has no {', '.join(missing)} (it names "
            f"{_shown(key)}); every URDF joint must be in each message",
        )
    return found


def _shown(names: tuple[str, ...], most: int = 12) -> str:
    """A message's names for an error: on one line (a name with a line break as its repr),
    at most ``most`` of them."""
    shown = [n if n.isprintable() else quote(n) for n in names[:most]]
    return ", ".join(shown) + (f", ... ({len(names)} names)" if len(names) > most else "")


def _values(path: Path, msg: Any, pick: list[int], index: int, width: int) -> tuple[Any, Any, Any]:
    position, velocity, effort = msg.position, msg.velocity, msg.effort
    for field, values in (("position", position), ("effort", effort)):
        if len(values) != width:
            raise LogError(
                path,
                f"JointState message {index} has {len(values)} {field} value(s) for "
                f"{width} name(s); identification needs every joint's position and effort",
            )
    qd = velocity[pick] if len(velocity) == width else None
    return position[pick], qd, effort[pick]
