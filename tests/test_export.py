"""excit export: the JointTrajectory YAML and bag, and the URScript program, against the CSVs."""

from __future__ import annotations

import re
from decimal import Decimal
from functools import cache
from pathlib import Path

import numpy as np
import yaml
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.files.outputs import coefficients_yaml, motion_csv, trajectory_csv
from excit_cli.formats.urscript import GAIN_RANGE, LOOKAHEAD_RANGE, MAX_LINE
from excit_cli.inputs import resolve_inputs
from excit_cli.trajectory.fourier import FourierCoefficients
from excit_cli.trajectory.moves import rest_to_rest
from tests.urscript_eval import run_program

runner = CliRunner()
SEED = 7
FROM_POSE_DEG = "10,-80,100,-20,30,5"  # ur5 limits are in deg


@cache
def _ur5() -> tuple[object, object, FourierCoefficients]:
    """ur5 and a feasible trajectory: Algorithm 1 applied to a seeded random vector."""
    robot, limits = resolve_inputs("ur5", None, None)
    problem = build_problem(robot, limits, ExcitationSettings())
    x = np.random.default_rng(SEED).uniform(-3, 3, problem.n_vars)
    return robot, limits, problem.decode(problem.correct(x))


def _files(tmp_path: Path, dt: float) -> Path:
    """coefficients.yaml and the CSVs optimize writes beside it (approach/retreat included)."""
    _, limits, coeffs = _ur5()
    names = limits.joint_names
    (tmp_path / "coefficients.yaml").write_text(coefficients_yaml(coeffs, limits))
    (tmp_path / "trajectory.csv").write_text(trajectory_csv(coeffs, names, dt, 1))
    pose = np.radians([float(v) for v in FROM_POSE_DEG.split(",")])
    start = coeffs.position()(0.0)
    for name, (a, b) in {"approach": (pose, start), "retreat": (start, pose)}.items():
        move = rest_to_rest(a, b, limits, dt)
        (tmp_path / f"{name}.csv").write_text(motion_csv(*move.samples(dt), names, dt))
    return tmp_path / "coefficients.yaml"


def _message(path: Path) -> dict:
    """The YAML read back by libyaml's safe loader (YAML 1.1, as PyYAML's safe_load)."""
    return yaml.load(path.read_text(), Loader=yaml.CSafeLoader)


def _csv(path: Path) -> tuple[list[str], np.ndarray, list[str]]:
    """Header, values and the t column's text of a trajectory.csv-format file."""
    lines = path.read_text().splitlines()
    rows = [line.split(",") for line in lines[1:]]
    return lines[0].split(","), np.array(rows, dtype=float), [r[0] for r in rows]


def _export(coefficients: Path, fmt: str, out: Path, *extra: str) -> None:
    result = runner.invoke(
        app,
        ["export", str(coefficients), "--robot", "ur5", "--format", fmt, "--out", str(out), *extra],
    )
    assert result.exit_code == 0, result.stderr


def _expected(tmp_path: Path) -> tuple[np.ndarray, int, int]:
    """Rows (t, then q, qd, qdd per joint) of approach[:-1] + trajectory + retreat.

    Returns:
        (the rows, the approach's row count, the trajectory's row count).
    """
    _, approach, _ = _csv(tmp_path / "approach.csv")
    _, trajectory, _ = _csv(tmp_path / "trajectory.csv")
    _, retreat, _ = _csv(tmp_path / "retreat.csv")
    return np.vstack([approach[:-1], trajectory, retreat]), len(approach) - 1, len(trajectory)


def test_the_joint_trajectory_yaml_reads_back_as_trajectory_csv_at_every_point(tmp_path):
    """Every point's positions, velocities, accelerations equal the CSV's; time is exact."""
    coefficients = _files(tmp_path, 0.008)
    _export(coefficients, "ros2-yaml", tmp_path / "t.yaml")
    message = _message(tmp_path / "t.yaml")
    robot = _ur5()[0]
    assert message["joint_names"] == list(robot.joint_names)
    assert message["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    header, table, t_text = _csv(tmp_path / "trajectory.csv")
    points = message["points"]
    assert len(points) == len(table) + 1  # the closing point: q(0) at rest, t = T
    for r, point in enumerate(points[:-1]):
        for key, prefix in (("positions", "q"), ("velocities", "qd"), ("accelerations", "qdd")):
            columns = [header.index(f"{prefix}_{j}") for j in robot.joint_names]
            assert point[key] == list(table[r, columns]), (r, key)
        stamp = point["time_from_start"]
        assert stamp["sec"] * 10**9 + stamp["nanosec"] == Decimal(t_text[r]) * 10**9
    assert points[-1]["positions"] == points[0]["positions"]
    assert points[-1]["time_from_start"] == {"sec": 6, "nanosec": 0}


def test_the_yaml_with_from_pose_is_approach_trajectory_retreat_on_one_clock(tmp_path):
    """With --from-pose the points are approach.csv (less its end), trajectory.csv, retreat.csv."""
    coefficients = _files(tmp_path, 0.02)
    _export(
        coefficients, "ros2-yaml", tmp_path / "t.yaml",
        "--from-pose", FROM_POSE_DEG, "--output-period", "0.02",
    )  # fmt: skip
    points = _message(tmp_path / "t.yaml")["points"]
    expected, n_approach, _ = _expected(tmp_path)
    q = np.array([p["positions"] for p in points])
    assert q.shape == (len(expected), 6)
    np.testing.assert_array_equal(q, expected[:, 1::3])
    ns = [p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"] for p in points]
    assert ns == [20_000_000 * n for n in range(len(points))]
    np.testing.assert_allclose(q[0], np.radians([10, -80, 100, -20, 30, 5]), rtol=0, atol=1e-15)
    assert n_approach > 0


def test_the_bag_holds_the_yaml_message_in_either_storage(tmp_path):
    """--format ros2-bag (sqlite3, mcap) holds one JointTrajectory equal to the YAML's points."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    coefficients = _files(tmp_path, 0.008)
    _export(coefficients, "ros2-yaml", tmp_path / "t.yaml")
    points = _message(tmp_path / "t.yaml")["points"]
    store = get_typestore(Stores.ROS2_HUMBLE)
    for storage in ("sqlite3", "mcap"):
        bag = tmp_path / f"bag-{storage}"
        _export(coefficients, "ros2-bag", bag, "--storage", storage, "--topic", "/jtc")
        with Reader(bag) as reader:
            (connection,) = reader.connections
            assert (connection.topic, connection.msgtype) == (
                "/jtc",
                "trajectory_msgs/msg/JointTrajectory",
            )
            ((_, _, raw),) = list(reader.messages())
        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert (meta["storage_identifier"], meta["version"]) == (storage, 8)
        message = store.deserialize_cdr(raw, connection.msgtype)
        assert list(message.joint_names) == list(_ur5()[0].joint_names)
        assert len(message.points) == len(points)
        for got, want in zip(message.points, points, strict=True):
            assert list(got.positions) == want["positions"]
            assert list(got.velocities) == want["velocities"]
            assert list(got.accelerations) == want["accelerations"]
            stamp = want["time_from_start"]
            assert (got.time_from_start.sec, got.time_from_start.nanosec) == (
                stamp["sec"],
                stamp["nanosec"],
            )


def test_the_urscript_plays_the_csvs_at_the_servo_period(tmp_path):
    """The script's own expressions, evaluated, give approach, trajectory, retreat to 1e-12."""
    coefficients = _files(tmp_path, 0.002)
    _export(coefficients, "urscript", tmp_path / "p.script", "--from-pose", FROM_POSE_DEG)
    script = (tmp_path / "p.script").read_text()
    expected, n_approach, n_trajectory = _expected(tmp_path)
    machine = run_program(script, list(expected[0, 1::3]))
    targets = np.array([q for q, _ in machine.servoj])
    assert machine.popups == []
    assert targets.shape == (len(expected), 6)
    np.testing.assert_allclose(targets, expected[:, 1::3], rtol=0, atol=1e-12)
    pose = np.radians([10, -80, 100, -20, 30, 5])
    np.testing.assert_allclose(targets[0], pose, rtol=0, atol=1e-15)  # approach starts there
    np.testing.assert_allclose(targets[-1], pose, rtol=0, atol=1e-15)  # retreat ends there
    start = _ur5()[2].position()(0.0)
    np.testing.assert_allclose(targets[n_approach], start, rtol=0, atol=1e-15)
    np.testing.assert_allclose(targets[n_approach + n_trajectory], start, rtol=0, atol=1e-12)
    assert {kw["t"] for _, kw in machine.servoj} == {0.002}


def test_the_urscript_halts_when_the_robot_is_off_the_start_pose(tmp_path):
    """A robot 0.02 rad away from the first target gets the popup and no servoj at all."""
    coefficients = _files(tmp_path, 0.002)
    _export(coefficients, "urscript", tmp_path / "p.script")
    start = list(_ur5()[2].position()(0.0))
    start[2] += 0.02
    machine = run_program((tmp_path / "p.script").read_text(), start)
    assert machine.popups == ["excit: q2 is off the start pose"]
    assert machine.servoj == []


def test_the_urscript_keeps_urscript_syntax_rules(tmp_path):
    """def/end blocks, 2-space indentation, line length, plain numbers, servoj arguments."""
    coefficients = _files(tmp_path, 0.002)
    _export(
        coefficients, "urscript", tmp_path / "p.script",
        "--from-pose", FROM_POSE_DEG, "--lookahead-time", "0.05", "--gain", "500",
    )  # fmt: skip
    lines = (tmp_path / "p.script").read_text().split("\n")
    assert lines[-1] == ""  # ends with a line end
    lines = lines[:-1]
    assert lines[0] == "def excit_trajectory():" and lines[-1] == "end"
    depth = 0
    for number, line in enumerate(lines, start=1):
        assert line.isascii() and "\t" not in line and line == line.rstrip(), number
        assert len(line) <= MAX_LINE, number
        text = line.strip()
        if text == "end":
            depth -= 1
        assert line == "  " * depth + text, f"line {number}: indentation"
        if re.match(r"(def|while|if) .*:$", text):
            depth += 1
        if text.startswith("#"):
            continue
        code = re.sub(r'"[^"]*"', '""', text)
        assert not re.search(r"\d[eE][-+]?\d|\binf\b|\bnan\b", code), f"line {number}: {text}"
        for token in re.findall(r"(?<![\w.])\d[\w.]*", code):
            assert re.fullmatch(r"\d+(\.\d+)?", token), f"line {number}: {token}"
    assert depth == 0
    servos = [line for line in lines if "servoj(" in line]
    assert len(servos) == 3
    for line in servos:
        args = dict(re.findall(r"(\w+)=([\d.]+)", line))
        assert float(args["t"]) == 0.002
        assert LOOKAHEAD_RANGE[0] <= float(args["lookahead_time"]) <= LOOKAHEAD_RANGE[1]
        assert GAIN_RANGE[0] <= float(args["gain"]) <= GAIN_RANGE[1]
        assert (args["lookahead_time"], args["gain"]) == ("0.05", "500.0")


def test_export_refuses_bad_options_in_one_line(tmp_path):
    """Unknown format, bad servoj arguments, a bag folder that exists: exit 2, nothing written."""
    coefficients = _files(tmp_path, 0.008)
    (tmp_path / "bag").mkdir()
    cases = [
        (["--format", "json", "--out", "x"], "error: unknown format 'json'; valid: ros2-bag, "
         "ros2-yaml, urscript"),
        (["--format", "urscript", "--out", "x", "--gain", "50"],
         "error: --gain must be in [100, 2000], got 50"),
        (["--format", "ros2-bag", "--out", str(tmp_path / "bag")],
         f"error: {tmp_path / 'bag'} exists; a bag folder is never overwritten: remove it first"),
        (["--format", "ros2-yaml", "--out", "x", "--output-period", "1.5e-10"],
         "error: --output-period 1.5e-10 s is not a positive whole number of nanoseconds; ROS 2 "
         "durations count whole nanoseconds"),
        (["--format", "ros2-yaml", "--out", "x", "--storage", "mcap"],
         "error: --topic and --storage are for --format ros2-bag"),
    ]  # fmt: skip
    for args, message in cases:
        result = runner.invoke(app, ["export", str(coefficients), "--robot", "ur5", *args])
        assert result.exit_code == 2, (args, result.stderr)
        assert " ".join(result.stderr.split()) == message
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "approach.csv", "bag", "coefficients.yaml", "retreat.csv", "trajectory.csv"
    ]  # fmt: skip


def test_export_refuses_a_trajectory_outside_its_limits(tmp_path):
    """Coefficients scaled 3x break the velocity bound: refused, pointing to excit check."""
    _, limits, coeffs = _ur5()
    fast = FourierCoefficients(
        coeffs.a * 3, coeffs.b * 3, coeffs.q0, coeffs.qd0 * 3, coeffs.qdd0 * 3, coeffs.period
    )
    (tmp_path / "c.yaml").write_text(coefficients_yaml(fast, limits))
    result = runner.invoke(
        app, ["export", str(tmp_path / "c.yaml"), "--format", "ros2-yaml", "--out",
              str(tmp_path / "t.yaml"), "--robot", "ur5"],
    )  # fmt: skip
    assert result.exit_code == 2
    message = " ".join(result.stderr.split())
    assert message.startswith(f"error: {tmp_path / 'c.yaml'}: the trajectory violates its limits (")
    assert message.endswith("); see excit check; nothing exported")
    assert not (tmp_path / "t.yaml").exists()
