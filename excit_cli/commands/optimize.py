"""``excit optimize`` as a library call: inputs in, a result and its files out."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from excit_cli.budgets import (
    MAX_HB_ROWS,
    MAX_OUTPUT_ROWS,
    check_evaluations,
    check_population,
    check_processes,
    check_rows,
    check_total_bytes,
    count,
    steps,
    table_bytes,
)
from excit_cli.commands.optimize_report import (
    Approach,
    DryRun,
    OptimizeOutcome,
    OptimizeRun,
    input_files,
    peak_torques,
    run_warnings,
)
from excit_cli.domain.limits import JointLimits
from excit_cli.dynamics.payload import PayloadPlan
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import SettingsError
from excit_cli.events import NO_EVENTS, Events
from excit_cli.excitation import search as optimisers
from excit_cli.excitation.problem import (
    ExcitationProblem,
    ExcitationResult,
    ExcitationSettings,
    build_problem,
)
from excit_cli.files.limits import HoldSpec
from excit_cli.files.outfolder import atomic_outputs, claim_output_dir
from excit_cli.files.outputs import (
    coefficients_yaml,
    margins_csv,
    report_json,
    write_move_csv,
    write_trajectory_csv,
)
from excit_cli.files.run_record import Motion, run_document
from excit_cli.inputs import resolve_inputs
from excit_cli.options import check_seed
from excit_cli.plots.optimize import ConvergenceCurve
from excit_cli.plots.process import PlotJob, Plotter, draw_here, drawing
from excit_cli.trajectory.constraints import margins
from excit_cli.trajectory.fourier import FourierCoefficients
from excit_cli.trajectory.moves import parse_pose, rest_to_rest, slowed
from excit_cli.trajectory.sampling import whole_count

OUTPUT_FILES = (
    "trajectory.csv",
    "coefficients.yaml",
    "margins.csv",
    "report.json",
    "trajectory.png",
    "convergence.png",
)
OPTIONAL_FILES = ("approach.csv", "retreat.csv", "dry_run.csv", "dry_run_margins.csv")


@dataclass(frozen=True)
class OptimizeRequest:
    """Everything ``excit optimize`` is asked to do.

    Attributes:
        robot: a shipped robot's name (ignored when ``urdf`` is given).
        urdf: a URDF path; needs ``limits``.
        limits: a limits YAML; defaults to the robot's config for ``settings.model``.
        hold: ``joint=value,...`` for joints the limits leave out (limits file units).
        out: output directory.
        seed: seed of the run's random choices, 0..2^32 - 1.
        settings, search: trajectory/objective settings; the optimiser and its settings.
        output_period: row spacing of trajectory.csv [s]; defaults to the sample period.
        cycles: periods written to trajectory.csv.
        max_cond: quality gate on cond(H_b), or None.
        time_budget: stop the search after this many seconds [s], or None.
        from_pose: the robot's current pose 'q1,q2,...' (limits file units): writes
            approach.csv and retreat.csv.
        dry_run_scale: also write the trajectory slowed down by this factor (>= 1).
        plots: write trajectory.png and convergence.png (False: ``--no-plots``).
        processes: processes evaluating candidates, or None for the default of
            :class:`excit_cli.excitation.optimizer.RunControls`; without a time budget the
            result is the same for any number.
    """

    robot: str | None = None
    urdf: Path | None = None
    limits: Path | None = None
    hold: HoldSpec | None = None
    out: Path = Path("excit-out")
    seed: int = 0
    settings: ExcitationSettings = field(default_factory=ExcitationSettings)
    search: optimisers.SearchSettings = field(default_factory=optimisers.SearchSettings)
    output_period: float | None = None
    cycles: int = 1
    max_cond: float | None = None
    time_budget: float | None = None
    from_pose: str | None = None
    dry_run_scale: float | None = None
    processes: int | None = None
    plots: bool = True

    def __post_init__(self) -> None:
        check_seed(self.seed)


@dataclass(frozen=True)
class _Inputs:
    """A request's inputs, loaded and checked.

    Attributes:
        robot, limits: the robot and its joint limits.
        output_period: row spacing of the CSV outputs [s].
    """

    robot: Robot
    limits: JointLimits
    output_period: float


def run_optimize(
    request: OptimizeRequest,
    events: Events | None = None,
    *,
    started: float | None = None,
    plotter: Plotter | None = None,
) -> OptimizeOutcome:
    """Optimise, check, and write every output file (all or nothing).

    Args:
        events: told the robot's and the limits file's warnings before the search, the
            search's progress (evaluations of the budget, the best value), then the
            trajectory's warnings (peak torques, cond) once its files are written.
        started: ``time.perf_counter()`` at the start of the run (default: now), for
            report.json's ``total_time_s``: the command line's is before its imports.
        plotter: draws the figures (default: in this process); the command line's starts a
            child process early (:mod:`excit_cli.plots.process`). Neither is an event: both
            are handles the run uses, not news it tells.
    """
    events = NO_EVENTS if events is None else events
    started = time.perf_counter() if started is None else started
    robot, limits = resolve_inputs(
        request.robot, request.urdf, request.limits, request.settings.model, request.hold
    )
    for note in (*robot.warnings, *limits.warnings):
        events.warning(note)
    inputs = _Inputs(robot, limits, _checked_output_period(request, limits))
    outcome = _optimize_into(request, inputs, events, started, plotter or draw_here)
    for note in (*outcome.warnings.peak_torque, *outcome.warnings.cond):
        events.warning(note)
    return outcome


def _checked_output_period(request: OptimizeRequest, limits: JointLimits) -> float:
    """The output period [s], once the run's settings and output sizes passed their checks."""
    settings = request.settings
    if request.cycles < 1:
        raise SettingsError(f"--cycles must be at least 1, got {request.cycles}")
    if request.max_cond is not None and not (
        np.isfinite(request.max_cond) and request.max_cond >= 1.0
    ):
        raise SettingsError(f"--max-cond must be a finite number >= 1, got {request.max_cond}")
    if request.time_budget is not None and not (
        np.isfinite(request.time_budget) and request.time_budget > 0
    ):
        raise SettingsError(
            f"the time budget must be a positive number of seconds, got {request.time_budget}"
        )
    check_processes(request.processes)
    output_period = (
        settings.sample_period if request.output_period is None else request.output_period
    )
    whole_count(settings.period, output_period, "output period")
    check_optimize_sizes(
        settings,
        request.search.population,
        request.cycles,
        request.dry_run_scale,
        output_period,
        (len(limits.moving), len(limits.joint_names)),
        (request.search.evaluations, request.search.budget_cause),
    )
    return output_period


def _optimize_into(
    request: OptimizeRequest,
    inputs: _Inputs,
    events: Events,
    started: float,
    plotter: Plotter,
) -> OptimizeOutcome:
    limits = inputs.limits
    problem = build_problem(inputs.robot, limits, request.settings)
    from_pose = parse_pose(request.from_pose, limits) if request.from_pose else None
    if from_pose is not None:  # a pose outside the limits fails here, before the search
        rest_to_rest(from_pose, from_pose, limits)
    if request.dry_run_scale is not None:
        slowed(
            problem.decode(np.zeros(problem.n_vars)), request.dry_run_scale, inputs.output_period
        )
    # The inputs passed: only now is the folder made, and held until the files are in.
    with claim_output_dir(request.out) as out:
        result = _search(request, problem, events)
        return _write_outputs(request, inputs, (problem, result), from_pose, out, started, plotter)


def _search(
    request: OptimizeRequest,
    problem: ExcitationProblem,
    events: Events,
) -> ExcitationResult:
    """Run the optimiser; a result that violates a bound is a bug (Algorithm 1): nothing written."""
    total, criterion = request.search.evaluations, request.settings.criterion

    def evaluated(count: int, best: float) -> None:
        events.progress(count, total, f"best {criterion} {best:.4g}")

    result = optimisers.run_search(
        problem,
        request.search,
        request.seed,
        request.time_budget,
        evaluated,
        processes=request.processes,
    )
    if not result.feasible:
        raise RuntimeError(
            "internal error: the optimised trajectory violates a bound: "
            + "; ".join(result.margins.violations())
        )
    return result


def _write_outputs(
    request: OptimizeRequest,
    inputs: _Inputs,
    found: tuple[ExcitationProblem, ExcitationResult],
    from_pose: NDArray[np.float64] | None,
    out: Path,
    started: float,
    plotter: Plotter,
) -> OptimizeOutcome:
    """Write every output into ``out`` at once, report.json last, from the outcome.

    Args:
        found: the problem and the search's result.
        started: the run's ``time.perf_counter()`` at its start, for its total time.
    """
    robot, limits, output_period = inputs.robot, inputs.limits, inputs.output_period
    problem, result = found
    coeffs = result.coefficients
    peak = peak_torques(problem, result)
    frame = problem.plan.frame.name if isinstance(problem.plan, PayloadPlan) else None
    files_read = input_files(robot, limits)
    files = list(OUTPUT_FILES)
    if not request.plots:
        files = [f for f in files if not f.endswith(".png")]
    approach, dry_run = None, None
    with atomic_outputs(out, OUTPUT_FILES + OPTIONAL_FILES) as stage:
        # the figures first: a plot process draws them while the files below are written
        jobs = _plot_jobs(result, limits, stage) if request.plots else []
        with drawing(plotter, jobs):
            with (stage / "trajectory.csv").open("w") as f:
                write_trajectory_csv(f, coeffs, robot.joint_names, output_period, request.cycles)
            motion = Motion(
                request.settings.margin, request.from_pose, request.cycles, request.output_period
            )
            model = request.settings.model
            run = run_document(
                files_read, model, frame, request.robot, request.urdf, request.hold, motion
            )
            (stage / "coefficients.yaml").write_text(coefficients_yaml(coeffs, limits, run))
            (stage / "margins.csv").write_text(margins_csv(result.margins, limits))
            if from_pose is not None:
                approach = _write_moves(stage, inputs, coeffs, from_pose, request)
                files += ["approach.csv", "retreat.csv"]
            if request.dry_run_scale is not None:
                dry_run = _write_dry_run(stage, inputs, coeffs, request.dry_run_scale)
                files += ["dry_run.csv", "dry_run_margins.csv"]
        total = time.perf_counter() - started
        outcome = OptimizeOutcome(
            result=result,
            problem=problem,
            files=tuple(out / f for f in files),
            gate_failed=request.max_cond is not None and not result.cond <= request.max_cond,
            run=OptimizeRun(frame, request.cycles, output_period, approach, dry_run, total),
            request=request,
            inputs=files_read,
            search=optimisers.search_summary(request.search, problem),
            peak_torque=peak,
            warnings=run_warnings(problem, result, peak),
        )
        (stage / "report.json").write_text(report_json(outcome.document()))
    return outcome


def convergence_curve(result: ExcitationResult) -> ConvergenceCurve:
    """A run's convergence.png curve: best criterion against evaluations, under its label."""
    label = optimisers.get_optimizer(result.optimizer).label
    return ConvergenceCurve(label, result.history_evaluations, result.history)


def _plot_jobs(result: ExcitationResult, limits: JointLimits, stage: Path) -> list[PlotJob]:
    """trajectory.png and convergence.png of a run, drawn into ``stage``."""
    curve = convergence_curve(result)
    return [
        PlotJob("plot_trajectory", (result.coefficients, limits, stage / "trajectory.png")),
        PlotJob("plot_convergence", ([curve], result.criterion, stage / "convergence.png")),
    ]


def _write_moves(
    stage: Path,
    inputs: _Inputs,
    coeffs: FourierCoefficients,
    from_pose: NDArray[np.float64],
    request: OptimizeRequest,
) -> Approach:
    """approach.csv and retreat.csv: rest-to-rest moves between ``from_pose`` and the start."""
    limits, output_period = inputs.limits, inputs.output_period
    start_pose = coeffs.position()(0.0)
    margin = request.settings.margin
    approach = rest_to_rest(from_pose, start_pose, limits, output_period, margin)
    retreat = rest_to_rest(start_pose, from_pose, limits, output_period, margin)
    check_rows(
        f"--from-pose: the {approach.duration:g} s move at --output-period {output_period:g} s",
        steps(approach.duration, output_period),
        "approach.csv",
        MAX_OUTPUT_ROWS,
    )
    for name, move in (("approach.csv", approach), ("retreat.csv", retreat)):
        with (stage / name).open("w") as f:  # in blocks of rows: a long move is never whole
            write_move_csv(f, move, inputs.robot.joint_names, output_period)
    return Approach(approach.duration, tuple(map(float, from_pose)))


def _write_dry_run(
    stage: Path, inputs: _Inputs, coeffs: FourierCoefficients, scale: float
) -> DryRun:
    """dry_run.csv and its margins: the trajectory slowed down by ``scale``."""
    limits, output_period = inputs.limits, inputs.output_period
    slow = slowed(coeffs, scale, output_period)
    slow_margins = margins(slow, limits)
    with (stage / "dry_run.csv").open("w") as f:
        write_trajectory_csv(f, slow, inputs.robot.joint_names, output_period, 1)
    (stage / "dry_run_margins.csv").write_text(margins_csv(slow_margins, limits))
    return DryRun(scale, slow.period, slow_margins.feasible)


def check_optimize_sizes(
    settings: ExcitationSettings,
    population: int,
    cycles: int,
    dry_run_scale: float | None,
    output_period: float,
    joints: tuple[int, int],
    budget: tuple[int, str] | None = None,
) -> None:
    """Every size ``excit optimize`` allocates or writes, and its work, against its limit.

    Args:
        output_period: row spacing of trajectory.csv [s].
        joints: (moving, all) joint counts: H_b has rows for the moving ones, the files
            columns for all.
        budget: the search's evaluations and the options that set them, or None.

    Raises:
        SettingsError: a size is above its limit.
    """
    period, (n_moving, n_joints) = settings.period, joints
    samples = steps(period, settings.sample_period)
    check_rows(
        f"--sample-period {settings.sample_period:g} s over a period of {period:g} s",
        samples * n_moving,
        f"H_b ({count(samples)} samples x {n_moving} moving joints)",
        MAX_HB_ROWS,
    )
    check_population(population)
    if budget is not None:
        check_evaluations(budget[0], samples * n_moving, budget[1])
    columns = 1 + 3 * n_joints
    rows = steps(period, output_period) * cycles
    size = table_bytes(rows, columns)
    check_rows(
        f"--output-period {output_period:g} s over {cycles} cycle{'s' if cycles != 1 else ''} "
        f"of {period:g} s",
        rows,
        "trajectory.csv",
        MAX_OUTPUT_ROWS,
        size,
    )
    if dry_run_scale is not None and math.isfinite(dry_run_scale):
        slow = steps(period, output_period) * dry_run_scale
        slow_size = table_bytes(slow, columns)
        check_rows(
            f"--dry-run-scale {dry_run_scale:g}", slow, "dry_run.csv", MAX_OUTPUT_ROWS, slow_size
        )
        check_total_bytes(size + slow_size, "trajectory.csv and dry_run.csv")
