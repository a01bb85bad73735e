"""Robot logs as the identification sees them: joint positions and torques on a uniform time
grid, SI units. Read from a log file by :mod:`excit_cli.formats.log_reader`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.errors import ShapeError

# The logged derivatives a log may hold besides q and tau (qd_<joint>, qdd_<joint> columns).
DERIVATIVES = ("qd", "qdd")
# Fewer samples than this are no log to identify from (a clock needs two steps).
MIN_ROWS = 3


@dataclass(frozen=True)
class JointLog:
    """A robot log on a uniform time grid, SI units.

    Attributes:
        path: the file it was read from (only used in messages).
        joint_names: (n,) the joints, in the order of the columns of q and tau.
        t: (N,) sample times [s], uniform (exactly, or to within 1% of dt when the stamps
            jittered slightly and were kept as logged).
        q: (N, n) positions [rad or m].
        tau: (N, n) joint torques or forces [N m or N].
        qd: (N, n) logged velocities [rad/s or m/s], or None when the file has none.
        qdd: (N, n) logged accelerations [rad/s^2 or m/s^2], or None when the file has none.
        resampled: True when the time stamps were irregular and every signal was resampled.
        skipped_count: damaged rows skipped (wrong field count, a cell not a number, a stamp
            that does not increase); at most 1 % of the rows.
        skipped_lines: the 1-based file lines of the first 20 of them.
        warnings: one-line warnings about the file (the skipped rows).
        unlogged: held joints the file has no columns for (q their held position, tau 0).
    """

    path: Path
    joint_names: tuple[str, ...]
    t: FloatArray
    q: FloatArray
    tau: FloatArray
    qd: FloatArray | None = None
    qdd: FloatArray | None = None
    resampled: bool = False
    skipped_count: int = 0
    skipped_lines: tuple[int, ...] = ()
    warnings: tuple[str, ...] = ()
    unlogged: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))
        object.__setattr__(self, "joint_names", tuple(str(n) for n in self.joint_names))
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.shape[0] < 2:
            raise ShapeError("JointLog.t", "(N,) with N >= 2", t.shape)
        object.__setattr__(self, "t", t)
        expected = (t.shape[0], len(self.joint_names))
        for name in ("q", "tau", *DERIVATIVES):
            value = getattr(self, name)
            if value is None and name in DERIVATIVES:
                continue
            value = np.asarray(value, dtype=float)
            if value.shape != expected:
                raise ShapeError(f"JointLog.{name}", "(N, n_joints)", value.shape)
            object.__setattr__(self, name, value)

    @property
    def dt(self) -> float:
        """Sample period [s]: the mean spacing, which equals the grid step on a uniform grid."""
        return float((self.t[-1] - self.t[0]) / (self.t.shape[0] - 1))

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)
