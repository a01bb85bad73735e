"""``excit optimize`` as a library call: inputs in, a result and its files out."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from excit_cli import __version__
from excit_cli.dynamics.payload import PayloadPlan
from excit_cli.dynamics.robot import Robot, load_robot
from excit_cli.dynamics.torques import inverse_dynamics
from excit_cli.errors import ExcitError, SettingsError
from excit_cli.excitation.problem import (
    ExcitationProblem,
    ExcitationResult,
    ExcitationSettings,
    build_problem,
    solve,
)
from excit_cli.excitation.tlbo import TLBOSettings
from excit_cli.files.budgets import MAX_OUTPUT_ROWS, check_optimize_sizes, check_rows, steps
from excit_cli.files.limits import JointLimits, load_limits, parse_hold
from excit_cli.files.outputs import (
    REPORT_SCHEMA,
    atomic_outputs,
    claim_output_dir,
    coefficients_yaml,
    finite_or_none,
    margins_csv,
    motion_csv,
    report_json,
    write_trajectory_csv,
)
from excit_cli.files.resources import DEFAULT_ROBOT, data_dir, find_robot
from excit_cli.options import check_seed
from excit_cli.trajectory.constraints import margins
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
        limits: a limits YAML; defaults to the robot's body config.
        out: output directory.
        seed: seed of the run's random choices, 0..2^32 - 1.
        settings, tlbo: trajectory/objective and optimiser settings.
        output_period: row spacing of trajectory.csv [s]; defaults to the sample period.
        cycles: periods written to trajectory.csv.
        max_cond: quality gate on cond(H_b), or None.
        time_budget: stop the search after this many seconds [s], or None.
        from_pose: the robot's current pose 'q1,q2,...' (limits file units): writes
            approach.csv and retreat.csv.
        dry_run_scale: also write the trajectory slowed down by this factor (>= 1).
        processes: processes evaluating candidates, or None for the default of
            :func:`excit_cli.excitation.problem.solve`; without a time budget the result is the
            same for any number.
    """

    robot: str | None = None
    urdf: Path | None = None
    limits: Path | None = None
    out: Path = Path("excit-out")
    seed: int = 0
    settings: ExcitationSettings = field(default_factory=ExcitationSettings)
    tlbo: TLBOSettings = field(default_factory=TLBOSettings)
    output_period: float | None = None
    cycles: int = 1
    max_cond: float | None = None
    time_budget: float | None = None
    from_pose: str | None = None
    dry_run_scale: float | None = None
    processes: int | None = None

    def __post_init__(self) -> None:
        check_seed(self.seed)


@dataclass(frozen=True)
class OptimizeOutcome:
    """What a run produced.

    Attributes:
        result: the optimised trajectory.
        problem: the problem it solved.
        report: the contents of report.json.
        files: paths written.
        gate_failed: a quality gate (``max_cond``) was missed (exit code 3).
    """

    result: ExcitationResult
    problem: ExcitationProblem
    report: dict[str, Any]
    files: tuple[Path, ...]
    gate_failed: bool


def resolve_robot(robot_name: str | None, urdf: Path | None) -> tuple[Robot, Path | None]:
    """The robot of ``--robot`` / ``--urdf``, and its shipped drives file if it has one."""
    if urdf is not None:
        return load_robot(urdf), None
    entry = find_robot(robot_name or DEFAULT_ROBOT)
    assert entry.urdf is not None  # find_robot guarantees it
    drives = data_dir("robots") / f"{entry.name}.drives.yaml"
    return load_robot(entry.urdf), drives if drives.is_file() else None


def resolve_inputs(
    robot_name: str | None,
    urdf: Path | None,
    limits: Path | None,
    model: str = "body",
    hold: str | None = None,
) -> tuple[Robot, JointLimits]:
    """Load the robot and its limits from ``--robot`` / ``--urdf`` / ``--limits``.

    Without ``--limits`` a shipped robot uses ``configs/NAME_body.yaml`` (or
    ``NAME_payload.yaml`` for the payload model).

    Raises:
        ExcitError: ``--urdf`` without ``--limits``, or a robot without such a config.
    """
    if urdf is not None:
        if limits is None:
            raise SettingsError(
                "--urdf needs --limits: a URDF has no acceleration limits, so excit cannot "
                "choose safe bounds for you (see configs/ for examples)"
            )
        robot = load_robot(urdf)
    else:
        entry = find_robot(robot_name or DEFAULT_ROBOT)
        assert entry.urdf is not None  # find_robot guarantees it
        robot = load_robot(entry.urdf)
        if limits is None:
            config = entry.body_config
            if model == "payload":
                config = data_dir("configs") / f"{entry.name}_payload.yaml"
                config = config if config.is_file() else None
            if config is None:
                raise ExcitError(f"robot '{entry.name}' ships no {model} config; pass --limits")
            limits = config
    return robot, load_limits(limits, robot, parse_hold(hold) if hold else None)


def run_optimize(
    request: OptimizeRequest,
    robot: Robot,
    limits: JointLimits,
    on_evaluation: Callable[[int, float], None] | None = None,
    started: float | None = None,
) -> OptimizeOutcome:
    """Optimise, check, and write every output file (all or nothing)."""
    started = time.perf_counter() if started is None else started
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
    if request.processes is not None and request.processes < 1:
        raise SettingsError(f"--processes must be at least 1, got {request.processes}")
    output_period = (
        settings.sample_period if request.output_period is None else request.output_period
    )
    whole_count(settings.period, output_period, "output period")
    check_optimize_sizes(
        settings,
        request.tlbo.population,
        request.cycles,
        request.dry_run_scale,
        output_period,
        (len(limits.moving), len(limits.joint_names)),
    )
    return _optimize_into(request, robot, limits, output_period, on_evaluation, started)


def _optimize_into(
    request: OptimizeRequest,
    robot: Robot,
    limits: JointLimits,
    output_period: float,
    on_evaluation: Callable[[int, float], None] | None,
    started: float,
) -> OptimizeOutcome:
    settings = request.settings
    problem = build_problem(robot, limits, settings)
    from_pose = parse_pose(request.from_pose, limits) if request.from_pose else None
    if from_pose is not None:  # a pose outside the limits fails here, before the search
        rest_to_rest(from_pose, from_pose, limits)
    if request.dry_run_scale is not None:
        slowed(problem.decode(np.zeros(problem.n_vars)), request.dry_run_scale, output_period)
    # The inputs passed: only now is the folder made, and held until the files are in.
    with claim_output_dir(request.out) as out:
        return _search_and_write(
            request, robot, limits, problem, from_pose, out, output_period, on_evaluation, started
        )


def _search_and_write(
    request: OptimizeRequest,
    robot: Robot,
    limits: JointLimits,
    problem: ExcitationProblem,
    from_pose: NDArray[np.float64] | None,
    out: Path,
    output_period: float,
    on_evaluation: Callable[[int, float], None] | None,
    started: float,
) -> OptimizeOutcome:
    settings = request.settings
    result = solve(
        problem,
        request.tlbo,
        request.seed,
        request.time_budget,
        on_evaluation,
        processes=request.processes,
    )
    if not result.feasible:  # Algorithm 1 guarantees feasibility: this is a bug, write nothing
        raise RuntimeError(
            "internal error: the optimised trajectory violates a bound: "
            + "; ".join(result.margins.violations())
        )
    gate_failed = request.max_cond is not None and not result.cond <= request.max_cond

    from excit_cli.files.plots import plot_convergence, plot_trajectory

    report = build_report(request, robot, limits, problem, result, output_period)
    coeffs = result.coefficients
    files = list(OUTPUT_FILES)
    with atomic_outputs(out, OUTPUT_FILES + OPTIONAL_FILES) as stage:
        with (stage / "trajectory.csv").open("w") as f:
            write_trajectory_csv(f, coeffs, robot.joint_names, output_period, request.cycles)
        (stage / "coefficients.yaml").write_text(coefficients_yaml(coeffs, limits))
        (stage / "margins.csv").write_text(margins_csv(result.margins, limits))
        if from_pose is not None:
            start_pose = coeffs.position()(0.0)
            margin = settings.margin
            approach = rest_to_rest(from_pose, start_pose, limits, output_period, margin)
            retreat = rest_to_rest(start_pose, from_pose, limits, output_period, margin)
            check_rows(
                f"--from-pose: the {approach.duration:g} s move at --output-period "
                f"{output_period:g} s",
                steps(approach.duration, output_period),
                "approach.csv",
                MAX_OUTPUT_ROWS,
            )
            for name, move in (("approach.csv", approach), ("retreat.csv", retreat)):
                (stage / name).write_text(
                    motion_csv(*move.samples(output_period), robot.joint_names)
                )
                files.append(name)
            report["approach"] = {"duration_s": approach.duration, "from_pose": list(from_pose)}
        if request.dry_run_scale is not None:
            slow = slowed(coeffs, request.dry_run_scale, output_period)
            slow_margins = margins(slow, limits)
            with (stage / "dry_run.csv").open("w") as f:
                write_trajectory_csv(f, slow, robot.joint_names, output_period, 1)
            (stage / "dry_run_margins.csv").write_text(margins_csv(slow_margins, limits))
            files += ["dry_run.csv", "dry_run_margins.csv"]
            report["dry_run"] = {
                "scale": request.dry_run_scale,
                "period_s": slow.period,
                "feasible": slow_margins.feasible,
            }
        plot_trajectory(coeffs, limits, stage / "trajectory.png")
        plot_convergence(result.history, result.criterion, stage / "convergence.png")
        report["total_time_s"] = time.perf_counter() - started
        (stage / "report.json").write_text(report_json(report))
    return OptimizeOutcome(result, problem, report, tuple(out / f for f in files), gate_failed)


def build_report(
    request: OptimizeRequest,
    robot: Robot,
    limits: JointLimits,
    problem: ExcitationProblem,
    result: ExcitationResult,
    output_period: float,
) -> dict[str, Any]:
    """The run report (keys documented in the README)."""
    coeffs = result.coefficients
    jerk = coeffs.signals(3)[3]
    jerk_hi, jerk_lo = jerk.extrema()
    q, qd, qdd = coeffs.evaluate(problem.times)
    tau = inverse_dynamics(robot, q.T, qd.T, qdd.T)
    peak = np.abs(tau).max(axis=0)
    names = robot.joint_names
    peak_torque: dict[str, dict[str, Any]] = {
        name: {
            "peak": float(peak[k]),
            "limit": finite_or_none(robot.effort_limit[k]),
            "ratio": finite_or_none(peak[k] / robot.effort_limit[k]),
            "unit": "N" if robot.kinds[k] == "prismatic" else "N m",
        }
        for k, name in enumerate(names)
    }
    over = [n for n, v in peak_torque.items() if v["ratio"] is not None and v["ratio"] > 1.0]
    settings = asdict(request.settings)
    settings.update(asdict(request.tlbo))
    settings.update(
        {
            "output_period": output_period,
            "cycles": request.cycles,
            "max_cond": request.max_cond,
            "time_budget": request.time_budget,
            "n_samples": request.settings.n_samples,
        }
    )
    return {
        "schema": REPORT_SCHEMA,
        "excit_version": __version__,
        "units": "SI (rad, m, s, N m); start_pose in rad or m, max_jerk in rad/s^3 or m/s^3",
        "inputs": {
            "urdf": {"path": str(robot.path), "sha256": robot.sha256()},
            "limits": {"path": str(limits.path), "sha256": limits.sha256()},
        },
        "seed": result.seed,
        "settings": settings,
        "cond": finite_or_none(result.cond),
        "criterion": {"name": result.criterion, "value": finite_or_none(result.value)},
        "model": request.settings.model,
        "payload_frame": (
            problem.plan.frame.name if isinstance(problem.plan, PayloadPlan) else None
        ),
        "n_base": problem.base.n_base,
        "base_parameters": list(problem.base.names),
        "evaluations": result.evaluations,
        "wall_time_s": result.wall_time_s,
        "processes": result.processes,
        "total_time_s": None,
        "feasible": result.feasible,
        "stopped_early": result.stopped_early,
        "start_pose": dict(zip(names, map(float, coeffs.position()(0.0)), strict=True)),
        "max_jerk": {n: float(max(jerk_hi[k], -jerk_lo[k])) for k, n in enumerate(names)},
        "peak_torque": peak_torque,
        "peak_torque_warnings": [
            f"{n}: nominal peak torque {peak_torque[n]['peak']:.4g} exceeds the URDF effort "
            f"limit {peak_torque[n]['limit']:.4g}"
            for n in over
        ],
        "limits_warnings": list(limits.warnings),
        "history": [finite_or_none(v) for v in result.history],
    }
