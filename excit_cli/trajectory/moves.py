"""On-site moves around an excitation trajectory: approach, retreat and a slow dry run.

The approach goes from the robot's current pose to the trajectory's start pose q(0) and the
retreat back, both rest-to-rest on the quintic s(u) = 10u^3 - 15u^4 + 6u^5 (zero velocity and
acceleration at both ends). All joints share one duration, the shortest for which every joint
stays within its velocity and acceleration bounds: for a displacement D over T the peaks are
|qd| = 15 |D| / (8 T) and |qdd| = 10 |D| / (sqrt(3) T^2). The path is monotone, so it stays
between its two end poses, both inside the position interval.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.domain.limits import JointLimits
from excit_cli.errors import SettingsError
from excit_cli.options import parse_numbers
from excit_cli.trajectory.fourier import FourierCoefficients
from excit_cli.trajectory.sampling import whole_count

_VEL_PEAK = 15.0 / 8.0
_ACC_PEAK = 10.0 / math.sqrt(3.0)


@dataclass(frozen=True)
class RestToRest:
    """A synchronised quintic move of every joint.

    Attributes:
        start, end: (n_joints,) poses [rad or m].
        duration: T [s] (0 when start equals end).
    """

    start: FloatArray
    end: FloatArray
    duration: float

    def evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """q, qd, qdd at times t in [0, T], each (n_joints, len(t))."""
        t = np.asarray(t, dtype=float)
        delta = (self.end - self.start)[:, None]
        if self.duration == 0.0:
            zeros = np.zeros((len(self.start), len(t)))
            return self.start[:, None] + zeros, zeros, zeros.copy()
        u = np.clip(t / self.duration, 0.0, 1.0)
        s = u**3 * (10 - 15 * u + 6 * u**2)
        ds = 30 * u**2 * (1 - u) ** 2 / self.duration
        dds = 60 * u * (1 - u) * (1 - 2 * u) / self.duration**2
        # + 0.0 turns the -0.0 of a negative displacement at rest into 0 (files write "0", not "-0")
        return self.start[:, None] + delta * s + 0.0, delta * ds + 0.0, delta * dds + 0.0

    def samples(self, step: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Rows at t = j step up to T (the last row is the end pose at rest)."""
        return self._rows(step, np.arange(self.rows(step)))

    def rows(self, step: float) -> int:
        """How many rows :meth:`samples` has at ``step`` [s]."""
        return (math.ceil(self.duration / step - 1e-9) if self.duration > 0 else 0) + 1

    def blocks(
        self, step: float, size: int
    ) -> Iterator[tuple[FloatArray, FloatArray, FloatArray, FloatArray]]:
        """:meth:`samples`' rows, ``size`` at a time (a long move is never held whole)."""
        total = self.rows(step)
        for first in range(0, total, size):
            yield self._rows(step, np.arange(first, min(first + size, total)))

    def _rows(
        self, step: float, j: NDArray[np.int_]
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        t = np.minimum(step * j, self.duration)
        return (t, *self.evaluate(t))


def rest_to_rest(
    start: FloatArray,
    end: FloatArray,
    limits: JointLimits,
    step: float | None = None,
    margin: float = 0.0,
) -> RestToRest:
    """The shortest synchronised quintic move from ``start`` to ``end`` within the limits.

    Fixed joints must already be at their held value (their limits give no motion bounds).
    With ``step`` (a controller period [s]) the duration is rounded up to whole steps, which
    only slows the move down. ``margin`` keeps the move within that fraction of the velocity
    and acceleration bounds, as the trajectory's safety margin does.

    Raises:
        SettingsError: a pose outside the position interval, or a fixed joint not at its value.
    """
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    scale = limits.display_scale()
    for pose, what in ((start, "--from-pose"), (end, "the trajectory's start pose")):
        for k, name in enumerate(limits.joint_names):
            unit = limits.unit_names(k)[0]
            shown = pose[k] * scale[k]
            if limits.fixed[k]:
                if abs(pose[k] - limits.fixed_value[k]) > 1e-9 * max(1.0, abs(pose[k])):
                    raise SettingsError(
                        f"{what}: {name} is at {shown:g} {unit} but the limits hold it fixed at "
                        f"{limits.fixed_value[k] * scale[k]:g} {unit}; move it there first"
                    )
            elif not limits.q_min[k] <= pose[k] <= limits.q_max[k]:
                raise SettingsError(
                    f"{what}: {name} = {shown:g} {unit} is outside its position interval "
                    f"[{limits.q_min[k] * scale[k]:g}, {limits.q_max[k] * scale[k]:g}] {unit}"
                )
    moving = limits.moving
    distance = np.abs(end - start)[moving]
    keep = 1.0 - margin
    needed = np.concatenate(
        [
            _VEL_PEAK * distance / (keep * limits.qd_max[moving]),
            np.sqrt(_ACC_PEAK * distance / (keep * limits.qdd_max[moving])),
        ]
    )
    duration = float(needed.max(initial=0.0))
    if step is not None and duration > 0:
        duration = math.ceil(duration / step - 1e-9) * step
    return RestToRest(start, end, duration)


def parse_pose(text: str, limits: JointLimits) -> FloatArray:
    """``q1,q2,...`` in the limits file's units (m for prismatic joints) to SI.

    One value per joint, or one per joint the limits do not hold (held joints are at their
    held value: a gripper held by ``--hold`` needs no value here).

    Raises:
        SettingsError: not one finite number per joint (the message names the joint).
    """
    names = limits.joint_names
    moving = [n for n, held in zip(names, limits.fixed, strict=True) if not held]
    scale = limits.display_scale()
    if len(moving) < len(names) and len(text.split(",")) == len(moving):
        pose = np.array(limits.fixed_value, dtype=np.float64)  # held joints exactly there
        given = np.array(parse_numbers(text, "--from-pose", len(moving), moving))
        pose[~limits.fixed] = given / scale[~limits.fixed]
        return pose
    count = len(text.split(","))
    if len(moving) < len(names) and count != len(names):
        held = ", ".join(n for n in names if n not in moving)
        raise SettingsError(
            f"--from-pose: expected {len(names)} numbers ({', '.join(names)}), or "
            f"{len(moving)} without the held {held}, got {count}"
        )
    values = parse_numbers(text, "--from-pose", len(names), names)
    return np.asarray(np.array(values) / scale, dtype=np.float64)


def slowed(coeffs: FourierCoefficients, factor: float, output_period: float) -> FourierCoefficients:
    """The same path run ``factor`` times slower: q_s(t) = q(t / factor).

    With w' = w / factor the positions keep their shape when a, b, qd0 scale by 1 / factor
    and qdd0 by 1 / factor^2; velocities drop by the factor, accelerations by its square.

    Raises:
        SettingsError: factor below 1, or a slowed period the output period does not divide.
    """
    if not (math.isfinite(factor) and factor >= 1.0):
        raise SettingsError(f"--dry-run-scale must be at least 1 (slower), got {factor}")
    period = coeffs.period * factor
    whole_count(period, output_period, "output period")
    return FourierCoefficients(
        coeffs.a / factor,
        coeffs.b / factor,
        coeffs.q0,
        coeffs.qd0 / factor,
        coeffs.qdd0 / factor**2,
        period,
    )
