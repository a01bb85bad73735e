"""``excit calibrate`` as a library call: drive gains from one known weight.

A loaded run (a payload of known mass) and an unloaded run of the same trajectory are paired
(:mod:`excit_cli.identification.alignment`) and processed as ``excit identify --model payload
--unloaded-log`` does; :func:`excit_cli.identification.gains.calibrate_gains` then fits, per
moving joint, the gain factor, with the payload's other parameters and the friction
differences. Files: ``calibration.yaml`` (schema excit.calibration/2, what ``--torque-scale``
reads; it records the robot), ``report.json`` and ``torques.png`` (the difference torques
against their fit, with the residual; not with ``--no-plots``). The fit is checked
(warnings, as identify's gates): its eps_r overall and per joint, the fitted payload's
physical consistency and the reach of its com; a negative gain is refused (the logs swapped,
or a torque column of the opposite sign: :mod:`excit_cli.identification.payload_checks`).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from excit_cli.commands.identify import IdentifyRequest
from excit_cli.commands.identify_inputs import Inputs, check_request, load_inputs
from excit_cli.commands.identify_payload import paired_data
from excit_cli.commands.reading import ReadingOptions, RunSetup
from excit_cli.dynamics.payload import payload_frame
from excit_cli.events import NO_EVENTS, Events
from excit_cli.files.calibration import (
    CALIBRATION_UNITS,
    GainSource,
    calibration_yaml,
    robot_record,
)
from excit_cli.files.identify_report import (
    IdentifyInputs,
    ProcessedLog,
    alignment_report,
    input_files,
    per_joint,
)
from excit_cli.files.outfolder import atomic_outputs, claim_output_dir
from excit_cli.files.outputs import finite_or_none, report_json
from excit_cli.identification.alignment import Alignment, alignment_warnings
from excit_cli.identification.estimators import Score
from excit_cli.identification.gains import GAIN_STD_LIMIT, GainCalibration, calibrate_gains
from excit_cli.identification.gates import EPS_R_WARNING, by_joint, joint_outlier_warnings
from excit_cli.identification.payload_checks import (
    check_gain_signs,
    com_reach,
    consistency_problem,
    payload_check_warnings,
)
from excit_cli.options import COM_DISTANCE, PAYLOAD_COM, PAYLOAD_MASS, parse_numbers
from excit_cli.plots.identify import torques_job
from excit_cli.plots.process import PlotJob, Plotter, draw_here, drawing
from excit_cli.version import __version__

CALIBRATE_FILES = ("calibration.yaml", "report.json", "torques.png")
CALIBRATE_REPORT_SCHEMA = "excit.calibrate-report/1"


@dataclass(frozen=True)
class CalibrateRequest:
    """What ``excit calibrate`` is asked to do (each field is the option of its name).

    The two runs are read, paired and processed as ``excit identify --model payload
    --unloaded-log`` does (:meth:`identify_request`).

    Attributes:
        loaded: the log of the run with the known payload (``LOG@START:END`` or
            ``LOG@rows=FIRST:STOP`` reads a window, as identify's).
        unloaded_log: the log of the same trajectory without it.
        payload_mass: the known payload's mass [kg].
        payload_com: its centre of mass "x,y,z" in the payload frame [m], if known.
        reading: how the logs are read and processed, as identify's
            (:class:`~excit_cli.commands.reading.ReadingOptions`; its ``torque_scale``: the
            nominal gains, default 1 for every joint).
        setup: the robot, the trajectory (its period, harmonics and holds), the payload
            frame, the pairing, the friction differences (``friction_load`` None: off), the
            figure (torques.png), the cell config: as identify's
            (:class:`~excit_cli.commands.reading.RunSetup`).
        offsets: fit a torque offset difference per joint too (off by default, unlike
            identify's difference fit: see :func:`run_calibrate`).
        max_com_distance: the reach [m] beyond which a fitted com is warned about (None: from
            the mass, :func:`excit_cli.identification.payload_checks.com_reach`).
        out: output directory.
    """

    loaded: Path
    unloaded_log: Path
    payload_mass: float
    payload_com: str | None = None
    reading: ReadingOptions = field(default_factory=ReadingOptions)
    setup: RunSetup = field(default_factory=RunSetup)
    offsets: bool = False
    max_com_distance: float | None = None
    out: Path = Path("excit-calibrate")

    def identify_request(self) -> IdentifyRequest:
        """The payload difference fit of the two runs, as identify would be asked for it."""
        return IdentifyRequest(
            logs=(self.loaded,),
            setup=self.setup,
            model="payload",
            unloaded_logs=(self.unloaded_log,),
            offsets=self.offsets,
            out=self.out,
            reading=self.reading,
        )


class FittedPayload(NamedTuple):
    """The payload the calibration fitted with the gains (report.json's ``payload``, in part;
    its parameters: ``GainCalibration.payload``).

    Attributes:
        mass: the known mass it was given [kg].
        frame: the frame carrying it.
        com_distance: its fitted com's distance from the frame's origin [m].
        physically_consistent: its fitted parameters are a physical body.
        com_reach: the com distance beyond which it is warned about [m]
            (``max_com_distance``, else :func:`~excit_cli.identification.payload_checks.com_reach`).
        com_given: the known com as given (``payload_com``, "x,y,z" [m]), or None.
    """

    mass: float
    frame: str
    com_distance: float
    physically_consistent: bool
    com_reach: float
    com_given: str | None


@dataclass(frozen=True)
class CalibrateOutcome:
    """The gains: nominal, fitted, kept; their fit and checks; the files written.

    report.json is :meth:`document` (written once, at the end of the run; ``--json`` prints
    it), calibration.yaml :meth:`calibration_document`.

    Attributes:
        nominal: (n,) the gains the logs were read with (``torque_scale``; 1 without).
        gains: (n,) the gains kept: fitted where the data determine them, else nominal.
        calibration: the fit (gain factors, payload, friction differences, their std).
        files: paths written.
        joints: (n,) the robot's joint names.
        gains_std: (n,) the fitted gains' std [-] (not finite: not fitted).
        score: the difference torques' fit per joint (eps_r [-], RMS residual [N m or N]).
        payload: the fitted payload.
        robot: the robot's name (calibration.yaml's ``robot``, with the URDF's sha256).
        nominal_source: where the nominal gains come from: 'none', 'list' or 'calibration'.
        inputs: the files read, with their sha256 and the URDF's warnings.
        loaded_logs, unloaded_logs: each paired run's processing.
        alignments: how the runs were paired.
        warnings: the run's warnings, in the report's order.
        total_time_s: the run's wall time up to report.json [s] (NaN until it is written).
    """

    nominal: tuple[float, ...]
    gains: tuple[float, ...]
    calibration: GainCalibration
    files: tuple[Path, ...]
    joints: tuple[str, ...]
    gains_std: tuple[float, ...]
    score: Score
    payload: FittedPayload
    robot: str
    nominal_source: GainSource
    inputs: IdentifyInputs
    loaded_logs: tuple[ProcessedLog, ...]
    unloaded_logs: tuple[ProcessedLog, ...]
    alignments: tuple[Alignment, ...]
    warnings: tuple[str, ...]
    total_time_s: float = float("nan")

    def calibration_document(self) -> dict[str, Any]:
        """calibration.yaml's content after schema and units (plain floats, joint-keyed)."""
        names, cal = self.joints, self.calibration
        nominal = np.array(self.nominal)
        std = cal.factor_std * nominal
        kept = _kept(names, cal)
        given = (
            "the nominal value given"
            if self.nominal_source != "none"
            else "1 (no nominal gain was given)"
        )
        return {
            "robot": robot_record(self.robot, self.inputs.urdf_sha256, names),
            "torque_scale": {n: float(g) for n, g in zip(names, self.gains, strict=True)},
            "torque_scale_std": {n: finite_or_none(s) for n, s in zip(names, std, strict=True)},
            "nominal_torque_scale": {n: float(g) for n, g in zip(names, nominal, strict=True)},
            "determined": {n: bool(d) for n, d in zip(names, cal.determined, strict=True)},
            "kept_nominal": kept,
            "kept_nominal_reason": (
                f"std above {100 * GAIN_STD_LIMIT:g} % of the gain, or the joint does not move "
                "or carry the payload: "
                f"keeps {given}"
            )
            if kept
            else None,
            "eps_r": cal.eps_r,
            "alignment": _plain(alignment_report(self.alignments, names)),
        }

    def document(self) -> dict[str, Any]:
        """report.json's content (schema excit.calibrate-report/1; keys: docs/files.md)."""
        cal, fitted, names, score = self.calibration, self.payload, self.joints, self.score
        x = cal.payload
        report: dict[str, Any] = {
            "schema": CALIBRATE_REPORT_SCHEMA,
            "excit_version": __version__,
            "units": {"general": "SI (kg, m, s, N m); eps_r a fraction"}
            | CALIBRATION_UNITS
            | {"rms_error_per_joint": "N m (N: prismatic)", "com_distance": "m", "com_reach": "m"},
            "inputs": self.inputs.entry(),
            "payload_mass": fitted.mass,
            "payload_com_given": fitted.com_given,
            "gain_factor": per_joint(names, cal.factor),
            "gain_factor_std": per_joint(names, cal.factor_std),
            "cond": cal.cond,
            "payload": {
                "frame": fitted.frame,
                "mass": float(x[0]),
                "com": (x[1:4] / x[0]).tolist(),
                "com_distance": fitted.com_distance,
                "com_reach": fitted.com_reach,
                "parameters": [float(v) for v in x],
                "physically_consistent": fitted.physically_consistent,
            },
            "total_time_s": self.total_time_s,
        } | self.calibration_document()
        report["eps_r_per_joint"] = per_joint(names, score.eps_r_per_joint)
        report["rms_error_per_joint"] = per_joint(names, score.rms_per_joint)
        if cal.friction is not None:
            f = cal.friction
            report["friction_difference"] = {
                n: {"viscous": float(f.viscous[i]), "coulomb": float(f.coulomb[i])}
                | ({} if f.load is None else {"load": float(f.load[i])})
                for i, n in enumerate(f.joints)
            }
        if cal.offsets is not None:
            o = cal.offsets
            report["offset_difference"] = {
                n: {"offset": float(o.offset[i]), "offset_std": float(o.offset_std[i])}
                for i, n in enumerate(o.joints)
            }
        report["warnings"] = list(self.warnings)
        # as identify's report counts them (a difference fit leaves no row out)
        report["preprocessing"] = {
            "rows": [d.row_counts() for d in self.loaded_logs],
            "unloaded_rows": [d.row_counts() for d in self.unloaded_logs],
        }
        return report


def run_calibrate(
    request: CalibrateRequest, events: Events | None = None, *, plotter: Plotter | None = None
) -> CalibrateOutcome:
    """Pair, fit the gains and write calibration.yaml, report.json, torques.png (all or nothing).

    ``events`` is told the report's ``warnings`` once the files are written. ``plotter``
    draws torques.png (default: in this process; the command line's is a child process
    started early, :mod:`excit_cli.plots.process`): a handle the run draws with, not an event.

    Offset differences are fitted only with ``request.offsets`` (``--offsets``; off by
    default, unlike identify's difference fit). Over a calibration
    trajectory's small motion the payload's gravity torque is nearly constant, and an offset
    column takes the very part of the difference that fixes the gain (docs/design.md).
    """
    started = time.perf_counter()
    reading = request.identify_request()
    PAYLOAD_MASS.check(request.payload_mass, "--payload-mass")
    if request.max_com_distance is not None:
        COM_DISTANCE.check(request.max_com_distance, "--max-com-distance")
    com = None
    if request.payload_com is not None:
        xyz = ("x", "y", "z")
        com = np.array(parse_numbers(request.payload_com, "--payload-com", 3, xyz))
        PAYLOAD_COM.check_all(list(com), "--payload-com", xyz)
    check_request(reading)
    inputs = load_inputs(reading)  # every input checked that can be before the logs are read
    with claim_output_dir(reading.out):  # a folder it cannot write fails now, not after the fit
        outcome = _calibrate(request, reading, inputs, com, (started, plotter or draw_here))
    for note in outcome.warnings:
        (NO_EVENTS if events is None else events).warning(note)
    return outcome


def _calibrate(
    request: CalibrateRequest,
    reading: IdentifyRequest,
    inputs: Inputs,
    com: np.ndarray | None,
    run: tuple[float, Plotter],
) -> CalibrateOutcome:
    """The work of :func:`run_calibrate` once its inputs are checked and its folder claimed.

    Args:
        run: the run's start (``time.perf_counter()``) and the plotter drawing torques.png.
    """
    robot = inputs.robot
    paired = paired_data(reading, inputs)
    frame = payload_frame(robot, reading.setup.payload_frame)
    cal = calibrate_gains(
        robot,
        paired.loaded,
        paired.unloaded,
        frame,
        request.payload_mass,
        com,
        inputs.held,
        reading.setup.load_friction,
        request.offsets,
        reading.setup.friction_load is True,  # off by default: partly a gain change (docs)
    )
    check_gain_signs(cal.factor, cal.factor_std, robot.joint_names)  # before any file
    nominal = (
        np.ones(robot.n_joints) if inputs.torque_scale is None else np.array(inputs.torque_scale)
    )
    gains = np.where(cal.determined, cal.factor * nominal, nominal)
    x = cal.payload
    assert cal.difference is not None  # calibrate_gains keeps it
    reach = com_reach(request.payload_mass, request.max_com_distance)
    score = Score.of(cal.difference.measured, cal.difference.fitted)
    fitted = FittedPayload(
        request.payload_mass,
        frame.name,
        float(np.linalg.norm(x[1:4] / x[0])),
        not consistency_problem(x),
        reach,
        request.payload_com,
    )
    names = robot.joint_names
    checks = payload_check_warnings(x, fitted.frame, reach, request.payload_com is not None)
    outliers = joint_outlier_warnings("calibration fit", by_joint(names, score))
    notes = [*inputs.warnings, *checks, *outliers]
    written = CALIBRATE_FILES if reading.setup.plots else CALIBRATE_FILES[:2]
    outcome = CalibrateOutcome(
        tuple(nominal),
        tuple(gains),
        cal,
        tuple(reading.out / f for f in written),
        names,
        tuple(map(float, cal.factor_std * nominal)),
        score,
        fitted,
        robot.name,
        inputs.gains,
        input_files(
            robot, reading.logs, reading.unloaded_logs, reading.setup.coefficients, None, None
        ),
        tuple(ProcessedLog.of(d) for d in paired.loaded),
        tuple(ProcessedLog.of(d) for d in paired.unloaded),
        tuple(paired.alignments),
        tuple(_warnings(cal, paired.alignments, names, _kept(names, cal), notes)),
    )
    with atomic_outputs(reading.out, CALIBRATE_FILES) as stage:
        jobs = []
        if reading.setup.plots:
            jobs = [_torques_job(reading, robot, cal, paired.loaded[0].dt, stage)]
        with drawing(run[1], jobs):  # drawn while the files below are written
            (stage / "calibration.yaml").write_text(
                calibration_yaml(outcome.calibration_document())
            )
            outcome = dataclasses.replace(outcome, total_time_s=time.perf_counter() - run[0])
            (stage / "report.json").write_text(report_json(outcome.document()))
    return outcome


def _torques_job(
    reading: IdentifyRequest, robot: Any, cal: GainCalibration, dt: float, stage: Path
) -> PlotJob:
    """torques.png: the loaded-minus-unloaded torques against the fitted difference, with the
    per-joint eps_r the report gives (``dt``: the paired grid's step [s])."""
    assert cal.difference is not None  # calibrate_gains keeps it
    d = cal.difference
    logs = f"{reading.logs[0]} - {reading.unloaded_logs[0]}"
    title = f"calibration fit, loaded minus unloaded: {logs}"
    labels = ("loaded - unloaded", "fitted difference")
    return torques_job(stage / "torques.png", title, d.measured, d.fitted, robot, dt, labels)[0]


def _kept(names: tuple[str, ...], cal: GainCalibration) -> list[str]:
    """The joints whose gain the data do not determine (kept nominal)."""
    return [n for k, n in enumerate(names) if not cal.determined[k]]


def _plain(value: Any) -> Any:
    """Floats and dicts only (numpy scalars as floats), for yaml.safe_dump."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        return float(value)
    return value


def _warnings(
    cal: GainCalibration,
    alignments: list[Alignment],
    names: tuple[str, ...],
    kept: list[str],
    checks: list[str],
) -> list[str]:
    """The report's warnings: eps_r overall, ``checks`` (the inputs', the payload's, the
    joints' eps_r), the gains kept nominal, the pairing."""
    out = []
    if cal.eps_r > EPS_R_WARNING:
        out.append(
            f"the calibration fit leaves eps_r = {100 * cal.eps_r:.1f} % of the difference "
            f"torques unexplained (above {100 * EPS_R_WARNING:g} %): check the payload mass and "
            "that the runs are the same trajectory"
        )
    out += checks
    if kept:
        out.append(
            f"the data do not determine the gain of {', '.join(kept)} (std above "
            f"{100 * GAIN_STD_LIMIT:g} %, or the joint does not move or carry the payload): kept "
            "the nominal value"
        )
    return out + alignment_warnings(alignments, names)
