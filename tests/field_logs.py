"""Field logs built from simulation in the tests: a known truth shaped like a real robot's.

Each run is one pass of an excitation trajectory (several periods of it), with a rest lead-in
and tail of the robot standing still, on its own clock (an onset delay), sampled at 100 Hz at
jittered instants (the stamps are the instants, so the reader resamples), positions quantised,
a torque noise, a Coulomb friction grown under load, and the torques logged as tau / k (motor
currents of drives with gains k).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from excit_cli.commands.simulate import Payload, robot_torques
from excit_cli.dynamics.drives import DriveValues, load_drives
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.inputs import resolve_inputs
from tests.conftest import ROOT

DRIVES = ROOT / "robots" / "co605.drives.yaml"
GAINS = np.array([0.11, 0.095, 0.08, 0.05, 0.045, 0.03])  # true k [N m per logged unit]
NOMINAL = GAINS * np.array([1.1, 0.9, 1.1, 0.9, 1.1, 0.9])  # given to excit: 10 % off


@dataclass(frozen=True)
class FieldRun:
    """How one run is logged.

    Attributes:
        delay: rest before the motion starts, in the run's clock [s].
        clock: the run's clock at its first row [s].
        payload: the payload carried (None: unloaded).
        load_coulomb: Coulomb friction factor with the payload (1.2: + 20 % under load).
        seed: noise and jitter seed.
        trajectory_seed: which excitation trajectory (TLBO seed).
        offset: (6,) torque offsets of the run's sensors [N m] (None: none).
    """

    delay: float = 1.0
    clock: float = 0.0
    payload: Payload | None = None
    load_coulomb: float = 1.2
    seed: int = 0
    trajectory_seed: int = 0
    periods: int = 4
    rate: float = 100.0
    jitter: float = 0.002
    quantum: float = 1e-4
    torque_noise: float = 0.01
    tail: float = 1.0
    offset: tuple[float, ...] | None = None


@cache
def trajectory(seed: int):
    """The robot, limits and a Table XIII payload trajectory (TLBO 6 x 2, ``seed``)."""
    robot, limits = resolve_inputs("co605", None, None, "payload")
    problem = build_problem(robot, limits, ExcitationSettings(model="payload"))
    return robot, limits, solve(problem, TLBOSettings(6, 2), seed=seed).coefficients


def field_log(path: Path, run: FieldRun) -> Path:
    """Write one run's CSV (t, q_<joint>, tau_<joint>: the logged values tau / k) to ``path``."""
    robot, _, coeffs = trajectory(run.trajectory_seed)
    drives = load_drives(DRIVES, robot.joint_names)
    if run.payload is not None:
        drives = dataclasses.replace(drives, coulomb=drives.coulomb * run.load_coulomb)
    if run.offset is not None:
        drives = dataclasses.replace(drives, offset=np.array(run.offset))
    rng = np.random.default_rng(run.seed)
    motion = run.periods * coeffs.period
    span = run.delay + motion + run.tail
    rows = int(span * run.rate)
    instants = np.arange(rows) / run.rate + rng.uniform(-run.jitter, run.jitter, rows)
    instants = np.clip(np.sort(instants), 0.0, span)
    tau, q = _states(robot, coeffs, drives, run, np.clip(instants - run.delay, 0.0, motion))
    tau += run.torque_noise * np.sqrt(np.mean(tau**2, axis=0)) * rng.standard_normal(tau.shape)
    q = np.round(q / run.quantum) * run.quantum
    table = np.hstack([(instants + run.clock)[:, None], q, tau / GAINS])
    names = robot.joint_names
    header = ",".join(["t"] + [f"q_{j}" for j in names] + [f"tau_{j}" for j in names])
    np.savetxt(path, table, fmt="%.10g", delimiter=",", header=header, comments="")
    return path


def _states(robot, coeffs, drives: DriveValues, run: FieldRun, t):
    q, qd, qdd = (v.T for v in coeffs.evaluate(t))
    return robot_torques(robot, q, qd, qdd, drives, run.payload), q


def coefficients_file(folder: Path, seed: int = 0) -> Path:
    """The trajectory's coefficients.yaml (for --hold-free reading of held joints)."""
    _, limits, coeffs = trajectory(seed)
    path = folder / f"coefficients_{seed}.yaml"
    path.write_text(coefficients_yaml(coeffs, limits))
    return path
