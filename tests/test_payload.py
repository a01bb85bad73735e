"""The payload model against pinocchio's RNEA with the payload added to the robot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from excit_cli.dynamics.base_params import random_task_states
from excit_cli.dynamics.payload import PayloadPlan, change_frame, payload_frame
from excit_cli.dynamics.torques import inverse_dynamics
from excit_cli.errors import UnknownChoiceError
from tests.conftest import robot_and_limits

PAYLOAD = pin.Inertia(
    3.04,
    np.array([0.02, -0.015, 0.06]),
    np.array([[0.012, 0.001, -0.0005], [0.001, 0.010, 0.0008], [-0.0005, 0.0008, 0.008]]),
)


def _with_payload(robot, frame_name):
    """Torques of the robot carrying PAYLOAD at a frame, by RNEA on a modified model."""
    model = robot.model.copy()
    frame = model.frames[model.getFrameId(frame_name)]
    model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + frame.placement.act(
        PAYLOAD
    )
    return model


@pytest.mark.parametrize(
    ("robot_name", "frame"),
    [("co605", None), ("co605", "flange"), ("ur5", "tool0"), ("panda", "panda_hand_tcp")],
)
def test_payload_regressor_times_parameters_equals_the_rnea_torque_difference(robot_name, frame):
    """H(q, qd, qdd) pi_payload = tau(with payload) - tau(without), in the payload frame."""
    robot, limits = robot_and_limits(robot_name)
    where = payload_frame(robot, frame)
    rng = np.random.default_rng(5)
    q, qd, qdd = random_task_states(limits, 30, rng)
    qd, qdd = rng.uniform(-2, 2, qd.shape), rng.uniform(-4, 4, qdd.shape)
    rows = np.arange(robot.n_joints)
    h = PayloadPlan(robot, rows, where)(q, qd, qdd)
    loaded = _with_payload(robot, where.name)
    data = loaded.createData()
    tau_loaded = np.array([pin.rnea(loaded, data, q[s], qd[s], qdd[s]) for s in range(30)])
    difference = tau_loaded - inverse_dynamics(robot, q, qd, qdd)
    np.testing.assert_allclose(
        h @ PAYLOAD.toDynamicParameters(), difference.ravel(), rtol=0, atol=1e-10
    )


def test_a_payload_on_a_fixed_joint_tool_frame_equals_the_payload_expressed_by_hand():
    """UR5's tool0 hangs off wrist_3 by a fixed joint: same torques as the payload moved to
    wrist_3's frame by pinocchio's own se3 action."""
    robot, limits = robot_and_limits("ur5")
    tool = payload_frame(robot, "tool0")
    joint = payload_frame(robot)
    assert tool.joint == joint.joint == 5
    frame = robot.model.frames[robot.model.getFrameId("tool0")]
    assert not np.allclose(frame.placement.homogeneous, np.eye(4))  # a real offset
    by_hand = frame.placement.act(PAYLOAD).toDynamicParameters()
    rng = np.random.default_rng(6)
    q, qd, qdd = random_task_states(limits, 20, rng)
    rows = limits.moving
    np.testing.assert_allclose(
        PayloadPlan(robot, rows, tool)(q, qd, qdd) @ PAYLOAD.toDynamicParameters(),
        PayloadPlan(robot, rows, joint)(q, qd, qdd) @ by_hand,
        rtol=0,
        atol=1e-11,
    )


def test_change_frame_is_pinocchios_se3_action_on_parameters():
    """T(jMf) pi equals pinocchio's se3Action of the inertia, for a random placement."""
    placement = pin.SE3.Random()
    np.testing.assert_allclose(
        change_frame(placement.rotation, placement.translation) @ PAYLOAD.toDynamicParameters(),
        placement.act(PAYLOAD).toDynamicParameters(),
        rtol=0,
        atol=1e-12,
    )


def test_unknown_payload_frame_lists_the_frames():
    """A typo in --payload-frame names the URDF's frames."""
    robot, _ = robot_and_limits("co605")
    with pytest.raises(
        UnknownChoiceError,
        match=r"unknown payload frame 'flang' \(did you mean 'flange'\?\); valid: .*flange.*joint6",
    ):
        payload_frame(robot, "flang")


# --- excit optimize --model payload ------------------------------------------------------

import csv  # noqa: E402
import itertools  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402

from typer.testing import CliRunner  # noqa: E402

from excit_cli.cli.app import app  # noqa: E402

runner = CliRunner()
PAPER_PAYLOAD = ["--model", "payload", "--population", "6", "--iterations", "2", "--no-plots"]


def _rows(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_table_xiii_payload_run_holds_joints_1_and_2_still(tmp_path):
    """co605 payload (Table XIII): joints 1, 2 never move; 10 parameters; feasible."""
    result = runner.invoke(app, ["optimize", *PAPER_PAYLOAD, "--out", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["model"] == "payload" and report["payload_frame"] == "joint6"
    assert report["n_base"] == 10 and report["feasible"] and report["evaluations"] == 30
    assert report["inputs"]["limits"]["path"].endswith("co605_payload.yaml")
    rows = _rows(tmp_path / "trajectory.csv")
    for joint, degrees in (("joint1", 82.0), ("joint2", -107.0)):
        assert {float(r[f"q_{joint}"]) for r in rows} == {math.radians(degrees)}
        assert {float(r[f"qd_{joint}"]) for r in rows} == {0.0}
    assert {r["joint"] for r in _rows(tmp_path / "margins.csv")} == {
        "joint3",
        "joint4",
        "joint5",
        "joint6",
    }


def test_a_budget_smaller_than_one_iteration_still_returns_a_feasible_trajectory(tmp_path):
    """--time-budget 1e-6 stops after the first evaluation, with a feasible answer."""
    result = runner.invoke(
        app, ["optimize", *PAPER_PAYLOAD, "--time-budget", "1e-6", "--out", str(tmp_path), "--json"]
    )
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["feasible"] and report["stopped_early"] and report["evaluations"] == 1
    assert report["settings"]["time_budget"] == 1e-6


def test_approach_and_retreat_start_and_end_at_rest_within_the_limits(tmp_path):
    """approach.csv goes from --from-pose to q(0), retreat.csv back, rest to rest, in bounds."""
    from excit_cli.dynamics.robot import load_robot
    from excit_cli.files.limits import load_limits
    from tests.conftest import ROOT

    pose = "82,-107,170,30,-20,100"
    result = runner.invoke(
        app,
        [
            "optimize",
            *PAPER_PAYLOAD,
            "--from-pose",
            pose,
            "--output-period",
            "0.002",
            "--out",
            str(tmp_path),
            "--json",
        ],
    )
    assert result.exit_code == 0, result.stderr
    robot = load_robot(ROOT / "robots" / "co605.urdf")
    limits = load_limits(ROOT / "configs" / "co605_payload.yaml", robot)
    start = [float(v) for v in _rows(tmp_path / "trajectory.csv")[0].values()]
    pose_si = [math.radians(float(v)) for v in pose.split(",")]
    for name, first, last in (("approach.csv", pose_si, None), ("retreat.csv", None, pose_si)):
        rows = _rows(tmp_path / name)
        table = [[float(v) for v in r.values()] for r in rows]
        for k in range(robot.n_joints):
            q = [row[1 + 3 * k] for row in table]
            qd = [row[2 + 3 * k] for row in table]
            qdd = [row[3 + 3 * k] for row in table]
            assert qd[0] == qd[-1] == 0.0 and abs(qdd[0]) < 1e-12 and abs(qdd[-1]) < 1e-12
            if first is not None:
                assert q[0] == pytest.approx(first[k], abs=1e-12)
                assert q[-1] == pytest.approx(start[1 + 3 * k], abs=1e-12)
            else:
                assert q[0] == pytest.approx(start[1 + 3 * k], abs=1e-12)
                assert q[-1] == pytest.approx(last[k], abs=1e-12)
            if not limits.fixed[k]:
                assert limits.q_min[k] - 1e-12 <= min(q) and max(q) <= limits.q_max[k] + 1e-12
                assert max(map(abs, qd)) <= limits.qd_max[k] * (1 + 1e-9)
                assert max(map(abs, qdd)) <= limits.qdd_max[k] * (1 + 1e-9)
            t = [row[0] for row in table]
            assert all(abs(b - a - 0.002) < 1e-12 for a, b in itertools.pairwise(t))


def test_from_pose_with_a_fixed_joint_elsewhere_is_refused_before_the_search(tmp_path):
    """The limits hold joint1 at 82 deg: a pose with joint1 at 0 says to move it first."""
    out = tmp_path / "out"
    result = runner.invoke(
        app, ["optimize", *PAPER_PAYLOAD, "--from-pose", "0,-107,180,0,0,0", "--out", str(out)]
    )
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: --from-pose: joint1 is at 0 deg but the limits hold "
        "it fixed at 82 deg; move it there first"
    )
    assert not out.exists()


def test_dry_run_is_the_same_path_slower_with_its_own_margins(tmp_path):
    """--dry-run-scale 4: same positions at 4x the time, velocities / 4, accelerations / 16."""
    result = runner.invoke(
        app, ["optimize", *PAPER_PAYLOAD, "--dry-run-scale", "4", "--out", str(tmp_path), "--json"]
    )
    assert result.exit_code == 0, result.stderr
    fast = _rows(tmp_path / "trajectory.csv")
    slow = _rows(tmp_path / "dry_run.csv")
    assert len(slow) == 4 * len(fast)
    for j in (1, 100, 400):
        assert float(slow[4 * j]["q_joint4"]) == pytest.approx(
            float(fast[j]["q_joint4"]), abs=1e-12
        )
        assert float(slow[4 * j]["qd_joint4"]) == pytest.approx(
            float(fast[j]["qd_joint4"]) / 4, abs=1e-12
        )
        assert float(slow[4 * j]["qdd_joint4"]) == pytest.approx(
            float(fast[j]["qdd_joint4"]) / 16, abs=1e-12
        )
    from tests.test_cli import _margins_non_negative

    (tmp_path / "slow").mkdir()
    (tmp_path / "slow" / "margins.csv").write_text((tmp_path / "dry_run_margins.csv").read_text())
    _margins_non_negative(tmp_path / "slow")


def test_column_normalised_score_keeps_the_plain_cond_in_the_report(tmp_path):
    """--normalize-columns scores unit-norm columns; report's cond is plain cond(H_b)."""
    from excit_cli.excitation.criteria import condition_number
    from excit_cli.excitation.problem import ExcitationSettings, build_problem
    from excit_cli.excitation.tlbo import TLBOSettings, solve

    robot, _ = robot_and_limits("co605")
    from excit_cli.inputs import resolve_inputs

    robot, limits = resolve_inputs("co605", None, None, "payload")
    problem = build_problem(
        robot, limits, ExcitationSettings(model="payload", normalize_columns=True)
    )
    result = solve(problem, TLBOSettings(4, 1), seed=3)
    h = problem.observation_matrix(result.coefficients)
    assert result.cond == pytest.approx(condition_number(h), rel=1e-12)
    assert result.value == pytest.approx(condition_number(h / np.linalg.norm(h, axis=0)), rel=1e-12)
    assert result.value != pytest.approx(result.cond, rel=1e-3)


def test_a_rerun_leaves_no_stale_moves_of_an_older_trajectory(tmp_path):
    """approach/retreat/dry-run files of an earlier run are removed when a run writes none."""
    first = runner.invoke(
        app,
        [
            "optimize",
            *PAPER_PAYLOAD,
            "--seed",
            "1",
            "--from-pose",
            "82,-107,180,0,0,0",
            "--dry-run-scale",
            "2",
            "--out",
            str(tmp_path),
        ],
    )
    assert first.exit_code == 0 and (tmp_path / "approach.csv").is_file()
    second = runner.invoke(app, ["optimize", *PAPER_PAYLOAD, "--seed", "7", "--out", str(tmp_path)])
    assert second.exit_code == 0
    for name in ("approach.csv", "retreat.csv", "dry_run.csv", "dry_run_margins.csv"):
        assert not (tmp_path / name).exists(), name


def test_approach_and_retreat_respect_the_safety_margin(tmp_path):
    """With --margin 0.2 the moves stay within 80 % of the velocity and acceleration bounds."""
    from excit_cli.inputs import resolve_inputs

    _, limits = resolve_inputs("co605", None, None, "payload")
    result = runner.invoke(
        app,
        [
            "optimize",
            *PAPER_PAYLOAD,
            "--margin",
            "0.2",
            "--from-pose",
            "82,-107,165,160,-110,-160",
            "--output-period",
            "0.001",
            "--out",
            str(tmp_path),
        ],
    )
    assert result.exit_code == 0, result.stderr
    rows = _rows(tmp_path / "approach.csv")
    for k, joint in enumerate(limits.joint_names):
        if limits.fixed[k]:
            continue
        qd = max(abs(float(r[f"qd_{joint}"])) for r in rows)
        qdd = max(abs(float(r[f"qdd_{joint}"])) for r in rows)
        assert qd <= 0.8 * limits.qd_max[k] * (1 + 1e-9)
        assert qdd <= 0.8 * limits.qdd_max[k] * (1 + 1e-9)
