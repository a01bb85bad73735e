"""Identification on simulated logs whose truth is known."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.simulate import Payload, SimulationSettings, simulate_log
from excit_cli.dynamics.drives import load_drives
from excit_cli.dynamics.payload import payload_frame
from excit_cli.dynamics.regressor import DriveModel, standard_parameters
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.formats.log_reader import read_log
from excit_cli.identification.estimators import identify_body, relative_error
from excit_cli.identification.payload_fit import identify_payload
from excit_cli.identification.preprocess import process_periodic
from excit_cli.inputs import resolve_inputs
from tests.conftest import ROOT

runner = CliRunner()
DRIVES = ROOT / "robots" / "co605.drives.yaml"
PAYLOAD = Payload(
    3.04,
    np.array([0.03, -0.02, 0.05]),
    np.diag([0.011, 0.009, 0.007]) + np.array([[0, 4e-4, 0], [4e-4, 0, 0], [0, 0, 0]]),
)


@cache
def _trajectory(model: str, seed: int):
    robot, limits = resolve_inputs("co605", None, None, model)
    problem = build_problem(robot, limits, ExcitationSettings(model=model))
    result = solve(problem, TLBOSettings(6, 2), seed=seed)
    return robot, limits, result.coefficients


def _log(
    tmp_path: Path,
    name: str,
    model: str,
    seed: int,
    settings: SimulationSettings,
    payload: Payload | None = None,
):
    robot, limits, coeffs = _trajectory(model, seed)
    drives = load_drives(DRIVES, robot.joint_names)
    path = tmp_path / f"{name}.csv"
    sim = simulate_log(robot, coeffs, drives, settings, path, payload)
    (tmp_path / f"{name}.coefficients.yaml").write_text(coefficients_yaml(coeffs, limits))
    return robot, path, sim, coeffs


def _processed(robot, path, coeffs):
    log = read_log(path, robot.joint_names, prismatic=list(robot.is_prismatic()))
    return process_periodic(log, coeffs.period, coeffs.harmonics)


def test_ols_recovers_the_base_parameters_exactly_without_noise(tmp_path):
    """Noise-free log: OLS base parameters equal K x_true to 1e-6 relative."""
    robot, path, _, coeffs = _log(
        tmp_path, "clean", "body", 0, SimulationSettings(rate=250.0, periods=3)
    )
    data = _processed(robot, path, coeffs)
    result = identify_body(robot, [data], "ols")
    drives = DriveModel()
    truth = standard_parameters(robot, drives, load_drives(DRIVES, robot.joint_names).as_standard())
    expected = result.base.regroup @ truth
    np.testing.assert_allclose(
        result.fit.values, expected, rtol=1e-6, atol=1e-8 * np.abs(expected).max()
    )
    assert result.fit.residual_rms.max() < 1e-8


def test_lmi_estimate_is_consistent_with_positive_definite_pseudo_inertias(tmp_path):
    """Noisy log: every link's pseudo-inertia is positive definite, masses plausible."""
    settings = SimulationSettings(250.0, 5, position_noise=1e-4, torque_noise=0.01, seed=1)
    robot, path, _, coeffs = _log(tmp_path, "noisy", "body", 0, settings)
    result = identify_body(
        robot, [_processed(robot, path, coeffs)], "lmi", load_drives(DRIVES, robot.joint_names)
    )
    assert result.consistent and np.all(result.link_min_eig > 0)
    assert result.fit.solver_status == "optimal"
    masses = result.fit.standard[0::13]
    truth = np.array([robot.model.inertias[k + 1].mass for k in range(6)])
    np.testing.assert_allclose(masses, truth, rtol=0.2)


def test_payload_mass_is_identified_within_half_a_percent_under_noise(tmp_path):
    """Table XIII task, 3.04 kg payload with an offset com: mass within 0.5 %, com 2 mm."""
    settings = SimulationSettings(250.0, 5, position_noise=1e-4, torque_noise=0.01, seed=2)
    robot, path, _, coeffs = _log(tmp_path, "loaded", "payload", 0, settings, PAYLOAD)
    data = _processed(robot, path, coeffs)
    drives = DriveModel()
    known = standard_parameters(robot, drives, load_drives(DRIVES, robot.joint_names).as_standard())
    result = identify_payload(robot, [data], payload_frame(robot), known, drives)
    assert result.mass == pytest.approx(3.04, rel=5e-3)
    assert np.abs(result.com - PAYLOAD.com).max() < 2e-3


def test_relative_torque_error_is_equation_39():
    """eps_r = ||tau_m - tau_p|| / ||tau_m||, overall and per joint."""
    measured = np.array([[1.0, 2.0], [3.0, -4.0]])
    predicted = np.array([[1.0, 2.5], [2.0, -4.0]])
    overall, per_joint = relative_error(measured, predicted)
    assert overall == pytest.approx(np.sqrt(1.25) / np.sqrt(30.0))
    np.testing.assert_allclose(per_joint, [1 / np.sqrt(10), 0.5 / np.sqrt(20)])


def test_simulate_and_identify_through_the_cli(tmp_path):
    """excit simulate writes a log; excit identify --validate reports eps_r near the floor."""
    robot, limits, coeffs = _trajectory("body", 0)
    (tmp_path / "c.yaml").write_text(coefficients_yaml(coeffs, limits))
    _, _, other = _trajectory("body", 1)
    (tmp_path / "v.yaml").write_text(coefficients_yaml(other, limits))
    for name, coef in (("ident", "c.yaml"), ("valid", "v.yaml")):
        result = runner.invoke(
            app,
            [
                "simulate",
                "--coefficients",
                str(tmp_path / coef),
                "--out",
                str(tmp_path / f"{name}.csv"),
                "--torque-noise",
                "0.01",
                "--position-noise",
                "1e-4",
                "--seed",
                "3",
                "--rate",
                "50",
                "--periods",
                "3",
            ],
        )
        assert result.exit_code == 0, result.stderr
    out = tmp_path / "id"
    result = runner.invoke(
        app,
        [
            "identify",
            str(tmp_path / "ident.csv"),
            "--coefficients",
            str(tmp_path / "c.yaml"),
            "--validate",
            str(tmp_path / "valid.csv"),
            "--out",
            str(out),
            "--json",
        ],
    )
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["physically_consistent"] is True
    # its speed is measured by make bench, not here: the solve is reported, and optimal
    assert report["solver"]["status"] == "optimal"
    assert report["solver"]["solve_time_s"] > 0.0
    assert 0.0 < report["validation"]["eps_r"] < 0.05
    assert {p.name for p in out.iterdir()} == {
        "parameters.yaml",
        "report.json",
        "torques.png",
        "torques_validation.png",
        "parameters.png",
        "identified.urdf",
        "identified.drives.yaml",
    }
    from excit_cli.dynamics.robot import load_robot

    identified = load_robot(out / "identified.urdf")
    assert identified.joint_names == robot.joint_names


def test_lmi_is_physically_consistent_where_ols_is_not():
    """A weakly excited wrist (joint 6 within +-2 deg) and 5 % torque noise: the OLS base
    parameters admit no physical mass distribution; the LMI estimate has one."""
    from excit_cli.commands.simulate import simulate
    from excit_cli.domain.logs import JointLog
    from excit_cli.files.limits import parse_limits

    robot, _ = resolve_inputs("co605", None, None, "body")
    table_i = {
        "joint1": ([-160, 160], 110, 380),
        "joint2": ([-160, -30], 110, 380),
        "joint3": ([-20, 220], 230, 780),
        "joint4": ([-170, 170], 230, 780),
        "joint5": ([-115, 115], 230, 780),
        "joint6": ([-2, 2], 5, 10),
    }
    doc = {
        "units": "deg",
        "joints": {
            j: {"position": p, "velocity": v, "acceleration": a} for j, (p, v, a) in table_i.items()
        },
    }
    limits = parse_limits(doc, robot)
    coeffs = solve(
        build_problem(robot, limits, ExcitationSettings()), TLBOSettings(4, 1), seed=0
    ).coefficients
    drives = load_drives(DRIVES, robot.joint_names)
    sim = simulate(
        robot,
        coeffs,
        drives,
        SimulationSettings(250.0, 3, torque_noise=0.05, position_noise=1e-4, seed=0),
    )
    data = process_periodic(
        JointLog(Path("sim"), robot.joint_names, sim.t, sim.q, sim.tau),
        coeffs.period,
        coeffs.harmonics,
    )
    assert identify_body(robot, [data], "ols").consistent is False
    lmi = identify_body(robot, [data], "lmi", drives)
    assert lmi.consistent is True and lmi.link_min_eig.min() > 0


def test_payload_prediction_covers_the_held_joints_too(tmp_path):
    """Joints 1 and 2 are held but carry the payload: eps_r there is at the noise level."""
    settings = SimulationSettings(250.0, 5, torque_noise=0.01, seed=4)
    _, path, _, _ = _log(tmp_path, "held", "payload", 0, settings, PAYLOAD)
    (tmp_path / "c.yaml").write_text((tmp_path / "held.coefficients.yaml").read_text())
    result = runner.invoke(
        app,
        [
            "identify",
            str(path),
            "--model",
            "payload",
            "--coefficients",
            str(tmp_path / "c.yaml"),
            "--out",
            str(tmp_path / "o"),
            "--json",
            "--no-plots",
        ],
    )
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["payload"]["mass"] == pytest.approx(3.04, rel=5e-3)
    assert all(v < 0.02 for v in report["eps_r_per_joint"].values())


def test_non_periodic_and_period_only_identification_through_the_cli(tmp_path):
    """--non-periodic (Butterworth + differences) and --period T both give consistent fits."""
    settings = SimulationSettings(250.0, 3, torque_noise=0.01, seed=5)
    _, path, _, _ = _log(tmp_path, "np", "body", 0, settings)
    for mode in (["--non-periodic", "--cutoff", "5"], ["--period", "6", "--estimator", "wls"]):
        out = tmp_path / mode[0].strip("-")
        args = ["identify", str(path), *mode, "--out", str(out), "--json", "--no-plots"]
        result = runner.invoke(app, args)
        assert result.exit_code == 0, result.stderr
        report = json.loads(result.stdout)
        assert report["physically_consistent"] is True
        assert report["eps_r"] < 0.05
