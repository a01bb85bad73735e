"""report.json of ``excit optimize``: the run's inputs, settings, result and its margins.

Keys and units are documented in docs/files.md ("Files and units").
"""

from __future__ import annotations

from dataclasses import asdict
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from excit_cli.domain.limits import JointLimits
from excit_cli.dynamics.payload import PayloadPlan
from excit_cli.dynamics.robot import Robot
from excit_cli.dynamics.torques import inverse_dynamics
from excit_cli.excitation import search as optimisers
from excit_cli.excitation.criteria import column_alone
from excit_cli.excitation.problem import ExcitationProblem, ExcitationResult
from excit_cli.files.outputs import REPORT_SCHEMA, finite_or_none
from excit_cli.trajectory.fourier import FourierCoefficients
from excit_cli.version import __version__

if TYPE_CHECKING:
    from excit_cli.commands.optimize import OptimizeRequest


def build_report(
    request: OptimizeRequest,
    run: tuple[Robot, JointLimits, float],
    problem: ExcitationProblem,
    result: ExcitationResult,
) -> dict[str, Any]:
    """The run report (keys documented in docs/files.md).

    Args:
        run: the robot, its limits and the output period [s] of the trajectory files.
    """
    robot, limits, output_period = run
    coeffs = result.coefficients
    jerk_hi, jerk_lo = coeffs.signals(3)[3].extrema()
    names = robot.joint_names
    peak_torque = _peak_torque(robot, coeffs, problem.times)
    over = [n for n, v in peak_torque.items() if v["ratio"] is not None and v["ratio"] > 1.0]
    return {
        "schema": REPORT_SCHEMA,
        "excit_version": __version__,
        "units": "SI (rad, m, s, N m); start_pose in rad or m, max_jerk in rad/s^3 or m/s^3",
        "inputs": {
            "urdf": {
                "path": str(robot.path),
                "sha256": robot.sha256(),
                "warnings": list(robot.warnings),
            },
            "limits": {"path": str(limits.path), "sha256": limits.sha256()},
        },
        "seed": result.seed,
        "settings": _report_settings(request, output_period),
        "optimizer": optimisers.report_entry(request.search, problem),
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
        "cond_warnings": _cond_warnings(problem, result),
        "history": [finite_or_none(v) for v in result.history],
        "history_evaluations": [int(n) for n in result.history_evaluations],
    }


def _cond_warnings(problem: ExcitationProblem, result: ExcitationResult) -> list[str]:
    """A note naming the base parameter that alone makes cond(H_b) large, if one does."""
    alone = column_alone(problem.observation_matrix(result.coefficients))
    if alone is None:
        return []
    j, cond, without = alone
    return [
        f"base parameter '{problem.base.names[j]}' alone makes cond(H_b) {cond:.3g} "
        f"({without:.3g} without it): its column is nearly a combination of the others, as "
        "when a URDF angle or offset is rounded off an exact value or a joint barely moves; "
        "re-optimising cannot fix that: check the URDF and the limits"
    ]


def _peak_torque(
    robot: Robot, coeffs: FourierCoefficients, times: NDArray[np.float64]
) -> dict[str, dict[str, Any]]:
    """Per joint: the nominal peak |torque| at the sample times [N m or N] and its URDF limit."""
    q, qd, qdd = coeffs.evaluate(times)
    tau = inverse_dynamics(robot, q.T, qd.T, qdd.T)
    peak = np.abs(tau).max(axis=0)
    return {
        name: {
            "peak": float(peak[k]),
            "limit": finite_or_none(robot.effort_limit[k]),
            "ratio": finite_or_none(peak[k] / robot.effort_limit[k]),
            "unit": "N" if robot.kinds[k] == "prismatic" else "N m",
        }
        for k, name in enumerate(robot.joint_names)
    }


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
