"""Load-dependent friction in the loaded/unloaded difference fit (field logs, Coulomb + 20 %)."""

from __future__ import annotations

import dataclasses
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from excit_cli.commands.identify import IdentifyRequest, run_identify
from excit_cli.commands.reading import ReadingOptions, RunSetup
from excit_cli.commands.simulate import Payload, SimulationSettings
from excit_cli.commands.simulate_field import FieldSettings, simulate_field
from excit_cli.domain.logs import JointLog
from excit_cli.dynamics.drives import load_drives
from excit_cli.dynamics.payload import payload_frame
from excit_cli.dynamics.regressor import DriveModel
from excit_cli.identification.payload_fit import friction_columns, identify_payload
from excit_cli.identification.preprocess import ProcessedData, process_periodic
from tests.field_logs import DRIVES, GAINS, FieldRun, field_log, trajectory

PAYLOAD = Payload(2.6, np.array([0.03, -0.02, 0.06]), np.diag([0.011, 0.009, 0.007]))


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """The same pair identified with and without the friction columns (true gains)."""
    d = tmp_path_factory.mktemp("friction")
    loaded = field_log(d / "loaded.csv", FieldRun(delay=2.0, clock=50.0, payload=PAYLOAD, seed=3))
    unloaded = field_log(d / "unloaded.csv", FieldRun(delay=5.7, clock=3.0, seed=4))
    out = {}
    for on in (True, False):
        request = IdentifyRequest(
            (loaded,),
            RunSetup(robot="co605", load_friction=on, plots=False),
            model="payload",
            unloaded_logs=(unloaded,),
            offsets=False,  # the friction columns' effect alone (the runs have no offset drift)
            out=d / f"out_{on}",
            reading=ReadingOptions(
                non_periodic=True,
                cutoff=4.0,
                decimation=1,
                torque_scale=",".join(f"{k:.17g}" for k in GAINS),
            ),
        )
        out[on] = run_identify(request).document()
    return out


def test_friction_columns_halve_the_difference_residual_and_the_com_error(reports):
    """Coulomb + 20 % under load: with the columns eps_r < 3 %, under half of without."""
    on, off = reports[True]["payload"], reports[False]["payload"]
    assert on["eps_r"] < 0.03 < 0.06 < off["eps_r"]
    com_error = {
        k: np.linalg.norm(np.array(r["com"]) - PAYLOAD.com) for k, r in ((True, on), (False, off))
    }
    assert com_error[True] < 0.5 * com_error[False]
    assert on["mass"] == pytest.approx(2.6, rel=3e-3)


def test_the_report_lists_each_moving_joints_friction_difference(reports):
    """friction_difference: joints 3-6 (1-2 held), a Coulomb difference above 2 std each."""
    friction = reports[True]["payload"]["friction_difference"]
    assert list(friction) == ["joint3", "joint4", "joint5", "joint6"]
    assert all(f["coulomb"] > 2 * f["coulomb_std"] for f in friction.values())
    assert "friction_difference" not in reports[False]["payload"]


def test_friction_columns_put_each_joints_velocity_on_its_own_rows():
    """Rows sample-major: row s * r + i holds qd and sign(qd) of joint rows[i] only."""
    qd = np.array([[0.5, -2.0, 0.0], [-1.0, 3.0, 4.0]])
    zeros = np.zeros_like(qd)
    data = ProcessedData(
        np.arange(2.0),
        zeros,
        qd,
        zeros,
        zeros,
        "non-periodic",
        0,
        np.zeros(3),
        zeros,
        np.arange(2),
    )
    cols = friction_columns(data, np.array([0, 2]))
    expected = np.array([[0.5, 0, 1, 0], [0, 0.0, 0, 0], [-1.0, 0, -1, 0], [0, 4.0, 0, 1]])
    np.testing.assert_array_equal(cols, expected)


@cache
def _load_torque_fits():
    """A co605 pair, the loaded run's Coulomb friction + 20 % of the payload's load torque
    (``excit simulate --load-friction 0.2``): the payload fitted with and without the term."""
    robot, _, coeffs = trajectory(0)
    drives = load_drives(DRIVES, robot.joint_names)
    settings = SimulationSettings(125.0, 3, 1e-4, 0.01, 5)
    runs = {
        "loaded": simulate_field(
            robot, coeffs, drives, settings, FieldSettings(load_friction=0.2), PAYLOAD
        ),
        "unloaded": simulate_field(
            robot, coeffs, drives, dataclasses.replace(settings, seed=6), FieldSettings()
        ),
    }
    data = {
        k: process_periodic(
            JointLog(Path(k), robot.joint_names, s.t, s.q, s.tau), coeffs.period, coeffs.harmonics
        )
        for k, s in runs.items()
    }
    frame = payload_frame(robot)
    standard = np.zeros(0)
    return {
        on: identify_payload(
            robot,
            [data["loaded"]],
            frame,
            standard,
            DriveModel(),
            [data["unloaded"]],
            load_torque=on,
        )
        for on in (True, False)
    }


def test_the_load_torque_term_finds_the_payload_within_half_a_percent_and_a_millimetre():
    """With the term: mass within 0.5 % and 3 std, COM within 1 mm; without it the COM is
    over 5 mm off and the difference residual 1.5x larger."""
    on, off = (_load_torque_fits()[k] for k in (True, False))
    assert abs(on.mass / PAYLOAD.mass - 1) < 5e-3
    assert abs(on.mass - PAYLOAD.mass) < 3 * on.summary_std()["mass"][0]
    assert np.linalg.norm(on.com - PAYLOAD.com) < 1e-3
    assert np.linalg.norm(off.com - PAYLOAD.com) > 5e-3
    assert off.eps_r > 1.5 * on.eps_r
