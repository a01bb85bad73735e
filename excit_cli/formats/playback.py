"""The motion a robot is sent: approach, the trajectory's whole cycles, retreat, on one grid.

Every row sits at t = n * dt from the start (dt the controller period, a whole number of
nanoseconds, so ``time_from_start`` is exact in integers). The approach ends at q(0) at rest
and the trajectory starts there, so that row is written once (the trajectory's); the closing
row at t_a + cycles * T is the retreat's first row (q(0) at rest), or, without a retreat, the
trajectory's first row again (it is periodic). Moves are those of ``excit optimize
--from-pose`` (:mod:`excit_cli.trajectory.moves`), evaluated the same way.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from decimal import Decimal

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.budgets import CHUNK_ROWS, MAX_OUTPUT_ROWS, check_rows, steps
from excit_cli.domain.limits import JointLimits
from excit_cli.errors import SettingsError
from excit_cli.trajectory.fourier import FourierCoefficients
from excit_cli.trajectory.moves import RestToRest, rest_to_rest
from excit_cli.trajectory.sampling import whole_count

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class Playback:
    """The sampled motion, SI units.

    Attributes:
        joint_names: (n,) the URDF's movable joints, in model order.
        step_ns: the controller period dt [ns].
        q, qd, qdd: (n, rows) positions [rad or m], velocities [/s], accelerations [/s^2].
        approach, retreat: the rest-to-rest moves (None without ``--from-pose``).
        coefficients: the trajectory.
        cycles: periods played.
        approach_rows: rows before the trajectory's first (the approach without its end row).
        trajectory_rows: rows of the trajectory (cycles * T / dt).
    """

    joint_names: tuple[str, ...]
    step_ns: int
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    approach: RestToRest | None
    retreat: RestToRest | None
    coefficients: FourierCoefficients
    cycles: int
    approach_rows: int
    trajectory_rows: int

    @property
    def step(self) -> float:
        """dt [s]."""
        return self.step_ns / NS_PER_S

    @property
    def rows(self) -> int:
        return int(self.q.shape[1])

    def time_ns(self) -> NDArray[np.int64]:
        """(rows,) time from the start [ns], exact integers."""
        return np.arange(self.rows, dtype=np.int64) * np.int64(self.step_ns)


def step_nanoseconds(step: float) -> int:
    """The output period as a whole number of nanoseconds.

    Raises:
        SettingsError: not positive, or not a whole number of ns (time_from_start would drift).
    """
    exact = Decimal(repr(float(step))) * NS_PER_S
    if not (np.isfinite(step) and step > 0) or exact != exact.to_integral_value():
        raise SettingsError(
            f"--output-period {step:g} s is not a positive whole number of nanoseconds; "
            "ROS 2 durations count whole nanoseconds"
        )
    return int(exact)


def build_playback(
    coeffs: FourierCoefficients,
    limits: JointLimits,
    step: float,
    cycles: int,
    from_pose: FloatArray | None = None,
    margin: float = 0.0,
    check_rows_of: Callable[[int], None] | None = None,
) -> Playback:
    """Sample the approach, ``cycles`` periods of the trajectory and the retreat at ``step``.

    Args:
        check_rows_of: called with the number of rows before they are sampled (a format's own
            size limit: :func:`excit_cli.formats.ros2_bag.check_bag_size`).

    Raises:
        SettingsError: a period ``step`` does not divide, a pose outside the limits, or more
            rows than a written table (or the format) may have.
    """
    step_ns = step_nanoseconds(step)
    if cycles < 1:
        raise SettingsError(f"--cycles must be at least 1, got {cycles}")
    per_period = whole_count(coeffs.period, step, "output period")
    check_rows(
        f"--output-period {step:g} s over {cycles} cycle(s) of {coeffs.period:g} s",
        float(per_period) * cycles,
        "the exported trajectory",
        MAX_OUTPUT_ROWS,
    )
    start = coeffs.position()(0.0)
    approach = retreat = None
    if from_pose is not None:
        approach = rest_to_rest(from_pose, start, limits, step, margin)
        retreat = rest_to_rest(start, from_pose, limits, step, margin)
        check_rows(
            f"--from-pose: the {approach.duration:g} s move at --output-period {step:g} s",
            2 * steps(approach.duration, step) + per_period * cycles,
            "the exported motion",
            MAX_OUTPUT_ROWS,
        )
    traj = per_period * cycles
    before = 0 if approach is None else approach.rows(step) - 1  # its end is the trajectory's
    after = 1 if retreat is None else retreat.rows(step)  # the closing row
    if check_rows_of is not None:
        check_rows_of(before + traj + after)
    # allocated once and filled a block at a time: the motion is never held in pieces as well
    q, qd, qdd = (np.empty((len(limits.joint_names), before + traj + after)) for _ in range(3))

    def blocks() -> Iterator[tuple[int, tuple[FloatArray, ...]]]:
        if approach is not None:
            yield from _move(approach, step, 0, before)
        for first in range(0, traj, CHUNK_ROWS):  # trajectory.csv's chunks: the same values
            j = np.arange(first, min(first + CHUNK_ROWS, traj))
            yield before + first, coeffs.evaluate(np.asarray(step * j, dtype=np.float64))
        if retreat is not None:
            yield from _move(retreat, step, before + traj, after)

    for first, values in blocks():
        for whole, part in zip((q, qd, qdd), values[-3:], strict=True):
            whole[:, first : first + part.shape[1]] = part
    if retreat is None:  # the closing row: the trajectory's first again (it is periodic)
        for whole in (q, qd, qdd):
            whole[:, -1] = whole[:, 0]
    return Playback(
        limits.joint_names,
        step_ns,
        q,
        qd,
        qdd,
        approach,
        retreat,
        coeffs,
        cycles,
        before,
        traj,
    )


def _move(
    move: RestToRest, step: float, at: int, rows: int
) -> Iterator[tuple[int, tuple[FloatArray, ...]]]:
    """The first ``rows`` rows of a move's samples, in blocks, placed from row ``at``."""
    first = 0
    for values in move.blocks(step, CHUNK_ROWS):
        keep = min(values[0].shape[0], rows - first)
        if keep > 0:
            yield at + first, tuple(v[..., :keep] for v in values)
        first += values[0].shape[0]
