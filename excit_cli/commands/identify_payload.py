"""The payload path of ``excit identify``: the body model or the unloaded run subtracted."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.commands.identify_inputs import Inputs, own_window, process_read, read_checked
from excit_cli.domain.logs import JointLog
from excit_cli.dynamics.payload import payload_frame
from excit_cli.dynamics.regressor import DriveModel, standard_parameters
from excit_cli.errors import LogError, TooFewPeriodsError
from excit_cli.files.calibration import GainSource
from excit_cli.files.parameters import read_body_parameters
from excit_cli.identification.alignment import Alignment, alignment_warnings, pair_runs
from excit_cli.identification.estimators import (
    BodyIdentification,
    body_torques,
    hold_still,
)
from excit_cli.identification.gates import EPS_R_WARNING
from excit_cli.identification.lmi import PSEUDO_INERTIA_EPS, pseudo_inertia
from excit_cli.identification.payload_fit import PayloadIdentification, identify_payload
from excit_cli.identification.preprocess import ProcessedData

if TYPE_CHECKING:
    from excit_cli.commands.identify import IdentifyRequest


class Estimate(NamedTuple):
    """An identification and the torques it predicts for processed data [N m or N]."""

    body: BodyIdentification | None
    payload: PayloadIdentification | None
    fit: Any
    predict: Callable[[ProcessedData], FloatArray]


def estimate_payload(
    request: IdentifyRequest,
    inputs: Inputs,
    data: list[ProcessedData],
    unloaded: list[ProcessedData] | None,
) -> Estimate:
    robot = inputs.robot
    frame = payload_frame(robot, request.setup.payload_frame)
    if request.body_parameters is not None:
        known, drives = read_body_parameters(request.body_parameters, robot)
    else:  # the URDF and the drives file, with its offsets and Coulomb asymmetry if any
        values = inputs.drive_values
        drives = DriveModel(
            offset=values.offset is not None, asymmetric=values.coulomb_negative is not None
        )
        known = standard_parameters(robot, drives, values.as_standard())
    payload = identify_payload(
        robot,
        data,
        frame,
        known,
        drives,
        unloaded,
        request.estimator,
        inputs.held,
        request.setup.load_friction,
        offsets=request.offsets,
        load_torque=request.setup.friction_load is not False,
    )

    def predict(d: ProcessedData) -> FloatArray:
        still = hold_still(d, payload.held)
        torques = body_torques(robot, still, known, drives) + payload.predict(robot, still)
        torques[:, [robot.joint_names.index(j) for j in d.unlogged]] = np.nan  # no data
        return torques

    return Estimate(None, payload, payload.fit, predict)


class Paired(NamedTuple):
    """Loaded and unloaded runs paired and processed, one entry per pair."""

    loaded: list[ProcessedData]
    unloaded: list[ProcessedData]
    alignments: list[Alignment]


def paired_data(
    request: IdentifyRequest, inputs: Inputs, stage: Callable[[str], None] | None = None
) -> Paired:
    """Each loaded log with its unloaded log: paired (alignment), then both processed alike.

    Both are read whole, or within their own windows (the unloaded one by default within
    ``--unloaded-start``/``--unloaded-end``, its own clock); ``--start``/``--end`` cut the
    loaded run (without its own window) in its clock and, through the alignment, the unloaded
    run at the same part of the motion. ``stage`` is told each log as
    it is read.
    """
    told = stage or (lambda _: None)
    out = Paired([], [], [])
    for path, other in zip(request.logs, request.unloaded_logs, strict=True):
        told(f"reading {path.name}")
        loaded = read_checked(path, request, inputs, None, None)
        told(f"reading {other.name}")
        window = (
            request.reading.unloaded_start,
            request.reading.unloaded_end,
            "--unloaded-start/--unloaded-end",
        )
        empty = read_checked(other, request, inputs, *window)
        # a loaded log's own window cut it as read; else --start/--end cut the pair
        cut = (
            (None, None)
            if own_window(path, inputs)[1]
            else (request.reading.start, request.reading.end)
        )
        _check_distinct(path, other, loaded.tau, empty.tau)
        read = loaded
        loaded, empty, alignment = pair_runs(loaded, empty, request.setup.pair_tolerance, *cut)
        try:
            out.loaded.append(process_read(loaded, request, inputs))
        except TooFewPeriodsError as exc:
            if len(loaded.t) == len(read.t):  # the loaded log itself is too short
                raise
            raise _cut_by_pairing(other, read, alignment, exc) from exc
        out.unloaded.append(process_read(empty, request, inputs))
        out.alignments.append(alignment)
    return out


def _cut_by_pairing(
    unloaded: Path, loaded: JointLog, alignment: Alignment, exc: TooFewPeriodsError
) -> LogError:
    """The refusal of a pair whose common window, not the loaded log, is too short."""
    start, end = alignment.window_s
    lag = round(alignment.lag_s, 6) + 0.0  # to the microsecond (found to 1e-4 of a sample)
    most = int(exc.periods) - 2  # settling periods the window still allows
    fewer = f" (or --settle-periods {most})" if 0 <= most < exc.settle_periods else ""
    return LogError(
        unloaded,
        f"once paired (lag {lag:g} s), the runs overlap on {start:g} to {end:g} s "
        f"of {loaded.path} ({exc.periods:.3g} periods of {exc.period:g} s; the loaded run holds "
        f"{(loaded.t[-1] - loaded.t[0] + loaded.dt) / exc.period:.3g}): fewer than two whole "
        f"periods remain after dropping {exc.settle_periods} settling period(s); give the "
        f"unloaded run of the whole trajectory{fewer}",
    )


def _check_distinct(
    loaded: Path, unloaded: Path, tau: FloatArray, tau_unloaded: FloatArray
) -> None:
    """Refuse two runs whose torques, as read, are the same row for row: one run given twice
    (the same file, a copy, the same window), whose zero difference no payload explains (the
    fits divided by it: a traceback).

    Raises:
        LogError: naming both logs.
    """
    if tau.shape == tau_unloaded.shape and np.array_equal(tau, tau_unloaded):
        raise LogError(
            unloaded,
            f"the unloaded log has the very torques of the loaded log {loaded}: it is the same "
            "run given twice; --unloaded-log takes the run of the same trajectory without the "
            "payload",
        )


BOUNDARY = 10  # min eigenvalue within this many times the LMI's margin: on the boundary


def payload_warnings(
    payload: PayloadIdentification | None,
    gains: GainSource,
    alignments: list[Alignment],
    names: tuple[str, ...],
) -> list[str]:
    """The report's ``warnings`` of a payload identification (strings, printed by the CLI)."""
    out: list[str] = []
    if payload is not None and payload.eps_r is not None and payload.eps_r > EPS_R_WARNING:
        out.append(
            f"the difference fit leaves eps_r = {100 * payload.eps_r:.1f} % of the loaded-minus-"
            f"unloaded torques unexplained (above {100 * EPS_R_WARNING:g} %): the runs may differ "
            "by more than the payload (gains, friction, alignment)"
        )
    if payload is not None and gains == "list":
        out.append(
            "the drive gains are a plain --torque-scale list, not calibrated on these logs: "
            "a gain k % off biases the payload by about as much; calibrate them on one known "
            "weight with excit calibrate and pass its calibration.yaml to --torque-scale"
        )
    if payload is not None and np.linalg.eigvalsh(pseudo_inertia(payload.fit.values))[0] <= (
        BOUNDARY * PSEUDO_INERTIA_EPS
    ):
        out.append(
            "the payload's inertia sits on the physical-consistency boundary (its pseudo-"
            "inertia is singular): the data do not determine it; trust the mass and com more"
        )
    return out + alignment_warnings(alignments, names)
