"""Torque offsets and direction-dependent Coulomb friction: simulated with known values (scara4,
a short log), identified by ``excit identify`` (docs/design.md, "Offsets and direction-dependent
friction")."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.identify import IdentifyRequest, run_identify
from excit_cli.commands.reading import ReadingOptions, RunSetup
from excit_cli.commands.simulate import SimulationSettings, robot_torques, simulate_log
from excit_cli.dynamics.drives import DriveValues, load_drives
from excit_cli.errors import ConfigError
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.inputs import resolve_inputs
from tests.conftest import ROOT

runner = CliRunner()
DRIVES = ROOT / "robots" / "scara4.drives.yaml"
OFFSETS = np.array([0.6, -0.8, 0.4, 0.25])  # [N m, N m, N, N m]
NEGATIVE = np.array([2.4, 2.6, 12.0, 0.25])  # coulomb_negative, the shipped coulomb 3, 2, 15, 0.3


@cache
def _trajectory():
    robot, limits = resolve_inputs("scara4", None, None, "body")
    problem = build_problem(robot, limits, ExcitationSettings())
    return robot, limits, solve(problem, TLBOSettings(6, 2), seed=0).coefficients


def _identify(folder: Path, drives: DriveValues, seed: int = 3, **options) -> dict:
    """Simulate 3 periods at 125 Hz (1 % torque noise) and identify them; parameters.yaml."""
    robot, limits, coeffs = _trajectory()
    log, coefficients = folder / "log.csv", folder / "coefficients.yaml"
    if not log.exists():
        settings = SimulationSettings(125.0, 3, 1e-4, 0.01, seed)
        simulate_log(robot, coeffs, drives, settings, log)
        coefficients.write_text(coefficients_yaml(coeffs, limits))
    out = folder / ("out_" + "_".join(f"{k}{v}" for k, v in options.items()))
    request = IdentifyRequest(
        (log,), RunSetup(robot="scara4", coefficients=coefficients, plots=False), out=out, **options
    )
    run_identify(request)
    return yaml.safe_load((out / "parameters.yaml").read_text())


@pytest.fixture(scope="module")
def offset_log(tmp_path_factory) -> Path:
    """The folder of the log with offsets (and the shipped symmetric friction)."""
    return tmp_path_factory.mktemp("offsets")


@pytest.fixture(scope="module")
def with_offsets(offset_log) -> dict:
    """Its parameters.yaml, identified with identify's defaults."""
    return _identify(offset_log, _shipped(offset=OFFSETS))


@pytest.fixture(scope="module")
def asymmetric_log(tmp_path_factory) -> Path:
    """The folder of the log with direction-dependent Coulomb friction (and no offsets)."""
    return tmp_path_factory.mktemp("asymmetric")


def _shipped(**changes) -> DriveValues:
    robot, _, _ = _trajectory()
    values = load_drives(DRIVES, robot.joint_names)
    return DriveValues(values.armature, values.viscous, values.coulomb, **changes)


def test_offsets_are_identified_within_three_std(with_offsets):
    """Offsets of -0.8 to 0.6 N m: joints 1, 2 and 4 within 3 std, each std below 0.05 N m."""
    doc = with_offsets
    for j in (0, 1, 3):
        entry = doc["offsets"][f"joint{j + 1}"]
        assert entry["base"] == f"fo{j + 1}"
        assert entry["std"] < 0.05
        assert abs(entry["value"] - OFFSETS[j]) < 3 * entry["std"]


def test_the_prismatic_joints_offset_holds_its_constant_gravity_force(with_offsets):
    """scara4's vertical prismatic joint 3 bears M g, a constant as the offset is: the base set
    keeps fo3R = fo3 + g (M3 + M4) (its groups say so) and drops the mass column M3R."""
    doc = with_offsets
    entry = doc["base"]["fo3R"]
    assert entry["groups"]["fo3"] == 1.0
    assert entry["groups"]["M3"] == pytest.approx(9.81, rel=1e-3)
    assert entry["groups"]["M4"] == pytest.approx(9.81, rel=1e-3)
    assert "M3R" not in doc["base"] and doc["offsets"]["joint3"]["base"] == "fo3R"


def test_no_offsets_leaves_the_offset_columns_out(offset_log):
    """--no-offsets: no fo column, no offsets entry; the mass of the prismatic joint is back."""
    doc = _identify(offset_log, _shipped(offset=OFFSETS), offsets=False)
    assert not any(name.startswith("fo") for name in doc["base"])
    assert "offsets" not in doc and "M3R" in doc["base"]
    assert "offset" not in doc["links"]["joint1"]


def test_asymmetric_coulomb_friction_is_recovered_within_three_std(asymmetric_log):
    """coulomb 3, 2, 15, 0.3 one way and 2.4, 2.6, 12, 0.25 the other, no offsets:
    --friction asymmetric --no-offsets gives each direction of the revolute joints within 3 std
    (the prismatic joint's fd3R holds its constant gravity force: no directions)."""
    doc = _identify(
        asymmetric_log, _shipped(coulomb_negative=NEGATIVE), friction="asymmetric", offsets=False
    )
    positive = load_drives(DRIVES, _trajectory()[0].joint_names).coulomb
    assert "joint3" not in doc["coulomb_directions"] and "fd3R" in doc["base"]
    for j, name in ((0, "joint1"), (1, "joint2"), (3, "joint4")):
        entry = doc["coulomb_directions"][name]
        assert abs(entry["positive"] - positive[j]) < 3 * entry["positive_std"]
        assert abs(entry["negative"] - NEGATIVE[j]) < 3 * entry["negative_std"]
        assert entry["negative_std"] < 0.02 * NEGATIVE[j]


def test_with_offsets_the_asymmetry_is_regrouped_into_the_offset(asymmetric_log):
    """On a moving joint the asymmetry fd is a constant torque, as the offset is: with both,
    fo_jR = fo_j + fd_j, no joint's directions are given, and a warning names the joints."""
    doc = _identify(asymmetric_log, _shipped(coulomb_negative=NEGATIVE), friction="asymmetric")
    assert doc["base"]["fo1R"]["groups"] == {"fo1": 1.0, "fd1": pytest.approx(1.0)}
    assert doc["coulomb_directions"] == {}
    report = json.loads((asymmetric_log / "out_frictionasymmetric" / "report.json").read_text())
    assert any(
        w.startswith(
            "--friction asymmetric: the Coulomb asymmetry of joint1, joint2, joint3, "
            "joint4 is regrouped"
        )
        for w in report["warnings"]
    )


def test_simulate_adds_the_drives_files_offsets_and_direction_dependent_friction():
    """The torques with offset and coulomb_negative minus those without: the offset, plus
    (negative - positive) Coulomb where the joint moves negative."""
    robot, _, coeffs = _trajectory()
    t = np.linspace(0.0, coeffs.period, 50, endpoint=False)
    q, qd, qdd = (v.T for v in coeffs.evaluate(t))
    plain = robot_torques(robot, q, qd, qdd, _shipped())
    shifted = robot_torques(robot, q, qd, qdd, _shipped(offset=OFFSETS, coulomb_negative=NEGATIVE))
    positive = load_drives(DRIVES, robot.joint_names).coulomb
    expected = OFFSETS + np.where(qd < 0, positive - NEGATIVE, 0.0)
    np.testing.assert_allclose(shifted - plain, expected, atol=1e-9)


def test_the_drives_file_takes_a_negative_offset_but_no_other_negative_value(tmp_path):
    """offset -0.4 is read; coulomb_negative -1 is refused, naming the key."""
    path = tmp_path / "d.yaml"
    path.write_text("joints:\n  joint2: {coulomb: 2, coulomb_negative: 1.5, offset: -0.4}\n")
    values = load_drives(path, ("joint1", "joint2"))
    np.testing.assert_array_equal(values.offsets, [0.0, -0.4])
    np.testing.assert_array_equal(values.negative, [0.0, 1.5])
    path.write_text("joints:\n  joint2: {coulomb_negative: -1}\n")
    with pytest.raises(
        ConfigError, match=r"joints\.joint2\.coulomb_negative: expected a number >= 0"
    ):
        load_drives(path, ("joint1", "joint2"))


def test_an_unknown_friction_is_refused_with_the_valid_ones(tmp_path):
    """--friction viscous: exit 2, one line listing asymmetric and symmetric."""
    log = tmp_path / "log.csv"
    log.write_text("t,q_joint1,tau_joint1\n0,0,0\n")
    result = runner.invoke(
        app, ["identify", str(log), "--robot", "scara4", "--period", "6", "--friction", "viscous"]
    )
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: unknown friction 'viscous'; valid: asymmetric, symmetric"
    )


def test_the_difference_fit_recovers_an_offset_drift_between_the_runs(tmp_path):
    """The loaded run's sensors offset by 0.3, -0.2, 0.15, 0.1 N m on the moving joints 3-6 (the
    unloaded run's not; friction the same in both): each drift within 3 std, the mass 1 %; the
    wrist's std below 0.01 N m, joint 3's far larger (its payload torque is nearly constant over
    the trajectory's +-20 deg, as the offset is)."""
    from tests.field_logs import GAINS, FieldRun, field_log
    from tests.test_load_friction import PAYLOAD

    drift = (0.0, 0.0, 0.3, -0.2, 0.15, 0.1)
    run = FieldRun(delay=2.0, clock=50.0, payload=PAYLOAD, load_coulomb=1.0, seed=3, offset=drift)
    request = IdentifyRequest(
        (field_log(tmp_path / "loaded.csv", run),),
        RunSetup(robot="co605", plots=False),
        model="payload",
        unloaded_logs=(field_log(tmp_path / "unloaded.csv", FieldRun(delay=5.7, seed=4)),),
        out=tmp_path / "out",
        reading=ReadingOptions(
            non_periodic=True, cutoff=4.0, torque_scale=",".join(f"{k:.17g}" for k in GAINS)
        ),
    )
    payload = run_identify(request).payload
    assert payload.offsets is not None and payload.offsets.joints == tuple(
        f"joint{j}" for j in (3, 4, 5, 6)
    )
    err = np.abs(payload.offsets.offset - np.array(drift[2:]))
    assert np.all(err < 3 * payload.offsets.offset_std)
    assert np.all(payload.offsets.offset_std[1:] < 0.01) and payload.offsets.offset_std[0] > 0.05
    assert payload.mass == pytest.approx(PAYLOAD.mass, rel=0.01)
    doc = yaml.safe_load((tmp_path / "out" / "parameters.yaml").read_text())
    assert doc["offset_difference"]["joint3"]["value"] == pytest.approx(payload.offsets.offset[0])
