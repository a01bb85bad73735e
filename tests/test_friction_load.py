"""Load-dependent Coulomb friction in the body fit (``--friction-load``): a scara4 log whose
Coulomb friction grows by c_j |tau_rigid,j| (docs/design.md, "Load-dependent friction in the body
fit")."""

from __future__ import annotations

import dataclasses
from functools import cache
from pathlib import Path

import numpy as np
import yaml

from excit_cli.commands.identify import IdentifyRequest, run_identify
from excit_cli.commands.reading import RunSetup
from excit_cli.commands.simulate import SimulationSettings, robot_torques, simulate, write_log_csv
from excit_cli.domain.logs import JointLog
from excit_cli.dynamics.drives import DriveValues, load_drives
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.identification.estimators import identify_body
from excit_cli.identification.gates import model_error_warnings
from excit_cli.identification.preprocess import process_periodic
from excit_cli.inputs import resolve_inputs
from tests.conftest import ROOT

LOAD = np.array([0.10, 0.08, 0.0, 0.12])  # c_j [N m per N m]; none on the prismatic joint


@cache
def _log():
    """3 periods at 125 Hz, 1 % torque noise, the shipped drives plus c_j |tau_rigid| sign(qd)."""
    robot, limits = resolve_inputs("scara4", None, None, "body")
    coeffs = solve(build_problem(robot, limits, ExcitationSettings()), TLBOSettings(6, 2), 0)
    coeffs = coeffs.coefficients
    drives = load_drives(ROOT / "robots" / "scara4.drives.yaml", robot.joint_names)
    sim = simulate(robot, coeffs, drives, SimulationSettings(125.0, 3, 1e-4, 0.01, 3))
    zeros = DriveValues.zeros(robot.n_joints)
    q, qd, qdd = sim.q_true, sim.qd_true, sim.qdd_true
    rigid = robot_torques(robot, q, qd, qdd, zeros) + drives.armature * qdd
    tau = sim.tau + LOAD * np.abs(rigid) * np.sign(qd)
    return robot, limits, coeffs, drives, dataclasses.replace(sim, tau=tau)


@cache
def _fits():
    robot, _, coeffs, drives, sim = _log()
    data = process_periodic(
        JointLog(Path("sim"), robot.joint_names, sim.t, sim.q, sim.tau),
        coeffs.period,
        coeffs.harmonics,
    )
    return {
        on: identify_body(robot, [data], "lmi", drives, friction_load=on) for on in (False, True)
    }


def test_the_load_coefficients_of_the_revolute_joints_are_recovered_within_3_std():
    """c of joints 1, 2, 4 within 3 std (and 15 %) of the simulated ones."""
    fit = _fits()[True].fit
    std = np.sqrt(np.diag(fit.covariance))
    for j in (0, 1, 3):
        i = fit.names.index(f"fl{j + 1}")
        assert abs(fit.values[i] - LOAD[j]) < max(3 * std[i], 1e-9)
        assert abs(fit.values[i] - LOAD[j]) < 0.15 * LOAD[j]


def test_the_load_term_lowers_the_residual_and_unbiases_the_coulomb_friction():
    """Joints 1, 2: residual rms down by more than half; fc within 3 std of the drives file's
    with the term, more than 10 textbook std above it without (the load friction it absorbed)."""
    fits = _fits()
    off, on = (fits[k].fit.residual_rms for k in (False, True))
    assert np.all(on[:2] < 0.5 * off[:2])
    shipped = _log()[3].coulomb
    with_term, without = fits[True].fit, fits[False].fit
    assert without.uncertainty is not None
    for j in (0, 1):
        i = with_term.names.index(f"fc{j + 1}")
        std = np.sqrt(with_term.covariance[i, i])
        assert abs(with_term.values[i] - shipped[j]) < 3.0 * std
        k = without.names.index(f"fc{j + 1}")
        assert without.values[k] - shipped[j] > 10.0 * np.sqrt(without.uncertainty.textbook[k, k])


def test_without_the_load_term_the_stated_std_widens_to_cover_the_friction_it_absorbed():
    """The load friction the fit does not carry leaves a residual correlated over many samples:
    joint 1's and 2's stated std of fc are over 3x the textbook one, and cover the bias in 3 std
    (identification.uncertainty)."""
    fit, shipped = _fits()[False].fit, _log()[3].coulomb
    assert fit.uncertainty is not None
    for j in (0, 1):
        i = fit.names.index(f"fc{j + 1}")
        std = np.sqrt(fit.covariance[i, i])
        assert std > 3.0 * np.sqrt(fit.uncertainty.textbook[i, i])
        assert abs(fit.values[i] - shipped[j]) < 3.0 * std


def test_a_joint_under_constant_gravity_leaves_its_load_term_unidentified():
    """Prismatic joint 3 (vertical, |tau_rigid| ~ m g, the term ~ a Coulomb one): its fc's std
    grows over 5x with the term; the revolute joints' by under 1.5x."""
    fits = _fits()

    def std(on: bool, name: str) -> float:
        fit = fits[on].fit
        i = fit.names.index(name)
        return float(np.sqrt(fit.covariance[i, i]))

    assert std(True, "fc3") > 5 * std(False, "fc3")
    assert all(std(True, f"fc{j}") < 1.5 * std(False, f"fc{j}") for j in (1, 2, 4))


def test_the_cli_option_writes_the_coefficients_with_their_std(tmp_path):
    """--friction-load: parameters.yaml lists fl1..fl4 with a std; the default fit has none."""
    robot, limits, coeffs, _, sim = _log()
    log = tmp_path / "log.csv"
    with log.open("w") as f:
        write_log_csv(f, sim, robot.joint_names)
    (tmp_path / "c.yaml").write_text(coefficients_yaml(coeffs, limits))
    docs = {}
    for on in (False, True):
        out = tmp_path / f"out_{on}"
        request = IdentifyRequest(
            (log,),
            RunSetup(
                robot="scara4", coefficients=tmp_path / "c.yaml", plots=False, friction_load=on
            ),
            out=out,
        )
        run_identify(request)
        docs[on] = yaml.safe_load((out / "parameters.yaml").read_text())["base"]
    assert [k for k in docs[True] if k.startswith("fl")] == ["fl1", "fl2", "fl3", "fl4"]
    assert all(docs[True][f"fl{j}"]["std"] > 0 for j in (1, 2, 4))
    assert not any(k.startswith("fl") for k in docs[False])


def _model_error_warnings(on: bool) -> list[str]:
    robot, _, coeffs, _, sim = _log()
    data = process_periodic(
        JointLog(Path("sim"), robot.joint_names, sim.t, sim.q, sim.tau),
        coeffs.period,
        coeffs.harmonics,
    )
    body = _fits()[on]
    predicted = body.predict(robot, data)
    hint = None if on else "--friction-load"
    return model_error_warnings(
        robot.joint_names, data, data.tau - predicted, predicted, body.fit.uncertainty, hint
    )


def test_a_load_friction_the_fit_lacks_is_warned_about_and_named():
    """Without the term: one warning naming joint1 as systematic and --friction-load."""
    (warning,) = _model_error_warnings(False)
    assert warning.startswith("the residual of joint1 (")
    assert "follows its load torque: try --friction-load" in warning


def test_with_the_load_term_the_residual_is_noise_and_nothing_is_warned():
    assert _model_error_warnings(True) == []
