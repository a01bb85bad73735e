"""ROS 2 bag logs: the ``sensor_msgs/msg/JointState`` messages on a topic (``--topic``).

Every JointState message on the topic, joints matched by name to the URDF (other joints in the
messages are ignored; messages naming none of the URDF's joints, a gripper's publisher say, are
skipped; one naming a URDF joint twice is refused). Time is the header stamp, counted from the
first kept message in integer nanoseconds (t = 0 there); if every stamp is zero (a publisher
that leaves them unset), the bag's receive times are used instead. ``position`` and ``effort``
must hold every URDF joint's value; ``velocity`` is kept when every message has it. The values
go into arrays allocated once for the topic's message count, then through read_log's checks
as a CSV's rows do, a message's 1-based index on the topic standing for the line number in
messages. A bag is a rosbag2 folder (with metadata.yaml) or a lone .db3 or .mcap file
(:func:`~excit_cli.formats.ros2_bag.is_bag`); writing one is :mod:`excit_cli.formats.ros2_bag`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from excit_cli.errors import LogError
from excit_cli.formats.log_samples import LogQuery, LogSamples
from excit_cli.formats.ros2_bag import JOINT_STATE, is_bag, typestore
from excit_cli.regular import require_regular
from excit_cli.yamlio import quote


def read_joint_states(path: Path, joint_names: Sequence[str], topic: str) -> LogSamples:
    """The samples of the JointState messages on ``topic``: t [s] from the first kept
    message, q, tau and, if every message has it, qd; a message's 1-based index as its line.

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
    t = (ns - ns[0]) / 1e9
    qd = np.ascontiguousarray(states.qd[:rows]) if states.velocity else None
    labels = ["header.stamp"] + [
        f"{field}[{name}]"
        for field in ("position", "effort", "velocity")[: 2 + (qd is not None)]
        for name in names
    ]
    q, tau = (np.ascontiguousarray(a) for a in (states.q[:rows], states.tau[:rows]))
    return LogSamples(names, t, q, tau, qd, None, tuple(labels), np.arange(1, rows + 1))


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
    store = typestore()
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


class Ros2BagLog:
    """The reader of ROS 2 bags (:mod:`excit_cli.formats.ros2_bag_log`)."""

    name = "ros2-bag"
    description = "ROS 2 bag (folder, .db3 or .mcap): JointState messages on --topic"

    def sniff(self, path: Path) -> float:
        """1 for a rosbag2 folder or a .db3 or .mcap file that exists, else 0."""
        return 1.0 if path.exists() and is_bag(path) else 0.0

    def read(self, path: Path, query: LogQuery) -> LogSamples:
        """The samples of the JointState messages on ``query.topic``.

        Raises:
            LogError: ``--columns`` given (a bag's joints are matched by name), or anything
                :func:`read_joint_states` refuses.
        """
        if query.columns is not None:
            raise LogError(path, "--columns is for CSV logs; a bag's joints are matched by name")
        return read_joint_states(path, query.joint_names, query.topic)


READER = Ros2BagLog()
