"""Requests of ``excit identify`` checked, inputs loaded, logs read, checked and processed."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.choices import ESTIMATORS, FRICTIONS, MODELS
from excit_cli.domain.logs import JointLog
from excit_cli.dynamics.drives import DriveValues
from excit_cli.dynamics.payload import payload_frame
from excit_cli.dynamics.regressor import DriveModel
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import LogError, SettingsError, UnknownChoiceError
from excit_cli.files.calibration import GainSource, torque_scale_option
from excit_cli.files.cell_config import cell_windows
from excit_cli.files.limits import HoldSpec, load_limits, parse_hold
from excit_cli.files.outputs import read_coefficients
from excit_cli.files.parameters import read_body_parameters
from excit_cli.files.resources import DEFAULT_ROBOT, find_robot
from excit_cli.formats.log_columns import parse_columns
from excit_cli.formats.log_reader import read_log
from excit_cli.formats.log_window import LogWindow, log_file, split_log
from excit_cli.identification.estimators import HOLD_TOLERANCE, Held
from excit_cli.identification.friction import coulomb_smoothing
from excit_cli.identification.gates import check_gate_options
from excit_cli.identification.motion import STILL
from excit_cli.identification.preprocess import ProcessedData, process_nonperiodic, process_periodic
from excit_cli.identification.preprocess_options import (
    check_single_run_options,
    check_slow_rows,
)
from excit_cli.inputs import resolve_drives, resolve_robot
from excit_cli.options import HOLD_DISTANCE, HOLD_DISTANCE_DEG, PAIRING
from excit_cli.trajectory.fourier import check_harmonics_cap, check_period

if TYPE_CHECKING:
    from excit_cli.commands.identify import IdentifyRequest


@dataclass(frozen=True)
class Inputs:
    """A request's inputs, loaded and checked.

    Attributes:
        robot: the robot.
        drive_values: prior drive values (the robot's drives file, else zeros).
        drives_path: the drives file used, or None.
        drives: the drive columns of the body model fitted (``--offsets``, ``--friction``);
            for a payload, the columns of the model subtracted are the body model's own
            (:mod:`excit_cli.commands.identify_payload`).
        period: the trajectory period [s] (None for a non-periodic log).
        harmonics: the trajectory's highest harmonic L.
        held: the joints the coefficients or ``--hold`` hold still and where, or None.
        columns: the parsed ``--columns`` mapping, or None.
        torque_scale: the parsed ``--torque-scale`` gains, or None.
        gains: where the gains come from: 'none', 'list' (a comma list) or 'calibration' (a
            calibration.yaml of ``excit calibrate``).
        unlogged_ok: joints a log may have no columns for -> their held position [rad or m]:
            those ``held`` holds, else (no coefficients, no ``--hold``) those the robot's
            shipped limits file fixes.
        windows: the cell config's log windows, by resolved file path.
        warnings: the inputs' own warnings (a calibration file recording no robot, or
            another URDF of it), for the report.
    """

    robot: Robot
    drive_values: DriveValues
    drives_path: Path | None
    drives: DriveModel
    period: float | None
    harmonics: int
    held: Held | None
    columns: Any
    torque_scale: list[float] | None
    gains: GainSource = "none"
    unlogged_ok: dict[str, float] = field(default_factory=dict)
    windows: dict[Path, LogWindow] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()


def check_request(request: IdentifyRequest) -> None:
    """Refuse a request whose options contradict each other, before any file is read."""
    if request.model not in MODELS:
        raise UnknownChoiceError("model", request.model, MODELS)
    if request.estimator not in ESTIMATORS:
        raise UnknownChoiceError("estimator", request.estimator, ESTIMATORS)
    if request.friction not in FRICTIONS:
        raise UnknownChoiceError("friction", request.friction, FRICTIONS)
    if request.friction != "symmetric" and request.model != "body":
        raise SettingsError(
            f"--friction {request.friction} is for --model body (a payload fit's friction "
            "differences are one Coulomb term per joint)"
        )
    if not request.logs:
        raise SettingsError("give at least one log file")
    request.reading.check_source()
    _check_mode(request)
    check_single_run_options(
        request.reading.non_periodic, request.reading.cutoff, request.reading.decimation
    )
    check_slow_rows(request.slow_rows, request.reading.non_periodic, bool(request.unloaded_logs))
    if request.model == "body" and request.unloaded_logs:
        raise SettingsError("--unloaded-log is for --model payload")
    if request.body_parameters is not None and request.unloaded_logs:
        # the difference fit subtracts the unloaded run: a body model would cancel out of it
        raise SettingsError(
            "--body-parameters is not used with --unloaded-log (the difference fit subtracts "
            "the unloaded run, not a body model): give one of them"
        )
    check_gate_options(request.prior_weight, request.max_eps_r)
    if request.unloaded_logs and len(request.unloaded_logs) != len(request.logs):
        raise SettingsError("give one --unloaded-log per loaded log, in the same order")
    if request.setup.hold_tolerance is not None:  # in the logs' --units, as --hold
        bound = HOLD_DISTANCE_DEG if request.reading.units == "deg" else HOLD_DISTANCE
        bound.check(request.setup.hold_tolerance, "--hold-tolerance")
    PAIRING.check(request.setup.pair_tolerance, "--pair-tolerance")
    if request.setup.period is not None:
        check_period(request.setup.period)
        check_harmonics_cap(request.setup.harmonics)
    _check_windows(request)


def _check_mode(request: IdentifyRequest) -> None:
    """One of --coefficients, --period, --non-periodic; --non-periodic may add --coefficients
    (the run record's robot, model and holds; not its period)."""
    coefficients, period = request.setup.coefficients is not None, request.setup.period is not None
    if (period and (coefficients or request.reading.non_periodic)) or not (
        coefficients or period or request.reading.non_periodic
    ):
        raise SettingsError(
            "give one of --coefficients, --period or --non-periodic (--non-periodic may go "
            "with --coefficients: its robot, model and holds are used, its period is not)"
        )


def _check_windows(request: IdentifyRequest) -> None:
    """Refuse a time that is not finite (a paired run's was ignored or named as ``--start``)
    and a ``--start`` not before its ``--end`` (an empty window), before any log is read."""
    for (first, start), (last, end) in (
        (("--start", request.reading.start), ("--end", request.reading.end)),
        (
            ("--unloaded-start", request.reading.unloaded_start),
            ("--unloaded-end", request.reading.unloaded_end),
        ),
    ):
        for option, value in ((first, start), (last, end)):
            if value is not None and not np.isfinite(value):
                raise SettingsError(f"{option} must be a finite time in seconds, got {value}")
        if start is None or end is None:
            continue
        if not start < end:
            raise SettingsError(
                f"{first} {start:g} s is not before {last} {end:g} s: the window would be empty"
            )


def load_inputs(request: IdentifyRequest) -> Inputs:
    """The robot, the trajectory's period (from the coefficients if given), drives, options."""
    setup = request.setup
    robot, shipped_drives = resolve_robot(setup.robot, setup.urdf)
    period, harmonics = setup.period, setup.harmonics
    held = None
    if setup.coefficients is not None:
        coeffs = read_coefficients(setup.coefficients, robot.joint_names)
        if not request.reading.non_periodic:  # a single run: the record's holds, not its period
            period, harmonics = coeffs.period, coeffs.harmonics
        still = np.all(coeffs.a == 0, axis=1) & np.all(coeffs.b == 0, axis=1)
        held = Held(still, np.where(still, coeffs.q0, np.nan))
    if setup.hold is not None:
        held = _with_hold(robot, setup.hold, request.reading.units, held)
    drive_values, drives_path = resolve_drives(robot, request.drives, shipped_drives)
    columns = parse_columns(request.reading.columns) if request.reading.columns else None
    # the count is checked against the joints actually read (log_reader)
    scale, notes, gains = torque_scale_option(request.reading.torque_scale, robot)
    _check_before_reading(request, robot)
    hold_tolerance(robot, setup.hold_tolerance, request.reading.units, held)  # before reading
    unlogged = _unlogged_ok(request, robot, held)
    windows = {} if setup.config is None else cell_windows(setup.config)
    body = request.model == "body"
    drives = DriveModel(
        offset=body and request.offsets, asymmetric=body and request.friction == "asymmetric"
    )
    return Inputs(
        robot,
        drive_values,
        drives_path,
        drives,
        period,
        harmonics,
        held,
        columns,
        scale,
        gains,
        unlogged,
        windows,
        tuple(notes),
    )


def _unlogged_ok(request: IdentifyRequest, robot: Robot, held: Held | None) -> dict[str, float]:
    """The joints a log may lack the columns of, at their held position [rad or m]."""
    if held is None and request.setup.urdf is None:
        config = find_robot(request.setup.robot or DEFAULT_ROBOT).body_config
        if config is not None:  # the shipped limits file: its fixed joints
            limits = load_limits(config, robot)
            held = Held(limits.fixed, limits.fixed_value)
    if held is None:
        return {}
    return {robot.joint_names[k]: float(held.value[k]) for k in np.flatnonzero(held.joints)}


def _check_before_reading(request: IdentifyRequest, robot: Robot) -> None:
    """What would otherwise be refused only after the logs are read and processed: the payload
    frame, the ``--body-parameters`` file and every log's path (identify and calibrate)."""
    if request.model == "payload":
        payload_frame(robot, request.setup.payload_frame)
        if request.body_parameters is not None:
            read_body_parameters(request.body_parameters, robot)
    logs = [*request.logs, *request.unloaded_logs]
    for path in [*logs, *([] if request.validate is None else [request.validate])]:
        file = log_file(Path(path))  # a window after '@' is checked here too
        if not file.exists():  # as the log reader says it (formats.log_file)
            raise LogError(file, "no such file; check the path")


def _with_hold(robot: Robot, text: HoldSpec, units: str, held: Held | None) -> Held:
    """The held joints of ``--hold joint=value,...`` (the logs' ``--units``); not with a file.

    With a coefficients file, --hold is refused: the file is what ``excit optimize`` planned.
    """
    values = np.full(robot.n_joints, np.nan) if held is None else held.value.copy()
    prismatic = robot.is_prismatic()
    for name, value in parse_hold(text).items():
        if name not in robot.joint_names:
            raise UnknownChoiceError("joint", name, list(robot.joint_names))
        k = robot.joint_names.index(name)
        if held is not None:
            doing = "holds" if held.joints[k] else "moves"
            raise SettingsError(
                f"--hold: the coefficients file {doing} {name}; --hold is for the joints of a "
                "log without one (--period or --non-periodic)"
            )
        values[k] = np.radians(value) if units == "deg" and not prismatic[k] else value
    return Held.at(values)


def process_log(path: Path, request: IdentifyRequest, inputs: Inputs) -> ProcessedData:
    """Read one log (``--start``/``--end``), check it, and preprocess it for identification."""
    return process_read(
        read_checked(path, request, inputs, request.reading.start, request.reading.end),
        request,
        inputs,
    )


def smoothed_log(
    path: Path, request: IdentifyRequest, inputs: Inputs
) -> tuple[ProcessedData, FloatArray]:
    """One log as :func:`process_log` gives it, and its Coulomb width (identification.friction)."""
    log = read_checked(path, request, inputs, request.reading.start, request.reading.end)
    data = process_read(log, request, inputs)
    held = None if inputs.held is None else inputs.held.joints
    cutoff = 0.0 if data.cutoff is None else data.cutoff  # periodic: not used
    return coulomb_smoothing(log, data, inputs.period, inputs.harmonics, cutoff, held)


def own_window(path: Path, inputs: Inputs) -> tuple[Path, LogWindow | None]:
    """(the file, its window: its own after '@', else the cell config's, else None)."""
    file, window = split_log(path)
    return file, window or inputs.windows.get(file.resolve())


def read_checked(
    path: Path,
    request: IdentifyRequest,
    inputs: Inputs,
    start: float | None,
    end: float | None,
    named: str = "--start/--end",
) -> JointLog:
    """One log read with the request's reading options: its own window (``own_window``), else
    the window [start, end] [s] of the options ``named`` (in messages)."""
    robot = inputs.robot
    file, window = own_window(path, inputs)
    if window is not None and not window.rows:
        start, end = window.start, window.end
    log = read_log(
        file,
        robot.joint_names,
        prismatic=list(robot.is_prismatic()),
        units=request.reading.units,
        columns=inputs.columns,
        torque_scale=inputs.torque_scale,
        start=start,
        end=end,
        topic=request.reading.topic,
        log_format=request.reading.log_format,
        rows=window.row_bounds() if window is not None and window.rows else None,
        held=inputs.unlogged_ok,
        named=named if window is None else "the log's window",
    )
    check_torques_vary(log)
    return log


def process_read(log: JointLog, request: IdentifyRequest, inputs: Inputs) -> ProcessedData:
    """Preprocess a log read (periodic or not) and check that it moves as declared."""
    if request.reading.non_periodic:
        data = process_nonperiodic(
            log,
            request.reading.cutoff,
            request.reading.decimation,
            velocities=request.reading.velocities,
            # by default on single runs; --unloaded-log pairs rows one for one: none left out
            drop_slow=(request.slow_rows or "drop") == "drop" and not request.unloaded_logs,
        )
    else:
        assert inputs.period is not None
        data = process_periodic(
            log,
            inputs.period,
            inputs.harmonics,
            request.reading.settle_periods,
            None,
            request.reading.velocities,
        )
        check_repeats(log, data, inputs.period, request.reading.settle_periods)
    if inputs.held is not None:
        check_moves(log.path, inputs.robot.joint_names, data, inputs.held.joints)
        source = "the coefficients file" if request.setup.hold is None else "--hold"
        limit = hold_tolerance(inputs.robot, request.setup.hold_tolerance, request.reading.units)
        check_holds(log.path, inputs.robot, data, inputs.held, (limit, source))
    return data


# Positions of a periodic log repeat from period to period up to noise; a spread above this
# fraction of a joint's range means the period is not the log's (wrong --period/coefficients).
REPEAT_TOLERANCE = 0.02


def check_repeats(log: JointLog, data: ProcessedData, period: float, settle: int) -> None:
    # The split is the preprocessing's own: data holds one period and the periods averaged.
    per, whole = data.t.shape[0], data.periods
    start = settle * per
    q = log.q[start : start + whole * per].reshape(whole, per, -1)
    spread = np.sqrt(np.mean((q - q.mean(axis=0)) ** 2, axis=(0, 1)))
    span = data.q.max(axis=0) - data.q.min(axis=0)
    moving = span > STILL
    bad = moving & (spread > REPEAT_TOLERANCE * np.where(moving, span, 1.0))
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise LogError(
            log.path,
            f"the positions do not repeat every {period:g} s ({log.joint_names[k]} differs by "
            f"{100 * spread[k] / span[k]:.0f} % of its range from period to period); is the "
            "period (--period or the coefficients file) the one this log was recorded with?",
        )


def check_torques_vary(log: JointLog) -> None:
    """Refuse a log whose every torque column is constant: it says nothing of the dynamics."""
    flat = np.all(log.tau == log.tau[0], axis=0)
    if np.all(flat):
        raise LogError(
            log.path,
            f"every torque column is constant (tau_{log.joint_names[0]} is "
            f"{log.tau[0, 0]:g} throughout); a log whose torques are all zero or constant "
            "carries no information: check that the drives' torques were logged, or map "
            "their columns with --columns",
        )


def hold_tolerance(
    robot: Robot, given: float | None, units: str, held: Held | None = None
) -> FloatArray:
    """(n,) the distance [rad or m] a held joint may be logged from its hold: ``given`` in the
    logs' --units (m for a prismatic joint), as --hold; None: :data:`HOLD_TOLERANCE`.

    Raises:
        SettingsError: a joint of ``held`` that is prismatic would get more than 0.1 m: with
            ``--units deg`` the early bound is 5.73 [deg], and a prismatic joint reads it as m.
    """
    prismatic = robot.is_prismatic()
    if given is None:
        return np.full(robot.n_joints, HOLD_TOLERANCE)
    still = np.zeros(robot.n_joints, dtype=bool) if held is None else held.joints
    over = np.flatnonzero(still & prismatic)
    if given > HOLD_DISTANCE.high and over.size:
        raise SettingsError(
            f"--hold-tolerance {given:g} is {given:g} m for the held prismatic joint "
            f"{robot.joint_names[int(over[0])]} (a prismatic joint's positions, --hold and "
            f"--hold-tolerance are in m whatever --units); at most {HOLD_DISTANCE.high:g} m"
        )
    return np.where(~prismatic & (units == "deg"), np.radians(given), given)


def check_holds(
    path: Path, robot: Robot, data: ProcessedData, held: Held, tolerance: tuple[FloatArray, str]
) -> None:
    """Refuse a log whose held joint is farther from its declared hold than the tolerance.

    The fit puts every held joint at its declared value (estimators.hold_still): a log recorded
    at another pose would give a payload fitted at the wrong pose, silently. Compared on the
    processed positions (one period averaged, or low-passed), so a jitter or a spike of one
    sample does not count; joints the log has no column for are at their hold by definition.
    A continuous joint's offset is taken modulo a turn (a hold of 3.14 logged as -3.14 is 0.003
    rad away, not 6.28).

    Args:
        tolerance: ((n,) the largest distance allowed [rad or m], where the holds come from).
    """
    limit, source = tolerance
    names, prismatic = robot.joint_names, robot.is_prismatic()
    for k in map(int, np.flatnonzero(held.joints)):
        offset = data.q[:, k] - held.value[k]
        if robot.kinds[k] == "continuous":  # a turn apart is the same pose: -pi is +pi
            offset = np.remainder(offset + np.pi, 2 * np.pi) - np.pi
        away = float(np.max(np.abs(offset)))
        if names[k] in data.unlogged or away <= limit[k]:
            continue

        def shown(x: float, k: int = k) -> str:
            return f"{1000 * x:.3g} mm" if prismatic[k] else f"{np.degrees(x):.3g} deg"

        raise LogError(
            path,
            f"{names[k]} is held at {shown(float(held.value[k]))} by {source} but logged up to "
            f"{shown(away)} from there, beyond the {shown(float(limit[k]))} --hold-tolerance "
            "allows: was the log recorded at that hold? a payload fitted at the declared pose "
            "would be wrong",
        )


def check_moves(
    path: Path, names: tuple[str, ...], data: ProcessedData, held: NDArray[np.bool_]
) -> None:
    span = data.q.max(axis=0) - data.q.min(axis=0)
    still = ~held & (span < STILL)
    if np.any(still):
        k = int(np.flatnonzero(still)[0])
        raise LogError(
            path,
            f"{names[k]} should move (the coefficients give it a trajectory) but stays within "
            f"{span[k]:.2g} rad in the log; is this the log of that trajectory?",
        )
