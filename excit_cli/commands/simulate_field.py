"""Field logs: what a real controller records, for ``excit simulate`` and the tests of identify.

A field log differs from the plain simulated log in the ways real logs do (issue 13): the
robot waits ``delay`` seconds at rest, then a rest-to-rest lead-in of ``lead_in`` seconds
brings it smoothly into the periodic motion; sample instants jitter and are stamped with their
actual time; positions are quantised; the torque columns hold torque / k_j (a motor current)
for chosen drive gains k_j; Coulomb friction grows with the load torque the payload adds; a
single pass need not hold whole periods; and a few lines can be truncated, seeded.

Lead-in: the trajectory runs on a warped clock s(u) (u = log time - delay). Over 0 <= u < D
(D = lead_in), x = u / D, s = -D / 2 + D (x^3 - x^4 / 2): s' = 3 x^2 - 2 x^3 rises from 0 to 1
with s'' = 0 at both ends, so the robot starts at rest at q(-D / 2) and reaches phase 0 of the
trajectory (where qd = qdd = 0) at u = D with speed 1; from there s = u - D. qd = q'(s) s',
qdd = q''(s) s'^2 + q'(s) s''. The velocity never exceeds the trajectory's own.

Load-dependent friction: with a payload, joint j's Coulomb friction is
fc_j (1 + g |tau_p_j(t)| / mean_t |tau_p_j|), tau_p the payload's share of the rigid-body
torque of joint j: on average over the log the payload raises it by the fraction g, at each
instant in proportion to the load it adds. Without a payload g has no effect, so one command
line writes both the loaded and the unloaded run.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import TYPE_CHECKING, TextIO

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.budgets import MAX_LOG_ROWS, check_rows, table_bytes
from excit_cli.dynamics.drives import DriveValues
from excit_cli.errors import SettingsError
from excit_cli.options import GAIN, LOAD_FRICTION, POSITION_NOISE, VELOCITY_NOISE, parse_numbers
from excit_cli.trajectory.fourier import FourierCoefficients
from excit_cli.trajectory.sampling import whole_count

if TYPE_CHECKING:
    from excit_cli.commands.simulate import Payload, SimulatedLog, SimulationSettings
    from excit_cli.dynamics.robot import Robot

# Rows formatted at a time when writing (memory stays bounded whatever the log's length).
_CHUNK = 100_000


@dataclass(frozen=True)
class FieldSettings:
    """How a field controller logs; every value at its default gives the plain simulated log.

    Attributes:
        jitter: each sample instant is its nominal one plus a draw uniform between -jitter
            and jitter [s], stamped with its actual time; below half a sample period.
        position_quantum: resolution of the logged positions [rad or m] (0: none).
        gains: ``k1,k2,...`` drive gains as given: the torque columns hold torque / k_j.
        load_friction: g, the fraction by which the payload raises Coulomb friction on average.
        lead_in: duration of the rest-to-rest lead-in into the periodic motion [s].
        delay: time at rest before the lead-in, the motion's onset in the log's clock [s].
        single_pass: one pass: the rate need not fit the period, the log ends at rest.
        damage_lines: data lines truncated mid-row (seeded), as a logger cut short writes them.
        velocity_noise: std of the noise of logged qd (``--derivatives``) [rad/s or m/s].
    """

    jitter: float = 0.0
    position_quantum: float = 0.0
    gains: str | None = None
    load_friction: float = 0.0
    lead_in: float = 0.0
    delay: float = 0.0
    single_pass: bool = False
    damage_lines: int = 0
    velocity_noise: float = 0.0

    def __post_init__(self) -> None:
        for option, value in (
            ("--jitter", self.jitter),
            ("--lead-in", self.lead_in),
            ("--delay", self.delay),
        ):  # bounded by the log's rows (log_rows)
            if not (np.isfinite(value) and value >= 0):
                raise SettingsError(f"{option} must be a finite number of 0 or more, got {value}")
        POSITION_NOISE.check(self.position_quantum, "--position-quantum")
        LOAD_FRICTION.check(self.load_friction, "--load-friction")
        VELOCITY_NOISE.check(self.velocity_noise, "--velocity-noise")
        if self.damage_lines < 0:
            raise SettingsError(f"--damage-lines must be 0 or more, got {self.damage_lines}")

    @property
    def active(self) -> bool:
        """Whether any field option differs from the plain simulated log."""
        return self != FieldSettings()

    def drive_gains(self, joint_names: tuple[str, ...]) -> FloatArray:
        """(n,) the gains k_j (ones without ``--gains``); positive and finite."""
        if self.gains is None:
            return np.ones(len(joint_names))
        gains = parse_numbers(self.gains, "--gains", len(joint_names), joint_names)
        GAIN.check_all(gains, "--gains", joint_names)
        return np.array(gains)


def check_field(
    settings: SimulationSettings,
    field: FieldSettings,
    period: float,
    joint_names: tuple[str, ...],
) -> None:
    """Refuse field options that cannot give a log, from the options alone (before any work).

    The gains, then :func:`log_rows`'s checks, then ``--damage-lines`` against the rows.

    Raises:
        SettingsError: naming the option and its value.
    """
    field.drive_gains(joint_names)
    rows = log_rows(settings, field, period, 1 + 2 * len(joint_names))
    _check_damage(rows, field.damage_lines)


def log_rows(
    settings: SimulationSettings, field: FieldSettings, period: float, columns: int
) -> int:
    """The field log's row count, after checking the jitter, the rate and the log's size.

    Args:
        period: the trajectory's period [s].
        columns: the log's columns (for the size quoted when refused).

    Raises:
        SettingsError: the jitter reaches half a sample period, the rate does not fit the
            period (except ``--single-pass``), or the log is above MAX_LOG_ROWS.
    """
    rate = settings.rate
    if field.jitter >= 0.5 / rate:
        raise SettingsError(
            f"--jitter {field.jitter:g} s must be below half the sample period "
            f"{0.5 / rate:g} s at --rate {rate:g} Hz (stamps would go back)"
        )
    if not field.single_pass:
        whole_count(period, 1.0 / rate, "controller sample period")
    duration = field.delay + field.lead_in + settings.periods * period
    rows = np.floor(duration * rate + 1e-9) + (1 if field.single_pass else 0)
    cause = f"--rate {rate:g} Hz over {duration:g} s (delay, lead-in and motion)"
    check_rows(cause, rows, "the log", MAX_LOG_ROWS, table_bytes(rows, columns))
    return int(rows)


def sample_times(
    settings: SimulationSettings, field: FieldSettings, period: float, columns: int
) -> FloatArray:
    """(K,) the actual sample instants [s]: nominal k / rate plus the seeded jitter."""
    rate = settings.rate
    rows = log_rows(settings, field, period, columns)
    rng = np.random.default_rng([settings.seed, 13])
    t = np.arange(rows) / rate
    if field.jitter > 0:
        shift = rng.uniform(-field.jitter, field.jitter, t.shape)
        shift[0] = abs(shift[0])  # the log starts at t >= 0
        t = t + shift
    return t


def motion(
    coeffs: FourierCoefficients, t: FloatArray, field: FieldSettings
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """q, qd, qdd (K, n) at log times t: rest, the warped lead-in, then the trajectory."""
    u = np.asarray(t, dtype=float) - field.delay
    lead = field.lead_in
    if lead > 0:
        x = np.clip(u / lead, 0.0, 1.0)
        inside = u < lead
        s = np.where(inside, -lead / 2 + lead * (x**3 - x**4 / 2), u - lead)
        speed = np.where(inside, 3 * x**2 - 2 * x**3, 1.0)
        accel = np.where(inside & (u > 0), 6 * (x - x**2) / lead, 0.0)
    else:
        s = np.maximum(u, 0.0)
        speed = (u >= 0).astype(float)
        accel = np.zeros_like(u)
    q, dq, ddq = (v.T for v in coeffs.evaluate(s))
    return q, dq * speed[:, None], ddq * speed[:, None] ** 2 + dq * accel[:, None]


def simulate_field(
    robot: Robot,
    coeffs: FourierCoefficients,
    drives: DriveValues,
    settings: SimulationSettings,
    field: FieldSettings,
    payload: Payload | None = None,
) -> SimulatedLog:
    """The field log (torques in N m or N; :func:`write_field_csv` divides by the gains)."""
    from excit_cli.commands.simulate import SimulatedLog, robot_torques

    check_field(settings, field, coeffs.period, robot.joint_names)  # refused before any work
    t = sample_times(settings, field, coeffs.period, 1 + 2 * robot.n_joints)
    q, qd, qdd = motion(coeffs, t, field)
    zeros = DriveValues.zeros(robot.n_joints)
    rigid = robot_torques(robot, q, qd, qdd, zeros, payload)
    tau = rigid + drives.torque(qd, qdd)
    if payload is not None and field.load_friction > 0:
        tau += _load_friction(rigid - robot_torques(robot, q, qd, qdd, zeros), qd, drives, field)
    rng = np.random.default_rng(settings.seed)
    tau_std = settings.torque_noise * np.sqrt(np.mean(tau**2, axis=0))
    noisy_q = q + settings.position_noise * rng.standard_normal(q.shape)
    noisy_tau = tau + tau_std * rng.standard_normal(tau.shape)
    if field.position_quantum > 0:
        noisy_q = field.position_quantum * np.round(noisy_q / field.position_quantum)
    return SimulatedLog(t, noisy_q, noisy_tau, q, qd, qdd, tau, tau_std)


def _load_friction(
    payload_torque: FloatArray, qd: FloatArray, drives: DriveValues, field: FieldSettings
) -> FloatArray:
    """(K, n) the Coulomb friction the payload's load adds [N m or N] (module docstring)."""
    load = np.abs(payload_torque)
    mean = load.mean(axis=0)
    ratio = np.divide(load, mean, out=np.zeros_like(load), where=mean > 0)
    return np.asarray(field.load_friction * ratio * drives.coulomb_torque(qd))


def write_field_csv(
    f: TextIO,
    log: SimulatedLog,
    joint_names: tuple[str, ...],
    field: FieldSettings,
    seed: int,
    derivatives: bool = False,
) -> None:
    """The field log's CSV: a comment line with the units, the header, the rows (damaged)."""
    gains = field.drive_gains(joint_names)
    header = ["t"] + [f"q_{j}" for j in joint_names] + [f"tau_{j}" for j in joint_names]
    columns = [log.t[:, None], log.q, log.tau / gains]
    if derivatives:  # qd only, as controllers log it (the drive's velocity, with its noise)
        header += [f"qd_{j}" for j in joint_names]
        rng = np.random.default_rng([seed, 17])
        columns.append(log.qd_true + field.velocity_noise * rng.standard_normal(log.qd_true.shape))
    torque = "torque / k_j (a drive current: read with --torque-scale k)" if field.gains else "N m"
    f.write(
        f"# excit field log: t [s] (actual sample times), q [rad or m], tau_<joint> [{torque}]"
        + (", qd [rad/s or m/s]" if derivatives else "")
        + "\n"
    )
    f.write(",".join(header) + "\n")
    table = np.hstack(columns)
    damaged = _damaged_rows(table.shape[0], field.damage_lines, seed)
    rng = np.random.default_rng([seed, 19])
    for start in range(0, table.shape[0], _CHUNK):
        buf = io.StringIO()
        np.savetxt(buf, table[start : start + _CHUNK], fmt="%.17g", delimiter=",")
        lines = buf.getvalue().splitlines()
        for row in damaged[(damaged >= start) & (damaged < start + _CHUNK)]:
            line = lines[row - start]
            lines[row - start] = line[: int(rng.integers(1, line.rindex(",")))]
        f.write("\n".join(lines) + "\n")


def _damaged_rows(rows: int, count: int, seed: int) -> FloatArray:
    """Sorted distinct data-row indices to truncate (never the first or last row)."""
    if count == 0:
        return np.zeros(0, dtype=np.intp)
    _check_damage(rows, count)
    rng = np.random.default_rng([seed, 23])
    return np.sort(rng.choice(np.arange(1, rows - 1), size=count, replace=False))


def _check_damage(rows: int, count: int) -> None:
    """Refuse more damaged lines than the log's inner rows (first and last stay whole)."""
    if count > 0 and count > rows - 2:
        raise SettingsError(f"--damage-lines {count}: the log has only {rows} rows")
