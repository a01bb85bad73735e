"""The body regressor against pinocchio's recursive Newton-Euler algorithm."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from excit_cli.dynamics.base_params import random_task_states
from excit_cli.dynamics.regressor import (
    DriveModel,
    body_regressor,
    coulomb_sign,
    standard_parameters,
)
from excit_cli.dynamics.torques import inverse_dynamics


def test_regressor_times_urdf_parameters_equals_rnea_torques(any_robot):
    """Y(q, qd, qdd) @ x_urdf reproduces RNEA on random states (no drive columns)."""
    robot, limits = any_robot
    rng = np.random.default_rng(7)
    q, qd, qdd = random_task_states(limits, 25, rng)
    qd, qdd = rng.uniform(-2, 2, qd.shape), rng.uniform(-5, 5, qdd.shape)
    drives = DriveModel(armature=False, friction=False)
    y = body_regressor(robot, q, qd, qdd, drives)
    tau = y @ standard_parameters(robot, drives)
    np.testing.assert_allclose(tau, inverse_dynamics(robot, q, qd, qdd), rtol=0, atol=1e-9)


def test_drive_columns_add_rotor_inertia_and_friction_torques(co605):
    """With armature and friction on, Y @ x adds Ia qdd + fv qd + fc sign(qd) to RNEA."""
    robot, limits = co605
    rng = np.random.default_rng(3)
    q, qd, qdd = random_task_states(limits, 20, rng)
    values = {
        "Ia": rng.uniform(0.1, 1, 6),
        "fv": rng.uniform(0.5, 2, 6),
        "fc": rng.uniform(1, 5, 6),
    }
    drives = DriveModel()
    tau = body_regressor(robot, q, qd, qdd, drives) @ standard_parameters(robot, drives, values)
    expected = (
        inverse_dynamics(robot, q, qd, qdd)
        + values["Ia"] * qdd
        + values["fv"] * qd
        + values["fc"] * np.sign(qd)
    )
    np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-9)


def test_continuous_joints_use_cos_sin_configuration(tmp_path):
    """A continuous joint's angle maps to pinocchio's (cos, sin) pair and RNEA agrees."""
    from tests.conftest import ROOT

    text = (ROOT / "robots" / "scara4.urdf").read_text()
    urdf = tmp_path / "scara_cont.urdf"
    urdf.write_text(
        text.replace('name="joint4" type="revolute"', 'name="joint4" type="continuous"')
    )
    from excit_cli.dynamics.robot import load_robot

    robot = load_robot(urdf)
    assert robot.kinds[3] == "continuous" and robot.model.nq == 5
    q = np.array([[0.3, -0.2, -0.1, 2.5]])
    qd, qdd = np.array([[0.1, 0.2, 0.05, 1.0]]), np.array([[1.0, -1.0, 0.3, 2.0]])
    drives = DriveModel(armature=False, friction=False)
    tau = body_regressor(robot, q, qd, qdd, drives) @ standard_parameters(robot, drives)
    data = robot.model.createData()
    q_pin = np.array([0.3, -0.2, -0.1, np.cos(2.5), np.sin(2.5)])
    np.testing.assert_allclose(
        tau[0], pin.rnea(robot.model, data, q_pin, qd[0], qdd[0]), atol=1e-12
    )


def test_coulomb_column_is_zero_inside_the_dead_zone():
    """sign(qd) is 0 for |qd| < 1e-9, so round-off at rest never flips a row."""
    np.testing.assert_array_equal(
        coulomb_sign(np.array([-1.0, -1e-10, 0.0, 5e-10, 2e-9])), [-1.0, 0.0, 0.0, 0.0, 1.0]
    )


def test_batched_regressor_matches_pinocchio_to_1e_10(any_robot):
    """The numpy Newton-Euler pass over all samples equals pinocchio's regressor."""
    from excit_cli.dynamics.newton_euler import BatchedRegressor
    from excit_cli.dynamics.regressor import inertial_regressor

    robot, limits = any_robot
    rng = np.random.default_rng(21)
    q, qd, qdd = random_task_states(limits, 60, rng)
    qd, qdd = rng.uniform(-3, 3, qd.shape), rng.uniform(-8, 8, qdd.shape)
    np.testing.assert_allclose(
        BatchedRegressor.from_robot(robot)(q, qd, qdd),
        inertial_regressor(robot, q, qd, qdd),
        rtol=0,
        atol=1e-10,
    )


def test_observation_plan_fills_the_base_columns_of_the_full_regressor(co605):
    """H_b from the plan equals the moving rows and base columns of pinocchio's regressor."""
    import dataclasses

    from excit_cli.dynamics.base_params import select_base_parameters
    from excit_cli.dynamics.observation import ObservationPlan

    robot, limits = co605
    fixed = limits.fixed.copy()
    fixed[0] = True
    values = limits.fixed_value.copy()
    values[0] = 0.5
    held = dataclasses.replace(limits, fixed=fixed, fixed_value=values)
    drives = DriveModel(offset=True)
    base = select_base_parameters(robot, held, drives)
    rng = np.random.default_rng(8)
    q, qd, qdd = random_task_states(held, 40, rng)
    full = body_regressor(robot, q, qd, qdd, drives)
    expected = full[:, held.moving][:, :, base.columns].reshape(-1, base.n_base)
    plan = ObservationPlan.build(robot, held.moving, base.columns, drives)
    np.testing.assert_allclose(plan(q, qd, qdd), expected, rtol=0, atol=1e-10)
    stacked = plan.stacked(q, qd, qdd)
    assert stacked.shape == (base.n_base, held.moving.size, 40)
    np.testing.assert_array_equal(
        stacked.transpose(2, 1, 0).reshape(-1, base.n_base), plan(q, qd, qdd)
    )


def test_a_plan_with_held_joints_folded_in_equals_the_plain_plan(any_robot):
    """Folding held joints into constant transforms changes H_b by round-off only."""
    import dataclasses

    from excit_cli.dynamics.base_params import select_base_parameters
    from excit_cli.dynamics.observation import ObservationPlan

    robot, limits = any_robot
    fixed = limits.fixed.copy()
    fixed[[0, 2]] = True
    values = limits.fixed_value.copy()
    values[[0, 2]] = 0.5 * (limits.q_min[[0, 2]] + limits.q_max[[0, 2]]) + 0.1
    held_limits = dataclasses.replace(limits, fixed=fixed, fixed_value=values)
    drives = DriveModel()
    base = select_base_parameters(robot, held_limits, drives)
    q, qd, qdd = random_task_states(held_limits, 30, np.random.default_rng(12))
    held = {int(k): float(values[k]) for k in np.flatnonzero(fixed)}
    plain = ObservationPlan.build(robot, held_limits.moving, base.columns, drives)
    folded = ObservationPlan.build(robot, held_limits.moving, base.columns, drives, held)
    expected = plain(q, qd, qdd)
    np.testing.assert_allclose(
        folded(q, qd, qdd), expected, rtol=0, atol=1e-12 * np.abs(expected).max()
    )
    np.testing.assert_allclose(
        folded.gram(q, qd, qdd), expected.T @ expected, rtol=1e-12, atol=1e-12
    )


def test_long_logs_are_filled_in_chunks_that_join_to_the_whole(co605):
    """H_b over 9000 samples (three chunks) equals H_b filled in one go, to the bit."""
    from excit_cli.dynamics import newton_euler as batched
    from excit_cli.dynamics.base_params import select_base_parameters
    from excit_cli.dynamics.observation import ObservationPlan
    from excit_cli.dynamics.payload import PayloadPlan, payload_frame

    robot, limits = co605
    drives = DriveModel()
    base = select_base_parameters(robot, limits, drives)
    q, qd, qdd = random_task_states(limits, 9000, np.random.default_rng(5))
    body = ObservationPlan.build(robot, limits.moving, base.columns, drives)
    payload = PayloadPlan(robot, limits.moving, payload_frame(robot))
    for plan in (body, payload):
        whole = plan._sample_major(q, qd, qdd)
        assert batched.CHUNK_SAMPLES < 9000 < 3 * batched.CHUNK_SAMPLES
        np.testing.assert_array_equal(plan(q, qd, qdd), whole)
