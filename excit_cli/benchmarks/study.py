"""Identification study (issue 14): many seeds x four robots, simulated, identified by lmi.

Per robot one excitation trajectory (``excit optimize``, the paper's single-step run, seed 0)
is logged by ``excit simulate`` (125 Hz, optimize's own sample rate; 5 periods, torque noise
1 %, position noise 1e-4 rad, seed s) and identified by ``excit identify --estimator lmi``;
a second trajectory (optimize seed 1, simulate seed 10_000 + s) validates it. Recorded per
run: whether lmi failed, the validation eps_r and the validation log's noise floor
||noise|| / ||tau||. Each robot is also run once without noise. For co605 the first
``--wls-seeds`` seeds are also identified by wls and both base-parameter errors
||b - b_true|| / ||b_true|| recorded.

    nice -n 10 python -m excit_cli.benchmarks.study --seeds 50 --out study-out
    python -m excit_cli.benchmarks.study --seeds 50 --scheduler tcp://HOST:8786

Each (robot, seed, noise) run is one task of ``excit_cli.executors``: ``--processes N`` runs N
at a time here, ``--scheduler ADDRESS`` sends them to a dask.distributed cluster; a run takes
only its settings and the two trajectories' coefficients (text) and works in its own temporary
folder, so the rows are the same wherever it ran. Writes ``study-out/runs.jsonl`` (one line per
run, in run order, as soon as every run before it is done) and ``study-out/study.md`` (the
tables). Not part of the test suite: it takes tens of minutes.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from excit_cli.blas import one_blas_thread
from excit_cli.commands.identify import IdentifyRequest, run_identify
from excit_cli.commands.optimize import OptimizeRequest, run_optimize
from excit_cli.commands.reading import RunSetup
from excit_cli.commands.simulate import SimulationSettings, simulate_log
from excit_cli.dynamics.regressor import standard_parameters
from excit_cli.errors import ExcitError
from excit_cli.excitation.search import search_settings
from excit_cli.executors import executor_for, run_in_order, to_stderr
from excit_cli.files.outputs import finite_or_none, read_coefficients
from excit_cli.files.resources import _package_share, data_dir
from excit_cli.inputs import resolve_drives, resolve_robot

Z1_LIMITS = """schema: excit.limits/1
units: rad
joints:
  joint1: {position: [-2.5, 2.5], velocity: [-2, 2], acceleration: [-8, 8]}
  joint2: {position: [0.1, 2.9], velocity: [-2, 2], acceleration: [-8, 8]}
  joint3: {position: [-2.8, -0.1], velocity: [-2, 2], acceleration: [-8, 8]}
  joint4: {position: [-1.4, 1.4], velocity: [-2, 2], acceleration: [-8, 8]}
  joint5: {position: [-1.3, 1.3], velocity: [-2, 2], acceleration: [-8, 8]}
  joint6: {position: [-2.7, 2.7], velocity: [-2, 2], acceleration: [-8, 8]}
  jointGripper: {fixed: 0}
"""
RATE, PERIODS, TORQUE_NOISE, POSITION_NOISE = 125.0, 5, 0.01, 1e-4


def _robots(folder: Path) -> dict[str, tuple[str | None, Path | None, Path]]:
    """name -> (--robot, --urdf, limits file)."""
    share = _package_share("example-robot-data")
    assert share is not None, "the study needs example-robot-data"
    root = data_dir("configs")
    z1_limits = folder / "z1.yaml"
    z1_limits.write_text(Z1_LIMITS)
    robots = share / "robots"
    return {
        "co605": ("co605", None, root / "co605_body.yaml"),
        "ur10": (
            None,
            robots / "ur_description" / "urdf" / "ur10_robot.urdf",
            root / "ur5_body.yaml",
        ),
        "panda": ("panda", None, root / "panda_body.yaml"),
        "z1": (None, robots / "z1_description" / "urdf" / "z1.urdf", z1_limits),
    }


def _optimize(robot: str | None, urdf: Path | None, limits: Path, out: Path, seed: int) -> Path:
    """A short single-step run (TLBO, N_pop 2, N_iter 1) through the library: its coefficients."""
    request = OptimizeRequest(
        robot=robot,
        urdf=urdf,
        limits=limits,
        out=out,
        seed=seed,
        search=search_settings("tlbo", population=2, iterations=1, evaluations=None),
        plots=False,
    )
    run_optimize(request)
    return out / "coefficients.yaml"


def _simulate(
    spec: tuple[str | None, Path | None, Path],
    coefficients: Path,
    out: Path,
    seed: int,
    noisy: bool,
) -> float:
    """Write the log; its noise floor ||noise|| / ||tau||."""
    robot, shipped = resolve_robot(spec[0], spec[1])
    drives, _ = resolve_drives(robot, None, shipped)
    coeffs = read_coefficients(coefficients, robot.joint_names)
    settings = SimulationSettings(
        RATE, PERIODS, POSITION_NOISE if noisy else 0.0, TORQUE_NOISE if noisy else 0.0, seed
    )
    log = simulate_log(robot, coeffs, drives, settings, out)
    return float(np.linalg.norm(log.tau - log.tau_true) / np.linalg.norm(log.tau))


def _base_error(outcome: Any, spec: tuple[str | None, Path | None, Path]) -> float:
    robot, shipped = resolve_robot(spec[0], spec[1])
    drives, _ = resolve_drives(robot, None, shipped)
    body = outcome.body
    true = body.base.regroup @ standard_parameters(robot, body.drives, drives.as_standard())
    return float(np.linalg.norm(body.fit.values - true) / np.linalg.norm(true))


def _run(
    name: str,
    spec: tuple[str | None, Path | None, Path],
    plan: tuple[Path, Path],
    seed: int,
    noisy: bool,
    tmp: Path,
    wls: bool,
) -> dict[str, Any]:
    ident, valid = tmp / f"{name}_id.csv", tmp / f"{name}_val.csv"
    _simulate(spec, plan[0], ident, seed, noisy)
    floor = _simulate(spec, plan[1], valid, 10_000 + seed, noisy)
    row: dict[str, Any] = {"robot": name, "seed": seed, "noisy": noisy, "noise_floor": floor}
    for estimator in ("lmi", "wls") if wls else ("lmi",):
        request = IdentifyRequest(
            logs=(ident,),
            setup=RunSetup(robot=spec[0], urdf=spec[1], coefficients=plan[0]),
            validate=valid,
            estimator=estimator,
            out=tmp / f"{name}_{estimator}",
        )
        try:
            outcome = run_identify(request)
        except ExcitError as exc:
            row[f"{estimator}_error"] = str(exc)
            continue
        scores, fit = outcome.scores, outcome.fit
        assert scores.validation is not None  # validated
        row[f"{estimator}_eps_r_validation"] = finite_or_none(scores.validation.eps_r)
        row[f"{estimator}_eps_r"] = finite_or_none(scores.every_sample.eps_r)
        row[f"{estimator}_status"] = fit.solver_status
        row[f"{estimator}_attempts"] = len(fit.attempts)
        row[f"{estimator}_base_error"] = _base_error(outcome, spec)
        row[f"{estimator}_cond"] = finite_or_none(fit.cond)
    return row


def _table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| robot | runs | lmi failures | noisy: val eps_r / floor, median | max | "
        "noise-free val eps_r [%] |",
        "|---|---|---|---|---|---|",
    ]
    for name in dict.fromkeys(r["robot"] for r in rows):
        mine = [r for r in rows if r["robot"] == name]
        fails = sum("lmi_error" in r for r in mine)
        ratios = [
            r["lmi_eps_r_validation"] / r["noise_floor"]
            for r in mine
            if r["noisy"] and "lmi_error" not in r
        ]
        clean = [
            100 * r["lmi_eps_r_validation"] for r in mine if not r["noisy"] and "lmi_error" not in r
        ]
        lines.append(
            f"| {name} | {len(mine)} | {fails} | "
            f"{statistics.median(ratios):.3f} | {max(ratios):.3f} | "
            + ", ".join(f"{c:.2g}" for c in clean)
            + " |"
        )
    both = [r for r in rows if "wls_base_error" in r and "lmi_base_error" in r]
    if both:
        ratio = [r["lmi_base_error"] / r["wls_base_error"] for r in both]
        lines += [
            "",
            f"co605 base-parameter error, {len(both)} seeds: lmi / wls median "
            f"{statistics.median(ratio):.3f}, max {max(ratio):.3f}; lmi median "
            f"{100 * statistics.median(r['lmi_base_error'] for r in both):.3f} %, wls median "
            f"{100 * statistics.median(r['wls_base_error'] for r in both):.3f} %",
        ]
    return "\n".join(lines) + "\n"


def study_run(
    name: str, seed: int, noisy: bool, wls: bool, plans: tuple[str, str]
) -> dict[str, Any]:
    """One (robot, seed, noise) run in a folder of its own: a task for any executor.

    Args:
        plans: the identification and the validation trajectory (coefficients.yaml text).
    """
    with tempfile.TemporaryDirectory() as work, one_blas_thread(with_scipy=True):
        tmp = Path(work)
        spec = _robots(tmp)[name]
        paths = (tmp / "plan_id.yaml", tmp / "plan_val.yaml")
        for path, text in zip(paths, plans, strict=True):
            path.write_text(text)
        return _run(name, spec, paths, seed, noisy, tmp, wls)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--wls-seeds", type=int, default=10)
    parser.add_argument("--robots", default="co605,ur10,panda,z1")
    parser.add_argument("--out", type=Path, default=Path("study-out"))
    parser.add_argument("--processes", type=int, default=1, help="runs at a time here")
    parser.add_argument("--scheduler", help="a dask.distributed scheduler's address")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    names = args.robots.split(",")
    with tempfile.TemporaryDirectory() as work:
        tmp = Path(work)
        specs = _robots(tmp)
        plans = {
            name: tuple(
                _optimize(*specs[name], tmp / f"{name}_opt{s}", s).read_text() for s in (0, 1)
            )
            for name in names
        }
    # seeds outermost: a study cut short has every robot at the same number of seeds
    runs = [(0, False)] + [(s, True) for s in range(args.seeds)]
    tasks = [
        (name, seed, noisy, name == "co605" and noisy and seed < args.wls_seeds, plans[name])
        for seed, noisy in runs
        for name in names
    ]
    with (args.out / "runs.jsonl").open("w") as lines:

        def take(_: int, row: dict[str, Any]) -> None:
            lines.write(json.dumps(row) + "\n")
            lines.flush()

        with executor_for(args.processes, args.scheduler) as executor:
            rows = run_in_order(study_run, tasks, take, executor, to_stderr)
    (args.out / "study.md").write_text(_table(rows))
    print(_table(rows))


if __name__ == "__main__":
    main()
