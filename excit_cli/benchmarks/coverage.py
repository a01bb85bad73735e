"""Coverage study (issue 24): does the std excit states cover the error it makes?

Many simulated field logs with a known truth, each identified as a user would; per parameter,
the bias (mean error), the std stated (median), the std of the error across runs, and the
coverage: the fraction of runs with |error| <= 3 stated std (target 95 %; an honest Gaussian
std gives 99.7 %). Scenarios (each run draws its own noise, jitter and payload from its seed):

- ``payload-ur5-load``: UR5, a payload trajectory with the base joints held (Table XIII style),
  loaded and unloaded runs on their own clocks, 125 Hz, jittered stamps (2 ms), positions
  quantised (1e-4 rad), 1 % torque noise, Coulomb and viscous friction, 20 % load-dependent
  friction under the payload (``excit simulate --load-friction 0.2``); a payload of 0.5-3 kg,
  COM within 6 cm; ``excit identify --model payload --unloaded-log`` at its defaults.
- ``payload-ur5-model-error``: the same logs fitted with ``--no-friction-load``: the fit's
  model lacks the load-dependent friction the logs have (a model error it must own up to).
- ``payload-ur5``: the same without load-dependent friction (the fit's model holds).
- ``calibrate-ur5-load``: the first scenario's logs with drive gains 0.7-1.3 (torque columns
  tau / k), calibrated by ``excit calibrate`` from nominal gains 10 % off: the gains it calls
  determined (the others it leaves at nominal, and says so; counted apart).
- ``body-co605``: co605's body trajectory (Table I) logged at 125 Hz with the defects above
  (no payload), from a robot whose links are 0.8-1.2x the URDF's (mass and inertia; the drives'
  friction 0.7-1.3x the drives file's), identified by ``excit identify`` (lmi, the shipped URDF
  and drives as prior): the base parameters.
- ``body-scara4-load``: scara4's body trajectory at 125 Hz (1 % torque noise, 1e-4 rad position
  noise) from the shipped model, whose revolute joints' Coulomb friction also grows by
  c_j |tau_rigid,j| sign(qd_j), c_j 0.05-0.15 (a harmonic drive's): identified at the defaults,
  whose body fit has no load-friction term (a model error; ``--friction-load`` would fit it).

    nice -n 10 python -m excit_cli.benchmarks.coverage --seeds 60 --out coverage-out
    python -m excit_cli.benchmarks.coverage --seeds 60 --scheduler tcp://HOST:8786

Each (scenario, seed) run is one task of ``excit_cli.executors`` (``--processes N`` here, or
``--scheduler ADDRESS`` for a dask.distributed cluster): a process makes the study's
trajectories once (a forked worker inherits them; a cluster's worker makes the same, seeded)
and writes its logs in a folder of its own. Writes ``coverage-out/runs.jsonl`` (one line per
run, in run order) and ``coverage-out/coverage.md`` (the tables). Not part of the test suite:
it takes tens of minutes (``make bench-coverage``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import statistics
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from excit_cli.blas import one_blas_thread
from excit_cli.commands.calibrate import CalibrateRequest, run_calibrate
from excit_cli.commands.identify import IdentifyOutcome, IdentifyRequest, run_identify
from excit_cli.commands.optimize import OptimizeRequest, run_optimize
from excit_cli.commands.reading import ReadingOptions, RunSetup
from excit_cli.commands.simulate import (
    SimulateRequest,
    SimulationSettings,
    robot_torques,
    run_simulate,
    simulate,
    write_log_csv,
)
from excit_cli.commands.simulate_field import FieldSettings
from excit_cli.dynamics.drives import DriveValues, load_drives
from excit_cli.dynamics.regressor import standard_parameters
from excit_cli.dynamics.robot import Robot
from excit_cli.excitation.problem import ExcitationSettings
from excit_cli.excitation.search import search_settings
from excit_cli.executors import executor_for, run_in_order, to_stderr
from excit_cli.files.outputs import read_coefficients
from excit_cli.files.resources import data_dir
from excit_cli.inputs import resolve_robot

RATE, PERIODS, TORQUE_NOISE = 125.0, 4, 0.01
JITTER, QUANTUM, LOAD_FRICTION = 0.002, 1e-4, 0.2
UR5_PAYLOAD_LIMITS = """schema: excit.limits/1
units: deg
joints:
  shoulder_pan_joint: {fixed: 0}
  shoulder_lift_joint: {fixed: -90}
  elbow_joint: {position: [70, 110], velocity: [-120, 120], acceleration: [-400, 400]}
  wrist_1_joint: {position: [-170, 170], velocity: [-150, 150], acceleration: [-600, 600]}
  wrist_2_joint: {position: [-170, 170], velocity: [-150, 150], acceleration: [-600, 600]}
  wrist_3_joint: {position: [-170, 170], velocity: [-150, 150], acceleration: [-600, 600]}
"""
UR5_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
# Friction of a 5 kg-payload cobot's harmonic drives, shoulder to wrist [N m s/rad, N m].
UR5_VISCOUS = (3.0, 3.0, 2.0, 0.6, 0.6, 0.6)
UR5_COULOMB = (6.0, 6.0, 4.0, 1.2, 1.2, 1.2)
SUMMARY = ("mass", "com_x", "com_y", "com_z")
Row = dict[str, Any]


def _drives_yaml(names: tuple[str, ...], viscous: Any, coulomb: Any, armature: Any) -> str:
    joints = {
        n: {"armature": float(a), "viscous": float(v), "coulomb": float(c)}
        for n, v, c, a in zip(names, viscous, coulomb, armature, strict=True)
    }
    return yaml.safe_dump({"schema": "excit.drives/1", "units": "SI", "joints": joints})


def _optimize(robot: str, limits: Path, out: Path, model: str = "body", seed: int = 0) -> Path:
    """A short run (TLBO, N_pop 4, N_iter 2) through the library: its coefficients."""
    request = OptimizeRequest(
        robot=robot,
        limits=limits,
        out=out,
        seed=seed,
        settings=ExcitationSettings(model=model),
        search=search_settings("tlbo", population=4, iterations=2, evaluations=None),
        plots=False,
    )
    run_optimize(request)
    return out / "coefficients.yaml"


def _payload(rng: np.random.Generator) -> tuple[float, np.ndarray, np.ndarray]:
    """A payload: mass [kg], COM [m], inertia about the COM (ixx, ixy, ixz, iyy, iyz, izz)."""
    mass = float(rng.uniform(0.5, 3.0))
    com = np.array([rng.uniform(-0.06, 0.06), rng.uniform(-0.06, 0.06), rng.uniform(0.02, 0.1)])
    side = rng.uniform(0.05, 0.15, 3)  # a box's sides [m]
    diag = mass / 12 * (side[[1, 0, 0]] ** 2 + side[[2, 2, 1]] ** 2)
    return mass, com, np.array([diag[0], 0.0, 0.0, diag[1], 0.0, diag[2]])


def _text(values: Any) -> str:
    return ",".join(f"{float(v):.17g}" for v in values)


class Scenarios:
    """The study's trajectories and files, made once in ``work``."""

    def __init__(self, work: Path) -> None:
        self.work = work
        self._pairs: dict[tuple[int, int, float, str | None], tuple[Path, Path, Any]] = {}
        limits = work / "ur5_payload.yaml"
        limits.write_text(UR5_PAYLOAD_LIMITS)
        self.ur5_coefficients = _optimize("ur5", limits, work / "ur5_opt", model="payload")
        self.ur5_drives = work / "ur5.drives.yaml"
        self.ur5_drives.write_text(
            _drives_yaml(UR5_JOINTS, UR5_VISCOUS, UR5_COULOMB, np.zeros(len(UR5_JOINTS)))
        )
        configs = data_dir("configs")
        self.scara4_coefficients = _optimize(
            "scara4", configs / "scara4_body.yaml", work / "scara4_opt"
        )
        self.co605_coefficients = _optimize(
            "co605", configs / "co605_body.yaml", work / "co605_opt"
        )

    def _mine(self) -> Path:
        """This process's folder for its logs (workers forked from one share ``work``)."""
        return self.work / f"process_{os.getpid()}"

    def _simulate(self, out: Path, seed: int, **kwargs: Any) -> Path:
        field = FieldSettings(
            jitter=JITTER,
            position_quantum=QUANTUM,
            gains=kwargs.pop("gains", None),
            load_friction=kwargs.pop("load_friction", 0.0),
            delay=kwargs.pop("delay", 1.0),
        )
        settings = SimulationSettings(RATE, PERIODS, 0.0, TORQUE_NOISE, seed)
        run_simulate(SimulateRequest(out=out, settings=settings, field_log=field, **kwargs))
        return out

    def _pair(self, seed: int, load: float, gains: str | None = None) -> tuple[Path, Path, Any]:
        key = (os.getpid(), seed, load, gains)  # a forked worker inherits the dict
        if key not in self._pairs:  # two scenarios fit the same logs
            self._pairs = {key: self._simulate_pair(seed, load, gains)}
        return self._pairs[key]

    def _simulate_pair(self, seed: int, load: float, gains: str | None) -> tuple[Path, Path, Any]:
        rng = np.random.default_rng(seed)
        mass, com, inertia = _payload(rng)
        common = {"coefficients": self.ur5_coefficients, "robot": "ur5"}
        common["drives"] = self.ur5_drives
        d = self._mine() / f"ur5_{seed}_{load:g}_{gains is not None}"
        loaded = self._simulate(
            d / "loaded.csv",
            2 * seed,
            payload_mass=mass,
            payload_com=_text(com),
            payload_inertia=_text(inertia),
            load_friction=load,
            gains=gains,
            delay=float(rng.uniform(0.5, 2.0)),
            **common,
        )
        unloaded = self._simulate(
            d / "unloaded.csv",
            2 * seed + 1,
            gains=gains,
            delay=float(rng.uniform(0.5, 2.0)),
            **common,
        )
        return loaded, unloaded, (mass, com)

    def _paired(self, loaded: Path, unloaded: Path, out: str, **options: Any) -> IdentifyRequest:
        """The UR5 pair's request, as a user gives it (``options``: the scenario's own)."""
        return IdentifyRequest(
            (loaded,),
            RunSetup(robot="ur5", coefficients=self.ur5_coefficients, plots=False, **options),
            model="payload",
            unloaded_logs=(unloaded,),
            drives=self.ur5_drives,
            out=loaded.parent / out,
        )

    def payload(self, seed: int, load: float, friction_load: bool | None = None) -> list[Row]:
        loaded, unloaded, (mass, com) = self._pair(seed, load)
        request = self._paired(loaded, unloaded, f"id_{friction_load}", friction_load=friction_load)
        outcome = run_identify(request)
        payload, warned = outcome.payload, _warned(outcome.warnings)
        assert payload is not None  # a payload identification
        summary, textbook_std = payload.summary_std(), payload.textbook_std()
        assert textbook_std is not None  # the fit states its uncertainty
        truth = (mass, *com)
        values = (payload.mass, *payload.com)
        std = (*summary["mass"], *summary["com"])
        textbook = (*textbook_std["mass"], *textbook_std["com"])
        return [
            {"parameter": n, "error": v - t, "std": s, "textbook": b, "truth": t, "warned": warned}
            for n, v, s, b, t in zip(SUMMARY, values, std, textbook, truth, strict=True)
        ]

    def calibrate(self, seed: int) -> list[Row]:
        rng = np.random.default_rng(10_000 + seed)
        gains = rng.uniform(0.7, 1.3, len(UR5_JOINTS))
        nominal = gains * rng.choice([0.9, 1.1], len(UR5_JOINTS))
        loaded, unloaded, (mass, com) = self._pair(seed, LOAD_FRICTION, _text(gains))
        request = CalibrateRequest(
            loaded,
            unloaded,
            mass,
            _text(com),
            reading=ReadingOptions(torque_scale=_text(nominal)),
            setup=RunSetup(robot="ur5", coefficients=self.ur5_coefficients, plots=False),
            out=loaded.parent / "cal",
        )
        outcome = run_calibrate(request)
        cal = outcome.calibration
        rows = []
        for j, name in enumerate(UR5_JOINTS):
            if not np.isfinite(cal.factor[j]):
                continue
            # the fitted gain is nominal x factor; its std is nominal x factor_std
            fitted, std = nominal[j] * cal.factor[j], nominal[j] * cal.factor_std[j]
            rows.append(
                {
                    "parameter": f"k_{name}",
                    "error": fitted - gains[j],
                    "std": std,
                    "textbook": None,
                    "truth": gains[j],
                    "determined": bool(cal.determined[j]),
                }
            )
        return rows

    def body_load(self, seed: int) -> list[Row]:
        rng = np.random.default_rng(30_000 + seed)
        robot, _ = resolve_robot("scara4", None)
        drives = load_drives(data_dir("robots") / "scara4.drives.yaml", robot.joint_names)
        coeffs = read_coefficients(self.scara4_coefficients, robot.joint_names)
        sim = simulate(robot, coeffs, drives, SimulationSettings(RATE, PERIODS, 1e-4, 0.01, seed))
        load = np.where(robot.is_prismatic(), 0.0, rng.uniform(0.05, 0.15, robot.n_joints))
        zeros = DriveValues.zeros(robot.n_joints)
        q, qd, qdd = sim.q_true, sim.qd_true, sim.qdd_true
        rigid = robot_torques(robot, q, qd, qdd, zeros) + drives.armature * qdd
        sim = dataclasses.replace(sim, tau=sim.tau + load * np.abs(rigid) * np.sign(qd))
        d = self._mine() / f"scara4_{seed}"
        d.mkdir(parents=True, exist_ok=True)
        with (d / "log.csv").open("w") as f:
            write_log_csv(f, sim, robot.joint_names)
        request = IdentifyRequest(
            (d / "log.csv",),
            RunSetup(robot="scara4", coefficients=self.scara4_coefficients, plots=False),
            out=d / "id",
        )
        return _base_rows(run_identify(request), robot, drives)

    def body(self, seed: int) -> list[Row]:
        rng = np.random.default_rng(20_000 + seed)
        robot, _ = resolve_robot("co605", None)
        d = self._mine() / f"co605_{seed}"
        d.mkdir(parents=True, exist_ok=True)
        urdf = d / "truth.urdf"
        scales = rng.uniform(0.8, 1.2, robot.n_joints)
        urdf.write_text(_scaled_urdf(data_dir("robots") / "co605.urdf", scales))
        shipped = load_drives(data_dir("robots") / "co605.drives.yaml", robot.joint_names)
        f = rng.uniform(0.7, 1.3, (2, robot.n_joints))
        drives = d / "truth.drives.yaml"
        drives.write_text(
            _drives_yaml(
                robot.joint_names, shipped.viscous * f[0], shipped.coulomb * f[1], shipped.armature
            )
        )
        log = self._simulate(
            d / "log.csv", seed, coefficients=self.co605_coefficients, urdf=urdf, drives=drives
        )
        request = IdentifyRequest(
            (log,),
            RunSetup(robot="co605", coefficients=self.co605_coefficients, plots=False),
            out=d / "id",
        )
        true_robot, _ = resolve_robot(None, urdf)
        true_drives = load_drives(drives, robot.joint_names)
        return _base_rows(run_identify(request), true_robot, true_drives)


def _warned(warnings: tuple[str, ...]) -> bool:
    """Whether the run warned of a systematic residual (a model error)."""
    return any("is systematic, not noise" in w for w in warnings)


def _base_rows(outcome: IdentifyOutcome, robot: Robot, drives: DriveValues) -> list[Row]:
    """One row per base parameter: the fit's error against the truth's base values (the
    truth's torque offsets are 0)."""
    body, warned = outcome.body, _warned(outcome.warnings)
    assert body is not None and body.fit.uncertainty is not None
    truth = body.base.regroup @ standard_parameters(robot, body.drives, drives.as_standard())
    n = len(truth)
    std = np.sqrt(np.diag(body.fit.covariance))[:n]
    textbook = np.sqrt(np.diag(body.fit.uncertainty.textbook))[:n]
    return [
        {
            "parameter": name,
            "error": float(body.fit.values[i] - truth[i]),
            "std": float(std[i]),
            "textbook": float(textbook[i]),
            "truth": float(truth[i]),
            "warned": warned,
        }
        for i, name in enumerate(body.base.names)
    ]


def _scaled_urdf(path: Path, scales: Any) -> str:
    """The URDF with each moving link's mass and inertia scaled (COM kept: still consistent)."""
    text = path.read_text()
    links = re.findall(r'<link name="([^"]+)"', text)
    out = text
    k = 0
    for name in links:
        block = re.search(rf'<link name="{re.escape(name)}">.*?</link>', out, re.S)
        if block is None or "<inertial>" not in block.group(0) or k >= len(scales):
            continue
        if name == links[0]:
            continue  # the base: no joint moves it
        s = float(scales[k])
        k += 1

        def scale(m: re.Match[str], s: float = s) -> str:
            return f'{m.group(1)}="{float(m.group(2)) * s:.12g}"'

        new = re.sub(r'(value|ixx|ixy|ixz|iyy|iyz|izz)="([^"]+)"', scale, block.group(0))
        out = out.replace(block.group(0), new)
    return out


def _table(rows: list[Row], scenario: str) -> str:
    mine = [r for r in rows if r["scenario"] == scenario and "error" in r]
    undetermined = [r for r in mine if not r.get("determined", True)]
    mine = [r for r in mine if r.get("determined", True)]
    failed = [r for r in rows if r["scenario"] == scenario and "failed" in r]
    names = list(dict.fromkeys(r["parameter"] for r in mine))
    seeds = len({r["seed"] for r in mine})
    lines = [
        f"### {scenario}: {seeds} runs, {len(failed)} refused or failed",
        "",
        *(
            [
                f"{len(undetermined)} estimates not determined (std above the limit; kept at "
                "nominal, as calibrate says): not scored.",
                "",
            ]
            if undetermined
            else []
        ),
        "| parameter | truth (median) | bias | std stated (median) | std of error | "
        "coverage 3 std [%] | textbook coverage [%] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in names:
        group = [r for r in mine if r["parameter"] == name]
        err = np.array([r["error"] for r in group])
        std = np.array([r["std"] for r in group])
        cover = 100 * float(np.mean(np.abs(err) <= 3 * std))
        text = [r["textbook"] for r in group if r["textbook"] is not None]
        tb = (
            f"{100 * float(np.mean(np.abs(err[: len(text)]) <= 3 * np.array(text))):.0f}"
            if len(text) == len(group)
            else "-"
        )
        truth = statistics.median(r["truth"] for r in group)
        lines.append(
            f"| {name} | {truth:.4g} | {err.mean():+.3g} | {np.median(std):.3g} | "
            f"{err.std(ddof=1) if len(err) > 1 else float('nan'):.3g} | {cover:.0f} | {tb} |"
        )
    warned = {r["seed"]: r["warned"] for r in mine if "warned" in r}
    if warned:
        lines += ["", f"Model-error warning in {sum(warned.values())} of {len(warned)} runs."]
    every = np.array([abs(r["error"]) <= 3 * r["std"] for r in mine])
    if every.size:
        lines += ["", f"All parameters: {100 * every.mean():.1f} % within 3 stated std."]
    if "mass" in names:
        lines += ["", _payload_line(mine)]
    return "\n".join(lines) + "\n"


def _payload_line(rows: list[Row]) -> str:
    """How many runs have the mass within 0.5 % and 3 std, and the COM within 3 mm."""
    by_seed: dict[int, dict[str, Row]] = {}
    for r in rows:
        by_seed.setdefault(r["seed"], {})[r["parameter"]] = r
    runs = [g for g in by_seed.values() if all(k in g for k in SUMMARY)]
    mass = sum(abs(g["mass"]["error"]) <= 0.005 * g["mass"]["truth"] for g in runs)
    sigma = sum(abs(g["mass"]["error"]) <= 3 * g["mass"]["std"] for g in runs)
    com = [float(np.linalg.norm([g[k]["error"] for k in SUMMARY[1:]])) for g in runs]
    near = sum(c <= 3e-3 for c in com)
    return (
        f"Runs with the mass within 0.5 %: {mass} of {len(runs)}; within 3 stated std: {sigma}; "
        f"COM within 3 mm: {near} (median COM error {1000 * statistics.median(com):.2f} mm, "
        f"largest {1000 * max(com):.2f} mm)."
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=60)
    parser.add_argument(
        "--scenarios",
        default="payload-ur5-load,payload-ur5-model-error,payload-ur5,calibrate-ur5-load,body-co605,"
        "body-scara4-load",
    )
    parser.add_argument("--out", type=Path, default=Path("coverage-out"))
    parser.add_argument(
        "--tables-from", type=Path, help="a runs.jsonl of a study: only write its tables"
    )
    parser.add_argument("--processes", type=int, default=1, help="runs at a time here")
    parser.add_argument("--scheduler", help="a dask.distributed scheduler's address")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.tables_from is not None:
        found = [json.loads(line) for line in args.tables_from.read_text().splitlines()]
        _write_tables(found, list(dict.fromkeys(r["scenario"] for r in found)), args.out)
        return
    names = args.scenarios.split(",")
    # seeds outermost: a study cut short is balanced
    tasks = [(name, seed) for seed in range(args.seeds) for name in names]
    with tempfile.TemporaryDirectory() as work, (args.out / "runs.jsonl").open("w") as lines:
        _scenarios(Path(work))  # here first: forked workers inherit the trajectories

        def take(_: int, found: list[Row]) -> None:
            for row in found:
                lines.write(json.dumps(row) + "\n")
            lines.flush()

        with executor_for(args.processes, args.scheduler) as executor:
            done = run_in_order(coverage_run, tasks, take, executor, to_stderr)
    _write_tables([row for found in done for row in found], names, args.out)


# This process's trajectories: made once (by the first run on a cluster's worker, in a
# temporary folder it keeps while it lives).
_SCENARIOS: list[Scenarios] = []
_KEPT: list[tempfile.TemporaryDirectory[str]] = []


def _scenarios(work: Path | None = None) -> Scenarios:
    if not _SCENARIOS:
        if work is None:
            _KEPT.append(tempfile.TemporaryDirectory(prefix="excit-coverage-"))
            work = Path(_KEPT[0].name)
        _SCENARIOS.append(Scenarios(work))
    return _SCENARIOS[0]


def coverage_run(name: str, seed: int) -> list[Row]:
    """One (scenario, seed) run's rows: a task for any executor (a refusal is a row too)."""
    scenarios = _scenarios()
    runs: dict[str, Callable[[int], list[Row]]] = {
        "payload-ur5-load": lambda s: scenarios.payload(s, LOAD_FRICTION),
        "payload-ur5-model-error": lambda s: scenarios.payload(s, LOAD_FRICTION, False),
        "payload-ur5": lambda s: scenarios.payload(s, 0.0),
        "calibrate-ur5-load": scenarios.calibrate,
        "body-co605": scenarios.body,
        "body-scara4-load": scenarios.body_load,
    }
    try:
        with one_blas_thread(with_scipy=True):  # the same bits in any process
            return [{"scenario": name, "seed": seed, **r} for r in runs[name](seed)]
    except Exception as exc:  # a refusal is a result of the study, not its end
        return [{"scenario": name, "seed": seed, "failed": f"{type(exc).__name__}: {exc}"}]


def _write_tables(rows: list[Row], names: list[str], out: Path) -> None:
    text = "\n".join(_table(rows, name) for name in names)
    (out / "coverage.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
