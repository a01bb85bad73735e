"""Bags, moves and exports in bounded memory (issue 26, items 6 and 10): the ros2-bag message
filled by numpy is rosbags' serialisation to the byte, approach.csv written in blocks is the text
written whole, the row count refused before sampling is the playback's, a bag read into arrays
sized by its metadata holds every message even when the metadata undercounts, and a JointState
naming a joint twice is refused. (Peak memory is measured in benchmarks/memory.py, not here.)"""

from __future__ import annotations

import dataclasses
import io
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.files.outputs import coefficients_yaml, motion_csv, write_move_csv
from excit_cli.formats.playback import build_playback
from excit_cli.formats.ros2_bag import JOINT_STATE, TRAJECTORY, message_bytes, trajectory_cdr
from excit_cli.formats.ros2_bag_log import read_joint_states
from excit_cli.inputs import resolve_inputs
from excit_cli.trajectory.moves import rest_to_rest

runner = CliRunner()
SEED = 5


@cache
def _scara4():
    """scara4, its limits and a feasible trajectory (Algorithm 1 on a seeded random vector)."""
    robot, limits = resolve_inputs("scara4", None, None)
    problem = build_problem(robot, limits, ExcitationSettings())
    x = np.random.default_rng(SEED).uniform(-3, 3, problem.n_vars)
    return robot, limits, problem.decode(problem.correct(x))


def _pose(limits):
    pose = 0.3 * limits.q_min + 0.7 * limits.q_max
    pose[limits.fixed] = limits.fixed_value[limits.fixed]
    return pose


def _rosbags_cdr(playback) -> bytes:
    """The JointTrajectory of ``playback`` serialised by rosbags, one point object a row."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    times = playback.time_ns()
    points = [
        types["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.ascontiguousarray(playback.q[:, r]),
            velocities=np.ascontiguousarray(playback.qd[:, r]),
            accelerations=np.ascontiguousarray(playback.qdd[:, r]),
            effort=np.zeros(0),
            time_from_start=types["builtin_interfaces/msg/Duration"](
                sec=int(times[r] // 10**9), nanosec=int(times[r] % 10**9)
            ),
        )
        for r in range(playback.rows)
    ]
    stamp = types["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
    message = types[TRAJECTORY](
        header=types["std_msgs/msg/Header"](stamp=stamp, frame_id=""),
        joint_names=list(playback.joint_names),
        points=points,
    )
    return bytes(store.serialize_cdr(message, TRAJECTORY))


# joint names whose lengths put the first point at 0 and at 4 mod 8; 1 to 3 points
@pytest.mark.parametrize("names", [("a",), ("ab", "c"), ("joint_1", "j2", "j3", "j4")])
@pytest.mark.parametrize("rows", [1, 2, 3])
def test_the_bag_message_is_byte_for_byte_what_rosbags_serialises(names, rows):
    """Both alignments of the first point, the uniform ones after it, and its predicted size."""
    _, limits, coeffs = _scara4()
    whole = build_playback(coeffs, limits, 0.008, 1, _pose(limits))
    n = len(names)
    playback = dataclasses.replace(
        whole,
        joint_names=names,
        q=whole.q[:n, 100 : 100 + rows],
        qd=whole.qd[:n, 100 : 100 + rows],
        qdd=whole.qdd[:n, 100 : 100 + rows],
    )
    data = trajectory_cdr(playback)
    assert bytes(data) == _rosbags_cdr(playback)
    assert len(data) == message_bytes(rows, names)


def test_a_whole_export_with_moves_is_byte_for_byte_what_rosbags_serialises():
    """scara4's approach, two cycles and retreat: 1871 points."""
    _, limits, coeffs = _scara4()
    playback = build_playback(coeffs, limits, 0.008, 2, _pose(limits))
    assert bytes(trajectory_cdr(playback)) == _rosbags_cdr(playback)


@pytest.mark.parametrize("moves", [False, True])
def test_the_rows_checked_before_sampling_are_the_playbacks(moves):
    """The format's size check sees the row count the playback then has."""
    _, limits, coeffs = _scara4()
    seen: list[int] = []
    pose = _pose(limits) if moves else None
    playback = build_playback(coeffs, limits, 0.008, 2, pose, check_rows_of=seen.append)
    assert seen == [playback.rows]


def test_a_move_written_in_blocks_is_the_text_written_whole():
    """approach.csv in blocks of 7 rows (the last one short) is motion_csv's text."""
    _, limits, coeffs = _scara4()
    move = rest_to_rest(_pose(limits), coeffs.position()(0.0), limits, 0.002)
    assert move.rows(0.002) % 7 != 0
    buf = io.StringIO()
    write_move_csv(buf, move, limits.joint_names, 0.002, block=7)
    assert buf.getvalue() == motion_csv(*move.samples(0.002), limits.joint_names, 0.002)


def _joint_states(path: Path, names: list[str], count: int) -> None:
    """``count`` JointState messages at 100 Hz naming ``names`` (values 0.1 k, effort 1)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    with Writer(path, version=8, storage_plugin=StoragePlugin.SQLITE3) as writer:
        topic = writer.add_connection("/joint_states", JOINT_STATE, typestore=store)
        for k in range(count):
            ns = 10**9 + k * 10**7
            stamp = types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            message = types[JOINT_STATE](
                header=types["std_msgs/msg/Header"](stamp=stamp, frame_id=""),
                name=names,
                position=np.full(len(names), 0.1 * k),
                velocity=np.zeros(len(names)),
                effort=np.ones(len(names)),
            )
            writer.write(topic, ns, store.serialize_cdr(message, JOINT_STATE))


def test_a_bag_whose_metadata_undercounts_its_messages_reads_every_one(tmp_path):
    """metadata.yaml says 1 message of 7: the arrays grow and hold all 7, in order."""
    bag = tmp_path / "bag"
    _joint_states(bag, ["j1", "j2"], 7)
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("message_count: 7", "message_count: 1"))
    samples = read_joint_states(bag, ("j2", "j1"), "/joint_states")
    t, q, tau, qd = samples.t, samples.q, samples.tau, samples.qd
    np.testing.assert_allclose(t, 0.01 * np.arange(7), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(q, np.repeat(0.1 * np.arange(7)[:, None], 2, axis=1))
    assert samples.optional == ("qd",) and np.all(tau == 1) and np.all(qd == 0)


def test_a_joint_state_naming_a_joint_twice_is_refused(tmp_path):
    """Which of the two values is the joint's cannot be known: exit 2, one line (a gripper
    name with a line break shown as its repr)."""
    robot, limits, coeffs = _scara4()
    (tmp_path / "c.yaml").write_text(coefficients_yaml(coeffs, limits))
    names = [*robot.joint_names, "grip\nper"]
    names.insert(1, names[2])
    _joint_states(tmp_path / "bag", names, 3)
    result = runner.invoke(
        app,
        ["identify", str(tmp_path / "bag"), "--coefficients", str(tmp_path / "c.yaml"),
         "--robot", "scara4", "--out", str(tmp_path / "out")],
    )  # fmt: skip
    assert result.exit_code == 2
    twice = names[1]
    assert result.stderr.strip() == (
        f"error: {tmp_path / 'bag'}: JointState message 1 names {twice} 2 times (it names "
        f"{', '.join(names[:-1])}, 'grip\\nper'); each joint must be named once"
    )
    assert not (tmp_path / "out").exists()
