"""What a log reader is: the protocol each one implements, what it is asked and what it returns.

A log reader is one module with one object that satisfies :class:`LogReader`, registered in
:mod:`excit_cli.formats.logs` (docs/robots.md "Adding a log format"). It says how sure it is
that a file is its format (:meth:`LogReader.sniff`) and reads the file's samples as logged
(:meth:`LogReader.read`) into :class:`LogSamples`. Every check of time, window, gaps,
magnitudes, grid, units and drive gains comes after, in
:func:`excit_cli.formats.log_reader.read_log`, the same for every format.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.errors import ShapeError
from excit_cli.formats.damaged_rows import Skipped


@dataclass(frozen=True)
class LogQuery:
    """What a reader is asked for.

    Attributes:
        joint_names: (n,) the joints to read, in the order wanted (the URDF's movable joints).
        columns: ``--columns`` parsed: canonical name (``t``, ``q_<joint>``, ...) -> the file's
            name or 0-based index; None: not given (a format that has no columns refuses it).
        topic: ``--topic``, the ROS 2 topic of the JointState messages.
        scaled: ``--torque-scale`` was given (an RTDE log's torques are then its currents).
        held: joints held still whose columns a log may lack (they are then ``absent``).
    """

    joint_names: tuple[str, ...]
    columns: Mapping[str, str] | None
    topic: str
    scaled: bool = False
    held: tuple[str, ...] = ()


@dataclass(frozen=True)
class LogSamples:
    """A log's samples as its file holds them: not yet checked in time, windowed or in SI.

    Attributes:
        joint_names: (m,) the joints logged, in the order of the columns: the query's
            joints less ``absent``.
        t: (N,) time stamps [s], as logged (their order is checked after).
        q: (N, m) positions [rad or deg (``--units``); m for a prismatic joint].
        tau: (N, m) torques as logged [N m or N, or the drive's unit before ``--torque-scale``].
        qd: (N, m) logged velocities [q's unit /s], or None when the file has none.
        qdd: (N, m) logged accelerations [q's unit /s^2], or None when the file has none.
        labels: how messages name each column: t's, then q's, tau's and the optional ones',
            ``1 + m (2 + optional)`` of them.
        linenos: (N,) each sample's 1-based line (a bag's: its message's index), for messages.
        rows: (N,) each sample's 0-based data-row index, damaged rows counted (the rows of
            ``LOG@rows=FIRST:STOP``); None: ``linenos - 1``.
        skipped: the damaged rows left out (not among the N).
        absent: held joints of the query the file has no columns for.
    """

    joint_names: tuple[str, ...]
    t: FloatArray
    q: FloatArray
    tau: FloatArray
    qd: FloatArray | None
    qdd: FloatArray | None
    labels: tuple[str, ...]
    linenos: NDArray[np.int64]
    rows: NDArray[np.int64] | None = None
    skipped: Skipped = field(default_factory=Skipped)
    absent: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)  # a float64 view stays a view: no copy
        if t.ndim != 1:
            raise ShapeError("LogSamples.t", "(N,)", t.shape)
        expected = (t.shape[0], len(self.joint_names))
        for name in ("q", "tau", "qd", "qdd"):
            value = getattr(self, name)
            if value is None and name in ("qd", "qdd"):
                continue
            if np.shape(value) != expected:
                raise ShapeError(f"LogSamples.{name}", "(N, m)", np.shape(value))
        for name in ("linenos", "rows"):
            value = getattr(self, name)
            if value is not None and np.shape(value) != (t.shape[0],):
                raise ShapeError(f"LogSamples.{name}", "(N,)", np.shape(value))
        if len(self.labels) != 1 + len(self.joint_names) * len(self.groups()[1:]):
            raise ShapeError("LogSamples.labels", "1 + m (2 + optional)", (len(self.labels),))
        object.__setattr__(self, "t", t)

    @property
    def optional(self) -> tuple[str, ...]:
        """The optional groups the file has: ``("qd",)``, ``("qd", "qdd")``, ..."""
        return tuple(name for name in ("qd", "qdd") if getattr(self, name) is not None)

    def groups(self) -> tuple[tuple[str, FloatArray], ...]:
        """(name, samples) of t (as (N, 1)), q, tau and the optional groups, in that order."""
        found = [(name, getattr(self, name)) for name in ("q", "tau", *self.optional)]
        return (("t", self.t.reshape(-1, 1)), *found)

    def data_rows(self) -> NDArray[np.int64]:
        """(N,) each sample's 0-based data-row index."""
        return self.linenos - 1 if self.rows is None else self.rows


class LogReader(Protocol):
    """A reader of one log format; the file's contents choose it (``--log-format`` forces one)."""

    @property
    def name(self) -> str:
        """Its ``--log-format`` name."""
        ...

    @property
    def description(self) -> str:
        """What it reads, in a few words (``--help``, the manual)."""
        ...

    def sniff(self, path: Path) -> float:
        """How sure it is that ``path`` is its format: 0 (not it) to 1 (certainly it).

        Never raises: a file it cannot open is 0, and the reader chosen says what is wrong.
        """
        ...

    def read(self, path: Path, query: LogQuery) -> LogSamples:
        """The samples of ``path``.

        Raises:
            LogError: the file is not readable as this format, or lacks what the query asks.
        """
        ...
