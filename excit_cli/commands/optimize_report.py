"""What ``excit optimize`` produced, typed, and its report.json, serialised from it once.

Keys and units are documented in docs/files.md ("Files and units").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from excit_cli.domain.limits import JointLimits
from excit_cli.dynamics.robot import Robot
from excit_cli.dynamics.torques import inverse_dynamics
from excit_cli.excitation.criteria import column_alone
from excit_cli.excitation.optimizer import SearchSummary
from excit_cli.excitation.problem import ExcitationProblem, ExcitationResult
from excit_cli.files.outputs import REPORT_SCHEMA, finite_or_none
from excit_cli.files.run_record import FileRef, OptimizeInputs
from excit_cli.version import __version__

if TYPE_CHECKING:
    from excit_cli.commands.optimize import OptimizeRequest

UNITS = "SI (rad, m, s, N m); start_pose in rad or m, max_jerk in rad/s^3 or m/s^3"


class PeakTorque(NamedTuple):
    """A joint's nominal peak |torque| at the sample times, against its URDF effort limit.

    Attributes:
        peak: the peak [N m, or N for a prismatic joint].
        limit: the URDF effort limit [same unit] (None: unlimited).
        ratio: peak / limit [-] (None: unlimited).
        unit: 'N m' or 'N'.
    """

    peak: float
    limit: float | None
    ratio: float | None
    unit: str


class OptimizeWarnings(NamedTuple):
    """A run's warnings, each as the command line prints it.

    Attributes:
        urdf: the URDF's (told before the search).
        limits: the limits file's (told before the search).
        peak_torque: joints whose nominal peak torque exceeds the URDF effort limit.
        cond: the base parameter that alone makes cond(H_b) large, if one does.
    """

    urdf: tuple[str, ...]
    limits: tuple[str, ...]
    peak_torque: tuple[str, ...]
    cond: tuple[str, ...]


class Approach(NamedTuple):
    """approach.csv's and retreat.csv's move between ``--from-pose`` and the start.

    Attributes:
        duration_s: the move's duration, each way [s].
        from_pose: the pose moved from, every joint [rad or m].
    """

    duration_s: float
    from_pose: tuple[float, ...]


class DryRun(NamedTuple):
    """dry_run.csv: the trajectory slowed down.

    Attributes:
        scale: the slow-down factor [-].
        period_s: the slowed period [s].
        feasible: its margins are all non-negative.
    """

    scale: float
    period_s: float
    feasible: bool


class OptimizeRun(NamedTuple):
    """What a run wrote beside the trajectory, and how long it took.

    Attributes:
        payload_frame: the frame carrying the payload (None: model 'body').
        cycles: periods written to trajectory.csv.
        output_period: row spacing of the CSV outputs [s].
        approach: the move of approach.csv and retreat.csv (None: no ``from_pose``).
        dry_run: dry_run.csv's slow-down and margins (None: no dry run written).
        total_time_s: the run's wall time, its outputs written but report.json [s].
    """

    payload_frame: str | None
    cycles: int
    output_period: float
    approach: Approach | None
    dry_run: DryRun | None
    total_time_s: float


@dataclass(frozen=True)
class OptimizeOutcome:
    """What a run produced; :meth:`document` is its report.json.

    Attributes:
        result: the optimised trajectory.
        problem: the problem it solved (its ``settings``: the period, margin and model).
        files: paths written.
        gate_failed: a quality gate (``max_cond``) was missed (exit code 3).
        run: its payload frame, cycles, output period, moves, dry run and total time.
        request: what it was asked (report.json's ``settings``).
        inputs: the URDF and limits files it read.
        search: what its optimiser searched with.
        peak_torque: per joint, the nominal peak torque against the URDF effort limit.
        warnings: the inputs', the peak torques' and cond(H_b)'s warnings.
    """

    result: ExcitationResult
    problem: ExcitationProblem
    files: tuple[Path, ...]
    gate_failed: bool
    run: OptimizeRun
    request: OptimizeRequest
    inputs: OptimizeInputs
    search: SearchSummary
    peak_torque: Mapping[str, PeakTorque]
    warnings: OptimizeWarnings

    def document(self) -> dict[str, Any]:
        """report.json (and ``excit optimize --json``), schema excit.report/1."""
        return _report_document(self)


def input_files(robot: Robot, limits: JointLimits) -> OptimizeInputs:
    """The URDF and limits files a run read, with the sha256 of their bytes now."""
    sha = limits.sha256()
    limits_file = None if limits.path is None or sha is None else FileRef(limits.path, sha)
    return OptimizeInputs(FileRef(robot.path, robot.sha256()), limits_file)


def peak_torques(problem: ExcitationProblem, result: ExcitationResult) -> dict[str, PeakTorque]:
    """Per joint: the nominal peak |torque| of the trajectory at the sample times."""
    robot = problem.robot
    q, qd, qdd = result.coefficients.evaluate(problem.times)
    tau = inverse_dynamics(robot, q.T, qd.T, qdd.T)
    peak = np.abs(tau).max(axis=0)
    return {
        name: PeakTorque(
            float(peak[k]),
            finite_or_none(robot.effort_limit[k]),
            finite_or_none(peak[k] / robot.effort_limit[k]),
            "N" if robot.kinds[k] == "prismatic" else "N m",
        )
        for k, name in enumerate(robot.joint_names)
    }


def run_warnings(
    problem: ExcitationProblem, result: ExcitationResult, peak: Mapping[str, PeakTorque]
) -> OptimizeWarnings:
    """The run's warnings: its inputs', its peak torques' and its cond(H_b)'s."""
    over = [
        f"{n}: nominal peak torque {p.peak:.4g} exceeds the URDF effort limit {p.limit:.4g}"
        for n, p in peak.items()
        if p.ratio is not None and p.ratio > 1.0
    ]
    return OptimizeWarnings(
        tuple(problem.robot.warnings),
        tuple(problem.limits.warnings),
        tuple(over),
        _cond_warnings(problem, result),
    )


def _cond_warnings(problem: ExcitationProblem, result: ExcitationResult) -> tuple[str, ...]:
    """A note naming the base parameter that alone makes cond(H_b) large, if one does."""
    alone = column_alone(problem.observation_matrix(result.coefficients))
    if alone is None:
        return ()
    j, cond, without = alone
    return (
        f"base parameter '{problem.base.names[j]}' alone makes cond(H_b) {cond:.3g} "
        f"({without:.3g} without it): its column is nearly a combination of the others, as "
        "when a URDF angle or offset is rounded off an exact value or a joint barely moves; "
        "re-optimising cannot fix that: check the URDF and the limits",
    )


def _report_document(outcome: OptimizeOutcome) -> dict[str, Any]:
    """report.json of a run, from its outcome's typed fields (keys in docs/files.md)."""
    result, problem, run, warnings = outcome.result, outcome.problem, outcome.run, outcome.warnings
    coeffs = result.coefficients
    jerk_hi, jerk_lo = coeffs.signals(3)[3].extrema()
    names = problem.robot.joint_names
    urdf, limits = outcome.inputs
    doc: dict[str, Any] = {
        "schema": REPORT_SCHEMA,
        "excit_version": __version__,
        "units": UNITS,
        "inputs": {
            "urdf": {
                "path": str(urdf.path),
                "sha256": urdf.sha256,
                "warnings": list(warnings.urdf),
            },
            "limits": {
                "path": str(None if limits is None else limits.path),
                "sha256": None if limits is None else limits.sha256,
            },
        },
        "seed": result.seed,
        "settings": _report_settings(outcome.request, run.output_period),
        "optimizer": outcome.search.document(),
        "cond": finite_or_none(result.cond),
        "criterion": {"name": result.criterion, "value": finite_or_none(result.value)},
        "model": problem.settings.model,
        "payload_frame": run.payload_frame,
        "n_base": problem.base.n_base,
        "base_parameters": list(problem.base.names),
        "evaluations": result.evaluations,
        "wall_time_s": result.wall_time_s,
        "processes": result.processes,
        "total_time_s": run.total_time_s,
        "feasible": result.feasible,
        "stopped_early": result.stopped_early,
        "start_pose": dict(zip(names, map(float, coeffs.position()(0.0)), strict=True)),
        "max_jerk": {n: float(max(jerk_hi[k], -jerk_lo[k])) for k, n in enumerate(names)},
        "peak_torque": {n: p._asdict() for n, p in outcome.peak_torque.items()},
        "peak_torque_warnings": list(warnings.peak_torque),
        "limits_warnings": list(warnings.limits),
        "cond_warnings": list(warnings.cond),
        "history": [finite_or_none(v) for v in result.history],
        "history_evaluations": [int(n) for n in result.history_evaluations],
    }
    if run.approach is not None:
        doc["approach"] = {
            "duration_s": run.approach.duration_s,
            "from_pose": list(run.approach.from_pose),
        }
    if run.dry_run is not None:
        doc["dry_run"] = run.dry_run._asdict()
    return doc


def _report_settings(request: OptimizeRequest, output_period: float) -> dict[str, Any]:
    """The settings of the run, as report.json lists them."""
    settings = asdict(request.settings)
    settings.update(request.search.as_dict())
    # the evaluations the run may make, as optimizer.budget (TLBO's own field is None unless
    # --evaluations sized the run)
    settings["budget"] = request.search.evaluations
    settings.update(
        {
            "output_period": output_period,
            "cycles": request.cycles,
            "max_cond": request.max_cond,
            "time_budget": request.time_budget,
            "n_samples": request.settings.n_samples,
        }
    )
    return settings
