"""``excit identify`` as a library call: logs in, identified parameters and their files out.

Files: ``parameters.yaml`` (schema excit.parameters/1, written by
:mod:`excit_cli.files.parameters`), ``report.json``, ``torques.png`` (with ``--validate``) and,
for a body identification by LMI, ``identified.urdf`` and ``identified.drives.yaml`` (the fitted
drive parameters as a drives file).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.commands.identify_inputs import Inputs, check_request, load_inputs, smoothed_log
from excit_cli.commands.identify_payload import (
    Estimate,
    estimate_payload,
    paired_data,
    payload_warnings,
)
from excit_cli.commands.reading import ReadingOptions, RunSetup
from excit_cli.dynamics.robot import Robot
from excit_cli.events import NO_EVENTS, Events
from excit_cli.files.identify_report import (
    IdentifyInputs,
    ProcessedLog,
    alignment_report,
    identify_report,
    input_files,
    validation_entry,
)
from excit_cli.files.outfolder import atomic_outputs, claim_output_dir
from excit_cli.files.outputs import report_json
from excit_cli.files.parameters import identified_drives, identified_urdf, parameters_yaml
from excit_cli.identification.alignment import Alignment
from excit_cli.identification.estimators import (
    PRIOR_WEIGHT,
    BodyIdentification,
    Score,
    Scores,
    identify_body,
)
from excit_cli.identification.friction import coulomb_width
from excit_cli.identification.gates import (
    FitQuality,
    eps_r_gate_failed,
    model_error_warnings,
    quality_warnings,
    units_warnings,
)
from excit_cli.identification.least_squares import Fit
from excit_cli.identification.payload_fit import PayloadIdentification
from excit_cli.identification.preprocess import ProcessedData
from excit_cli.plots.identify import parameters_job, torques_job
from excit_cli.plots.process import PlotJob, Plotter, draw_here, drawing

IDENTIFY_FILES = (
    "parameters.yaml",
    "report.json",
    "torques.png",
    "torques_validation.png",
    "parameters.png",
    "identified.urdf",
    "identified.drives.yaml",
)


@dataclass(frozen=True)
class IdentifyRequest:
    """Everything ``excit identify`` is asked to do (each field is the option of its name).

    Attributes:
        logs: the logs of the excitation (formats: ``formats.logs.LOG_READERS``);
            ``LOG@START:END`` [s] or ``LOG@rows=FIRST:STOP`` reads a window (so do
            ``validate``, ``unloaded_logs``).
        setup: the robot, the trajectory, the holds, the payload frame, the pairing, the
            friction differences, the figures, the cell config (:class:`RunSetup`, as
            calibrate's).
        model: 'body' (base parameters + drives) or 'payload'.
        slow_rows: ``reading.non_periodic``: 'drop' | 'keep' the rows slower than the velocity
            resolution in the fit (None: drop).
        validate: a log of another trajectory, for its eps_r.
        unloaded_logs: the same trajectory without the payload (a difference fit).
        body_parameters: parameters.yaml of a body identification (payload model).
        drives: a drives YAML (None: the robot's shipped one, else none).
        estimator: 'lmi' | 'ols' | 'wls'.
        offsets: body: a torque offset per joint [N m or N]; difference fits: its difference.
        friction: body: 'symmetric' | 'asymmetric' Coulomb friction.
        out: output directory.
        reading: how the logs are read and processed (:class:`ReadingOptions`: format, units,
            columns, gains, windows, filtering, velocities).
        prior_weight: lmi's pull towards the URDF, relative to the weakest seen data.
        max_eps_r: quality gate on eps_r (fit or validation), or None.
    """

    logs: tuple[Path, ...]
    setup: RunSetup = field(default_factory=RunSetup)
    model: str = "body"
    slow_rows: str | None = None
    validate: Path | None = None
    unloaded_logs: tuple[Path, ...] = ()
    body_parameters: Path | None = None
    drives: Path | None = None
    estimator: str = "lmi"
    offsets: bool = True
    friction: str = "symmetric"
    out: Path = Path("excit-identify")
    reading: ReadingOptions = field(default_factory=ReadingOptions)
    prior_weight: float = PRIOR_WEIGHT
    max_eps_r: float | None = None


class ValidationLog(NamedTuple):
    """The validation log: its path as given (a window ``@...`` kept) and its processing."""

    path: Path
    processed: ProcessedLog


@dataclass(frozen=True)
class IdentifyOutcome:
    """What a run produced: the estimate, its scores and checks, the files written.

    report.json is :meth:`document` (written once, at the end of the run; ``--json`` prints it).

    Attributes:
        body: the body identification (model 'body'), else None.
        payload: the payload identification (model 'payload'), else None.
        files: paths written.
        quality: what the quality gates judged (eps_r of the fit and of the validation, cond).
        scores: eps_r and RMS error per joint of the fit and of the validation.
        gate_failed: ``max_eps_r`` was missed (exit code 3; the files are written).
        model: 'body' or 'payload'.
        inputs: the files read, with their sha256 and the URDF's warnings.
        logs: each identification log's processing (a difference fit: the loaded logs').
        unloaded_logs: each unloaded log's (a difference fit), else empty.
        alignments: how each loaded log was paired with its unloaded one (a difference fit).
        validation: the validation log (its score: ``scores.validation``), or None.
        warnings: the run's warnings (the URDF's are in ``inputs``), in the report's order.
        total_time_s: the run's wall time up to report.json [s] (NaN until it is written).
    """

    body: BodyIdentification | None
    payload: PayloadIdentification | None
    files: tuple[Path, ...]
    quality: FitQuality
    scores: Scores
    gate_failed: bool
    model: str
    inputs: IdentifyInputs
    logs: tuple[ProcessedLog, ...]
    unloaded_logs: tuple[ProcessedLog, ...]
    alignments: tuple[Alignment, ...]
    validation: ValidationLog | None
    warnings: tuple[str, ...]
    total_time_s: float = float("nan")

    @property
    def fit(self) -> Fit:
        """The fit (the body's, else the payload's): its values, cond, estimator and solver."""
        identified = self.body if self.body is not None else self.payload
        assert identified is not None  # one of them, by the model
        return identified.fit

    def document(self) -> dict[str, Any]:
        """report.json's content (schema excit.identify-report/1; keys: docs/files.md)."""
        names = self.scores.joints
        report = identify_report(self.inputs, self.model, self.logs, self, self.scores)
        if self.unloaded_logs:
            report["preprocessing"]["unloaded_rows"] = [d.row_counts() for d in self.unloaded_logs]
        if self.alignments:
            report["alignment"] = alignment_report(self.alignments, names)
        report["warnings"] = list(self.warnings)
        if self.validation is not None and self.scores.validation is not None:
            path, processed = self.validation
            report["validation"] = validation_entry(path, names, self.scores.validation, processed)
        report["total_time_s"] = self.total_time_s
        return report


def run_identify(
    request: IdentifyRequest,
    events: Events | None = None,
    *,
    plotter: Plotter | None = None,
) -> IdentifyOutcome:
    """Read, preprocess, identify, validate and write every output (all or nothing).

    Args:
        events: told each step as it starts ('reading NAME' per log, 'solving (ESTIMATOR)',
            'writing'), then, once the files are written, the report's warnings: the URDF's
            (``inputs.urdf.warnings``) and ``warnings``.
        plotter: draws the figures (default: in this process); the command line's starts a
            child process early (:mod:`excit_cli.plots.process`). Not an event: a handle the
            run draws with.
    """
    events = NO_EVENTS if events is None else events
    started = time.perf_counter()
    check_request(request)
    inputs = load_inputs(request)
    # Claimed before the long part: a busy or unwritable --out fails now. A log refused
    # below still leaves no folder (the claim removes the folders it made).
    with claim_output_dir(request.out):
        outcome = _identify(request, inputs, events.stage, plotter, started)
    for note in (*outcome.inputs.urdf_warnings, *outcome.warnings):
        events.warning(note)
    return outcome


class _Logs(NamedTuple):
    """The processed logs: identification, unloaded (paired runs) and validation."""

    data: list[ProcessedData]
    unloaded: list[ProcessedData] | None
    alignments: list[Alignment]
    validation: ProcessedData | None


def _identify(
    request: IdentifyRequest,
    inputs: Inputs,
    stage: Callable[[str], None],
    plotter: Plotter | None,
    started: float,
) -> IdentifyOutcome:
    logs, inputs = _read_logs(request, inputs, stage)
    data, unloaded = logs.data, logs.unloaded
    stage(f"solving ({request.estimator})")
    if request.model == "body":
        estimate = _estimate_body(request, inputs, data)
    else:
        estimate = estimate_payload(request, inputs, data, unloaded)
    # predicted once, for eps_r and the torque figure (never again in the plotting); a
    # difference fit's are the torques it fitted, loaded minus unloaded, and its fit of them
    torques = _stacked(data, estimate) if unloaded is None else _difference(estimate)
    measured, predicted, fitted = torques
    scores = (Score.of(measured, predicted), Score.of(measured[fitted], predicted[fitted]))
    # the validation log scored on every row: nothing of it is fitted, so none is left out
    validated = None if logs.validation is None else _stacked([logs.validation], estimate)
    difference = estimate.payload is not None and estimate.payload.method == "difference"
    checked = None if validated is None else Score.of(validated.measured, validated.predicted)
    names = inputs.robot.joint_names
    quality = FitQuality.of(names, scores[0], estimate.fit.cond, checked, difference)
    validation = None
    if request.validate is not None and logs.validation is not None:
        validation = ValidationLog(request.validate, ProcessedLog.of(logs.validation))
    outcome = IdentifyOutcome(
        estimate.body,
        estimate.payload,
        tuple(request.out / f for f in _file_names(request, estimate, validation is not None)),
        quality,
        Scores(
            names,
            tuple("N" if p else "N m" for p in inputs.robot.is_prismatic()),
            *scores,
            sum(d.rows_left_out for d in data),
            checked,
        ),
        eps_r_gate_failed(quality, request.max_eps_r),
        request.model,
        _sources(request, inputs),
        tuple(ProcessedLog.of(d) for d in data),
        tuple(ProcessedLog.of(d) for d in logs.unloaded or ()),
        tuple(logs.alignments),
        validation,
        (*_warnings(request, inputs, logs, estimate, scores[0]), *quality_warnings(quality)),
    )
    stage("writing")
    return _write_outputs(
        request,
        inputs,
        estimate,
        (logs, torques, validated),
        outcome,
        (started, plotter or draw_here),
    )


def _read_logs(
    request: IdentifyRequest, inputs: Inputs, stage: Callable[[str], None]
) -> tuple[_Logs, Inputs]:
    """Every log read and processed; ``inputs`` with the logs' Coulomb smoothing (single runs)."""
    alignments: list[Alignment] = []
    unloaded: list[ProcessedData] | None = None
    if request.unloaded_logs:
        data, unloaded, alignments = paired_data(request, inputs, stage)
    else:
        processed, noise = zip(
            *(_read(p, request, inputs, stage) for p in request.logs), strict=True
        )
        data = list(processed)
        # one Coulomb smoothing for the fit and every prediction (identification.friction)
        drives = dataclasses.replace(inputs.drives, coulomb_width=coulomb_width(list(noise)))
        inputs = dataclasses.replace(inputs, drives=drives)
    validation = None
    if request.validate is not None:
        # scored on every row: nothing of the validation log is fitted, so none is left out
        validation = _read(request.validate, request, inputs, stage)[0]
        validation = dataclasses.replace(validation, fit_rows=None)
    return _Logs(data, unloaded, alignments, validation), inputs


def _sources(request: IdentifyRequest, inputs: Inputs) -> IdentifyInputs:
    """The files the run read (report.json's ``inputs``), hashed now."""
    return input_files(
        inputs.robot,
        request.logs,
        request.unloaded_logs,
        request.setup.coefficients,
        inputs.drives_path,
        request.body_parameters,
    )


def _warnings(
    request: IdentifyRequest, inputs: Inputs, logs: _Logs, estimate: Estimate, score: Score
) -> list[str]:
    """The run's warnings but the quality gates' (``score``: the fit's on every sample)."""
    data, names = logs.data, inputs.robot.joint_names
    validation = [] if logs.validation is None else [logs.validation]
    everything = [*data, *(logs.unloaded or []), *validation]
    return [
        *inputs.warnings,
        *(w for d in everything for w in d.warnings),
        *payload_warnings(estimate.payload, inputs.gains, logs.alignments, names),
        *units_warnings(request.model, request.reading.units, score.eps_r, inputs, data),
        *_asymmetry_warnings(estimate.body, inputs.robot),
        *_model_error_warnings(names, data[0], estimate),
    ]


def _file_names(request: IdentifyRequest, estimate: Estimate, validated: bool) -> list[str]:
    """The files the run writes, in the order they are listed."""
    plots = ["torques.png", "parameters.png"] if request.setup.plots else []
    files = ["parameters.yaml", "report.json", *plots]
    files += ["torques_validation.png"] if request.setup.plots and validated else []
    body = estimate.body
    if body is not None and body.fit.standard is not None:
        files += ["identified.urdf", "identified.drives.yaml"]
    return files


def _model_error_warnings(
    names: tuple[str, ...], first: ProcessedData, estimate: Estimate
) -> list[str]:
    """gates.model_error_warnings on the first log's grid (a difference fit: the first pair's)."""
    payload, rows = estimate.payload, len(first.t)
    if payload is not None and payload.difference is not None:
        predicted = payload.difference.fitted[:rows]
        residual = payload.difference.measured[:rows] - predicted
        load = payload.friction is not None and payload.friction.load is not None
    else:
        predicted = estimate.predict(first)
        residual = first.tau - predicted
        load = estimate.body is not None and estimate.body.load is not None
    hint = None if load else "--friction-load"
    return model_error_warnings(names, first, residual, predicted, estimate.fit.uncertainty, hint)


def _asymmetry_warnings(body: BodyIdentification | None, robot: Robot) -> list[str]:
    """``--friction asymmetric`` whose asymmetry the base set regrouped (into an offset or a
    constant gravity force): those joints' directions are not identified."""
    if body is None or "fd" not in body.drives.drive_names():
        return []
    joints = [
        robot.joint_names[j] for j in body.limits.moving if f"fd{j + 1}" not in body.fit.names
    ]
    if not joints:
        return []
    hint = "; --no-offsets fits them when the torques have no offset" if body.drives.offset else ""
    return [
        f"--friction asymmetric: the Coulomb asymmetry of {', '.join(joints)} is regrouped with "
        "a constant torque (the offset, or a constant gravity force), which it is while a joint "
        f"moves: their two directions are not identified{hint} (docs/design.md)"
    ]


def _read(
    path: Path, request: IdentifyRequest, inputs: Inputs, stage: Callable[[str], None]
) -> tuple[ProcessedData, FloatArray]:
    stage(f"reading {path.name}")
    return smoothed_log(path, request, inputs)


def _estimate_body(request: IdentifyRequest, inputs: Inputs, data: list[ProcessedData]) -> Estimate:
    robot = inputs.robot
    body = identify_body(
        robot,
        data,
        request.estimator,
        inputs.drive_values,
        inputs.drives,
        inputs.held,
        request.prior_weight,
        request.model == "body" and request.setup.friction_load is True,
    )

    def predict(d: ProcessedData) -> FloatArray:
        return body.predict(robot, d)

    return Estimate(body, None, body.fit, predict)


def _write_outputs(
    request: IdentifyRequest,
    inputs: Inputs,
    estimate: Estimate,
    logs: tuple[_Logs, _Torques, _Torques | None],
    outcome: IdentifyOutcome,
    run: tuple[float, Plotter],
) -> IdentifyOutcome:
    """Write every output at once, report.json last (:meth:`IdentifyOutcome.document`).

    Args:
        logs: the processed logs, the identification logs' torques (:func:`_stacked`, or
            :func:`_difference` of a difference fit), and the validation log's, if any.
        outcome: the run's outcome but its time.
        run: the run's start (``time.perf_counter()``) and the plotter drawing its figures.

    Returns:
        The outcome with the run's time.
    """
    robot, drives, body = inputs.robot, inputs.drives, estimate.body
    processed, torques, validated = logs
    with atomic_outputs(request.out, IDENTIFY_FILES) as stage:
        jobs: list[PlotJob] = []
        if request.setup.plots:
            jobs = _figures(request, inputs, estimate, (processed.data, torques), stage)
            if processed.validation is not None and validated is not None:
                jobs.append(_validation_job(request, robot, processed.validation, validated, stage))
        # handed first: the plot process draws while the files below are written
        with drawing(run[1], jobs):
            (stage / "parameters.yaml").write_text(
                parameters_yaml(robot, body, estimate.payload, drives)
            )
            if body is not None and body.fit.standard is not None:
                (stage / "identified.urdf").write_text(
                    identified_urdf(robot, body.fit.standard, drives)
                )
                (stage / "identified.drives.yaml").write_text(
                    identified_drives(robot, body.fit.standard, drives)
                )
        outcome = dataclasses.replace(outcome, total_time_s=time.perf_counter() - run[0])
        (stage / "report.json").write_text(report_json(outcome.document()))
    return outcome


def _figures(
    request: IdentifyRequest,
    inputs: Inputs,
    estimate: Estimate,
    torques: tuple[list[ProcessedData], _Torques],
    stage: Path,
) -> list[PlotJob]:
    """torques.png of the identification log(s) and parameters.png, as jobs.

    A difference fit's torques.png shows what it fitted: the loaded minus the unloaded
    torques against the fitted difference, with the eps_r the report gives.
    """
    from excit_cli.dynamics.regressor import standard_parameters

    robot, body = inputs.robot, estimate.body
    data, (measured, predicted, _) = torques
    title = "identification log " + ", ".join(str(p) for p in request.logs)
    labels = None
    if request.unloaded_logs:
        unloaded = ", ".join(str(p) for p in request.unloaded_logs)
        title = f"loaded minus unloaded: {', '.join(str(p) for p in request.logs)} - {unloaded}"
        labels = ("loaded - unloaded", "fitted difference")
    dt = data[0].dt  # the raw samples scored are those of the processed grid
    job = torques_job(stage / "torques.png", title, measured, predicted, robot, dt, labels)[0]
    prior = None
    if body is not None and body.fit.standard is not None:
        prior = standard_parameters(robot, inputs.drives, inputs.drive_values.as_standard())
    return [job, parameters_job(stage / "parameters.png", robot, body, estimate.payload, prior)]


def _validation_job(
    request: IdentifyRequest,
    robot: Robot,
    validation: ProcessedData,
    torques: _Torques,
    stage: Path,
) -> PlotJob:
    """The job drawing torques_validation.png (``torques``: its measured and predicted)."""
    measured, predicted, _ = torques
    title = f"validation log {request.validate}"
    path = stage / "torques_validation.png"
    return torques_job(path, title, measured, predicted, robot, validation.dt)[0]


class _Torques(NamedTuple):
    """The samples eps_r scores, of logs one after the other, and the fit's prediction of them.

    Attributes:
        measured, predicted: (K, n) the raw torques on the logs' processed grids
            (``ProcessedData.raw_tau``) [N m or N], and the prediction at each one's row.
        fitted: (K,) True for the samples of the rows the fit used.
    """

    measured: FloatArray
    predicted: FloatArray
    fitted: NDArray[np.bool_]


def _difference(estimate: Estimate) -> _Torques:
    """A difference fit's torques (loaded minus unloaded) and its fit of them, every row
    fitted (a difference fit pairs rows one for one and leaves none out)."""
    assert estimate.payload is not None and estimate.payload.difference is not None
    difference = estimate.payload.difference
    fitted = np.ones(difference.measured.shape[0], bool)
    return _Torques(difference.measured, difference.fitted, fitted)


def _stacked(data: list[ProcessedData], estimate: Estimate) -> _Torques:
    """Every sample the logs' eps_r scores, the fit's prediction of it, whether it was fitted."""
    measured = np.vstack([d.raw_tau for d in data])
    predicted = np.vstack([estimate.predict(d)[d.raw_index] for d in data])
    fitted = [
        np.ones(d.raw_index.shape, bool) if d.fit_rows is None else d.fit_rows[d.raw_index]
        for d in data
    ]
    return _Torques(measured, predicted, np.concatenate(fitted))
