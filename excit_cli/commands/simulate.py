"""Synthetic robot logs: what a controller would record while running a trajectory.

Positions come from the coefficients (exactly), torques from pinocchio's RNEA on the URDF
(plus an optional payload) plus rotor inertia, viscous and Coulomb friction (direction-dependent
with the drives file's ``coulomb_negative``) and the drives file's torque offsets; both get seeded
Gaussian noise. This is how users without a robot try the tool, and how tests know the truth.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.budgets import check_log_rows
from excit_cli.commands.simulate_field import (
    FieldSettings,
    check_field,
    simulate_field,
    write_field_csv,
)
from excit_cli.commands.simulate_output import log_file
from excit_cli.dynamics.drives import DriveValues
from excit_cli.dynamics.inertia import URDF_NAMES, matrix_from_urdf
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import SettingsError
from excit_cli.events import NO_EVENTS, Events
from excit_cli.files.outputs import read_coefficients
from excit_cli.inputs import resolve_drives, resolve_robot
from excit_cli.options import (
    PAYLOAD_COM,
    PAYLOAD_INERTIA,
    PAYLOAD_MASS,
    POSITION_NOISE,
    RATE,
    TORQUE_NOISE,
    check_seed,
    parse_numbers,
)
from excit_cli.trajectory.fourier import FourierCoefficients
from excit_cli.trajectory.sampling import whole_count


@dataclass(frozen=True)
class Payload:
    """A rigid payload.

    Attributes:
        mass: [kg].
        com: (3,) centre of mass in the payload frame [m].
        inertia: (3, 3) inertia about the centre of mass, payload-frame axes [kg m^2].
        frame: pinocchio frame carrying it (None: the last joint's frame).
    """

    mass: float
    com: FloatArray
    inertia: FloatArray
    frame: str | None = None

    def __post_init__(self) -> None:
        inertia = np.asarray(self.inertia, dtype=float)
        PAYLOAD_MASS.check(self.mass, "--payload-mass")
        if np.shape(self.com) != (3,) or inertia.shape != (3, 3):
            raise SettingsError("the payload needs a 3-vector com and a 3 x 3 inertia")
        PAYLOAD_COM.check_all(list(self.com), "--payload-com", ("x", "y", "z"))
        upper = [inertia[i, j] for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))]
        PAYLOAD_INERTIA.check_all(upper, "--payload-inertia", URDF_NAMES)
        if not np.all(np.isfinite(inertia)):  # a matrix given whole (the library)
            raise SettingsError("the payload inertia must be finite numbers")
        eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        if eig[0] < 0 or eig[2] > eig[0] + eig[1] + 1e-12:
            raise SettingsError(
                "the payload inertia is not physical (it must be positive semi-definite and "
                "satisfy the triangle inequalities)"
            )

    def parameters(self) -> FloatArray:
        """The 10 parameters in the payload frame, pinocchio order (inertia about the origin)."""
        import pinocchio as pin

        inertia = pin.Inertia(self.mass, np.asarray(self.com, float), np.asarray(self.inertia))
        return np.asarray(inertia.toDynamicParameters(), dtype=float)


@dataclass(frozen=True)
class SimulationSettings:
    """How the controller logs.

    Attributes:
        rate: sample rate [Hz]; period * rate must be whole.
        periods: whole periods logged.
        position_noise: standard deviation of the position noise [rad or m].
        torque_noise: standard deviation of the torque noise, a fraction of each joint's RMS
            torque over the log.
        seed: seed of the noise, 0..2^32 - 1.
    """

    rate: float = 1000.0
    periods: int = 5
    position_noise: float = 0.0
    torque_noise: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        RATE.check(self.rate, "--rate")
        if self.periods < 1:
            raise SettingsError(f"at least one period must be logged, got {self.periods}")
        POSITION_NOISE.check(self.position_noise, "--position-noise")
        TORQUE_NOISE.check(self.torque_noise, "--torque-noise")
        check_seed(self.seed)


@dataclass(frozen=True)
class SimulatedLog:
    """A simulated log and the truth behind it.

    Attributes:
        t: (N,) [s].
        q, tau: (N, n) logged (noisy) positions [rad or m] and torques [N m or N].
        q_true, qd_true, qdd_true, tau_true: (N, n) noise-free values.
        tau_noise_std: (n,) standard deviation of the added torque noise.
    """

    t: FloatArray
    q: FloatArray
    tau: FloatArray
    q_true: FloatArray
    qd_true: FloatArray
    qdd_true: FloatArray
    tau_true: FloatArray
    tau_noise_std: FloatArray


def loaded_model(robot: Robot, payload: Payload | None) -> object:
    """The pinocchio model, with the payload added to the body that carries it."""
    from excit_cli.dynamics.payload import payload_frame

    if payload is None:
        return robot.model
    import pinocchio as pin

    model = robot.model.copy()
    frame = payload_frame(robot, payload.frame)
    placement = model.frames[model.getFrameId(frame.name)].placement
    body = frame.joint + 1
    inertia = pin.Inertia(
        payload.mass, np.asarray(payload.com, float), np.asarray(payload.inertia, float)
    )
    model.inertias[body] = model.inertias[body] + placement.act(inertia)
    return model


def robot_torques(
    robot: Robot,
    q: FloatArray,
    qd: FloatArray,
    qdd: FloatArray,
    drives: DriveValues,
    payload: Payload | None = None,
) -> FloatArray:
    """Joint torques of the robot (rigid bodies + payload + drives) at (N, n) states."""
    import pinocchio as pin

    model = loaded_model(robot, payload)
    data = model.createData()  # type: ignore[attr-defined]
    q_pin = robot.pin_configuration(q.T).T
    rigid = np.array([pin.rnea(model, data, q_pin[s], qd[s], qdd[s]) for s in range(len(q))])
    return np.asarray(rigid + drives.torque(qd, qdd), dtype=np.float64)


def simulate(
    robot: Robot,
    coeffs: FourierCoefficients,
    drives: DriveValues,
    settings: SimulationSettings,
    payload: Payload | None = None,
) -> SimulatedLog:
    """Log ``settings.periods`` periods of the trajectory at ``settings.rate``."""
    per_period = check_plain(settings, coeffs.period, robot.n_joints)
    t = np.arange(per_period * settings.periods) / settings.rate
    q, qd, qdd = (v.T for v in coeffs.evaluate(t))
    tau = robot_torques(robot, q, qd, qdd, drives, payload)
    rng = np.random.default_rng(settings.seed)
    tau_std = settings.torque_noise * np.sqrt(np.mean(tau**2, axis=0))
    noisy_q = q + settings.position_noise * rng.standard_normal(q.shape)
    noisy_tau = tau + tau_std * rng.standard_normal(tau.shape)
    return SimulatedLog(t, noisy_q, noisy_tau, q, qd, qdd, tau, tau_std)


def check_plain(settings: SimulationSettings, period: float, n_joints: int) -> int:
    """Refuse a rate that does not fit the period [s] or a log above its size; samples a period.

    Raises:
        SettingsError: naming the option and its value.
    """
    per_period = whole_count(period, 1.0 / settings.rate, "controller sample period")
    check_log_rows(settings.rate, settings.periods, period, 1 + 2 * n_joints)
    return per_period


def check_finite(log: SimulatedLog, joint_names: tuple[str, ...]) -> None:
    """Refuse a log whose numbers overflowed, before a line of it is written.

    The options' bounds keep each input finite; their product (a heavy payload far out on a
    fast trajectory, a drives file's large friction) can still overflow.

    Raises:
        SettingsError: naming the first column and time that is not finite.
    """
    for kind, values in (
        ("q", log.q),
        ("tau", log.tau),
        ("qd", log.qd_true),
        ("qdd", log.qdd_true),
    ):
        bad = ~np.isfinite(values)
        if np.any(bad):
            row, k = (int(i[0]) for i in np.nonzero(bad))
            raise SettingsError(
                f"the simulated {kind}_{joint_names[k]} is not finite at t = {log.t[row]:g} s "
                "(it overflows): the payload, drives or trajectory are too large for this robot; "
                "nothing was written"
            )


def log_csv(log: SimulatedLog, joint_names: tuple[str, ...], derivatives: bool = False) -> str:
    """CSV as a controller records it: t, q_<joint>..., tau_<joint>... (qd/qdd if asked)."""
    buf = io.StringIO()
    write_log_csv(buf, log, joint_names, derivatives)
    return buf.getvalue()


def write_log_csv(
    f: TextIO, log: SimulatedLog, joint_names: tuple[str, ...], derivatives: bool = False
) -> None:
    """Write the :func:`log_csv` text to ``f`` (straight to the file: no copy of it in memory)."""
    header = ["t"] + [f"q_{j}" for j in joint_names] + [f"tau_{j}" for j in joint_names]
    columns = [log.t[:, None], log.q, log.tau]
    if derivatives:
        header += [f"qd_{j}" for j in joint_names] + [f"qdd_{j}" for j in joint_names]
        columns += [log.qd_true, log.qdd_true]
    f.write(",".join(header) + "\n")
    np.savetxt(f, np.hstack(columns), fmt="%.17g", delimiter=",")


def simulate_log(
    robot: Robot,
    coeffs: FourierCoefficients,
    drives: DriveValues,
    settings: SimulationSettings,
    out: Path | str,
    payload: Payload | None = None,
    derivatives: bool = False,
) -> SimulatedLog:
    """Simulate and write the log CSV atomically (:func:`simulate_output.log_file`).

    The rate and the log's size are checked, and the log's folder made, before the work.
    """
    check_plain(settings, coeffs.period, robot.n_joints)
    with log_file(Path(out)) as f:
        with np.errstate(all="ignore"):  # an overflow is refused just below
            log = simulate(robot, coeffs, drives, settings, payload)
        check_finite(log, robot.joint_names)
        write_log_csv(f, log, robot.joint_names, derivatives)
    return log


@dataclass(frozen=True)
class SimulateRequest:
    """Everything ``excit simulate`` is asked to do.

    Attributes:
        coefficients: coefficients.yaml of the trajectory.
        out: the log CSV to write.
        robot, urdf: a shipped robot's name, or a URDF path (which wins).
        drives: a drives YAML; defaults to the robot's shipped one, else no drives.
        settings: how the controller logs (rate, periods, noise, seed).
        payload_mass: payload mass [kg], or None for no payload.
        payload_com: ``x,y,z`` [m] in the payload frame as given (default the origin).
        payload_inertia: ``ixx,ixy,ixz,iyy,iyz,izz`` about the com [kg m^2] as given
            (default zero).
        payload_frame: frame carrying the payload (None: the last joint's).
        derivatives: also log the true qd and qdd.
        field_log: field-log options (rate jitter, quantisation, gains, lead-in, ...; see
            :mod:`excit_cli.commands.simulate_field`); the default writes the plain log.
    """

    coefficients: Path
    out: Path
    robot: str | None = None
    urdf: Path | None = None
    drives: Path | None = None
    settings: SimulationSettings = field(default_factory=SimulationSettings)
    payload_mass: float | None = None
    payload_com: str | None = None
    payload_inertia: str | None = None
    payload_frame: str | None = None
    derivatives: bool = False
    field_log: FieldSettings = field(default_factory=FieldSettings)


@dataclass(frozen=True)
class SimulateOutcome:
    """What a run wrote.

    Attributes:
        log: the simulated log and the truth behind it.
        path: the log CSV written.
        noise_floor: ||tau - tau_true|| / ||tau||, the torque noise relative to the torques.
    """

    log: SimulatedLog
    path: Path
    noise_floor: float


def run_simulate(request: SimulateRequest, events: Events | None = None) -> SimulateOutcome:
    """Check every input, make the log's folder, then simulate and write the log (atomically).

    Args:
        events: told each warning of the robot's URDF, before anything else is read.
    """
    events = NO_EVENTS if events is None else events
    _check_options(request)
    robot, shipped = resolve_robot(request.robot, request.urdf)
    for note in robot.warnings:
        events.warning(note)
    drives, _ = resolve_drives(robot, request.drives, shipped)
    coeffs = read_coefficients(request.coefficients, robot.joint_names)
    payload = _payload(request, robot)
    settings, field_log = request.settings, request.field_log
    if field_log.active:
        check_field(settings, field_log, coeffs.period, robot.joint_names)
    else:
        check_plain(settings, coeffs.period, robot.n_joints)
    with log_file(request.out) as f:  # the folder: after the checks, before the work
        with np.errstate(all="ignore"):  # an overflow is refused just below, in one line
            if field_log.active:
                log = simulate_field(robot, coeffs, drives, settings, field_log, payload)
            else:
                log = simulate(robot, coeffs, drives, settings, payload)
        check_finite(log, robot.joint_names)
        if field_log.active:
            names, seed = robot.joint_names, settings.seed
            write_field_csv(f, log, names, field_log, seed, request.derivatives)
        else:
            write_log_csv(f, log, robot.joint_names, request.derivatives)
    floor = float(np.linalg.norm(log.tau - log.tau_true) / np.linalg.norm(log.tau))
    return SimulateOutcome(log, request.out, floor)


def _check_options(request: SimulateRequest) -> None:
    """Refuse options that would be ignored, before any file is read."""
    given = [
        name
        for name, value in (
            ("--payload-com", request.payload_com),
            ("--payload-inertia", request.payload_inertia),
        )
        if value is not None
    ]
    if given and request.payload_mass is None:
        raise SettingsError(
            f"{' and '.join(given)} {'describe' if len(given) > 1 else 'describes'} a payload: "
            "give its --payload-mass too (without it the log has no payload)"
        )
    if request.field_log.velocity_noise > 0 and not request.derivatives:
        raise SettingsError(
            "--velocity-noise is the noise of the logged qd: add --derivatives or leave it out"
        )


def _payload(request: SimulateRequest, robot: Robot) -> Payload | None:
    """The payload of ``--payload-mass/-com/-inertia/-frame``, or None without a mass."""
    from excit_cli.dynamics.payload import payload_frame

    if request.payload_mass is None:
        return None
    com = parse_numbers(request.payload_com or "0,0,0", "--payload-com", 3, ("x", "y", "z"))
    inertia = parse_numbers(
        request.payload_inertia or "0,0,0,0,0,0", "--payload-inertia", 6, URDF_NAMES
    )
    payload = Payload(
        request.payload_mass, np.array(com), matrix_from_urdf(inertia), request.payload_frame
    )
    payload_frame(robot, payload.frame)  # an unknown frame: refused before the work
    return payload
