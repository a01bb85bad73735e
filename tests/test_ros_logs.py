"""excit identify on a ROS 2 bag (sqlite3 and mcap) and on a UR RTDE recorder CSV."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.simulate import SimulatedLog, SimulationSettings, simulate_log
from excit_cli.dynamics.drives import load_drives
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.formats.log_reader import read_log
from excit_cli.inputs import resolve_inputs
from tests.conftest import ROOT

runner = CliRunner()
SEED = 11
NOISE = SimulationSettings(rate=125.0, periods=3, torque_noise=0.01, position_noise=1e-5, seed=2)
EPOCH_NS = 1_765_000_000 * 10**9 + 123_456_789  # header stamps of a wall clock
GAINS = (11.0, 12.5, 9.0, 4.0, 3.5, 2.0)  # [N m/A], the drives' torque constants


@cache
def _trajectory():
    """co605 and a feasible trajectory (Algorithm 1 on a seeded random vector)."""
    robot, limits = resolve_inputs("co605", None, None)
    problem = build_problem(robot, limits, ExcitationSettings())
    x = np.random.default_rng(SEED).uniform(-3, 3, problem.n_vars)
    return robot, limits, problem.decode(problem.correct(x))


@pytest.fixture(scope="module")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> tuple[SimulatedLog, Path, dict]:
    """A noisy simulated log as excit's CSV, its coefficients.yaml, the CSV's identification."""
    robot, limits, coeffs = _trajectory()
    folder = tmp_path_factory.mktemp("simulated")
    drives = load_drives(ROOT / "robots" / "co605.drives.yaml", robot.joint_names)
    sim = simulate_log(robot, coeffs, drives, NOISE, folder / "log.csv")
    (folder / "c.yaml").write_text(coefficients_yaml(coeffs, limits))
    want = _identify(folder / "log.csv", folder / "c.yaml", folder / "id-csv")
    return sim, folder / "c.yaml", want


def _write_bag(
    path: Path, sim: SimulatedLog, storage: str, drop: str | None = None, stamps: bool = True
) -> None:
    """The log as JointState messages: joints shuffled, a gripper joint, other publishers."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    names = [*_trajectory()[0].joint_names, "gripper"]
    order = [3, 0, 6, 5, 1, 2, 4]  # the bag's name order
    if drop is not None:
        order.remove(names.index(drop))
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=8, storage_plugin=plugin) as writer:
        states = writer.add_connection(
            "/arm/joint_states", "sensor_msgs/msg/JointState", typestore=store
        )
        finger = writer.add_connection(
            "/joint_states", "sensor_msgs/msg/JointState", typestore=store
        )
        for r in range(len(sim.t)):
            ns = EPOCH_NS + round(sim.t[r] * 1e9)
            sec, nanosec = divmod(ns, 10**9) if stamps else (0, 0)
            stamp = types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
            header = types["std_msgs/msg/Header"](stamp=stamp, frame_id="")
            values = [np.append(v[r], 0.5) for v in (sim.q, sim.qd_true, sim.tau)]
            msg = types["sensor_msgs/msg/JointState"](
                header=header,
                name=[names[k] for k in order],
                position=values[0][order],
                velocity=values[1][order],
                effort=values[2][order],
            )
            writer.write(states, ns, store.serialize_cdr(msg, msg.__msgtype__))
            if r % 50 == 0:  # a gripper's own publisher on the same topic: skipped
                other = types["sensor_msgs/msg/JointState"](
                    header=header, name=["gripper"], position=np.ones(1),
                    velocity=np.zeros(1), effort=np.zeros(1),
                )  # fmt: skip
                writer.write(states, ns, store.serialize_cdr(other, other.__msgtype__))
                writer.write(finger, ns, store.serialize_cdr(other, other.__msgtype__))


def _identify(log: Path, coefficients: Path, out: Path, *extra: str) -> dict:
    """excit identify (OLS: the reader is under test, not the estimator); its base parameters."""
    result = runner.invoke(
        app,
        ["identify", str(log), "--coefficients", str(coefficients), "--out", str(out),
         "--estimator", "ols", "--no-plots", *extra],
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    base = yaml.safe_load((out / "parameters.yaml").read_text())["base"]
    return {name: entry["value"] for name, entry in base.items()}


def _assert_same(got: dict, want: dict) -> None:
    assert got.keys() == want.keys()
    a, b = np.array(list(got.values())), np.array(list(want.values()))
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.max(np.abs(b)))


def test_a_bag_in_either_storage_identifies_as_the_csv_of_the_same_data(tmp_path, simulated):
    """sqlite3 folder and lone .mcap file: the CSV's identification to 1e-9."""
    sim, coefficients, want = simulated
    _write_bag(tmp_path / "bag-sqlite", sim, "sqlite3")
    _write_bag(tmp_path / "bag-mcap", sim, "mcap")
    (mcap,) = (tmp_path / "bag-mcap").glob("*.mcap")
    for name, bag in (("sqlite", tmp_path / "bag-sqlite"), ("mcap", mcap)):
        got = _identify(bag, coefficients, tmp_path / f"id-{name}", "--topic", "/arm/joint_states")
        _assert_same(got, want)


def _write_rtde(path: Path, sim, bom: str = "") -> None:
    """An RTDE recorder CSV of the simulated run (``bom``: text before the header)."""
    header = ["timestamp"] + [
        f"{field}_{k}"
        for field in ("actual_q", "actual_qd", "actual_current", "target_moment")
        for k in range(6)
    ] + ["runtime_state"]  # fmt: skip
    columns = [1234.5 + sim.t[:, None], sim.q, sim.qd_true, sim.tau / np.array(GAINS), sim.tau]
    table = np.hstack([*columns, np.full((len(sim.t), 1), 2.0)])
    with path.open("w", encoding="utf-8") as f:
        f.write(bom + " ".join(header) + "\n")
        np.savetxt(f, table, fmt="%.17g", delimiter=" ")


def test_an_rtde_recorder_csv_is_read_by_its_header_names(tmp_path, simulated):
    """Currents with --torque-scale, or target_moment without: the CSV's identification."""
    sim, coefficients, want = simulated
    _write_rtde(tmp_path / "rtde.csv", sim)
    scale = ",".join(map(str, GAINS))
    got = _identify(tmp_path / "rtde.csv", coefficients, tmp_path / "id-a", "--torque-scale", scale)
    _assert_same(got, want)
    names = _trajectory()[0].joint_names
    moments = read_log(tmp_path / "rtde.csv", names)  # no --torque-scale: target_moment
    np.testing.assert_array_equal(moments.tau, read_log(coefficients.parent / "log.csv", names).tau)
    np.testing.assert_array_equal(moments.qd, sim.qd_true)


def test_an_rtde_csv_with_a_byte_order_mark_reads_as_one_without(tmp_path, simulated):
    """A spreadsheet's UTF-8 BOM before "timestamp" hid the RTDE header ("missing column t")."""
    sim = simulated[0]
    _write_rtde(tmp_path / "plain.csv", sim)
    _write_rtde(tmp_path / "bom.csv", sim, bom="\ufeff")
    names = _trajectory()[0].joint_names
    got, want = read_log(tmp_path / "bom.csv", names), read_log(tmp_path / "plain.csv", names)
    np.testing.assert_array_equal(got.q, want.q)
    np.testing.assert_array_equal(got.tau, want.tau)


def _refused(args: list[str]) -> str:
    result = runner.invoke(app, ["identify", *args])
    assert result.exit_code == 2, result.stderr
    return " ".join(result.stderr.split())


def test_bad_bags_and_rtde_logs_are_refused_in_one_line(tmp_path, simulated):
    """Unknown topic, a joint missing from the messages, --columns on a bag, no torques."""
    sim, coefficients, _ = simulated
    short = SimulatedLog(*(getattr(sim, f)[:40] for f in SimulatedLog.__dataclass_fields__))
    _write_bag(tmp_path / "bag", short, "sqlite3")
    _write_bag(tmp_path / "no6", short, "mcap", drop="joint6")
    c = ["--coefficients", str(coefficients)]
    assert _refused([str(tmp_path / "bag"), *c, "--topic", "/js"]) == (
        f"error: {tmp_path / 'bag'}: no topic /js in the bag; its topics: /arm/joint_states "
        "(sensor_msgs/msg/JointState), /joint_states (sensor_msgs/msg/JointState) (choose with "
        "--topic)"
    )
    assert _refused([str(tmp_path / "no6"), *c, "--topic", "/arm/joint_states"]) == (
        f"error: {tmp_path / 'no6'}: JointState message 1 has no joint6 (it names joint4, joint1, "
        "gripper, joint2, joint3, joint5); every URDF joint must be in each message"
    )
    assert _refused([str(tmp_path / "bag"), *c]) == (  # the default topic has the gripper only
        f"error: {tmp_path / 'bag'}: 0 JointState message(s) on /joint_states name the URDF's "
        "joints (joint1, joint2, joint3, joint4, joint5, joint6); at least 2 are needed"
    )
    assert _refused([str(tmp_path / "bag"), *c, "--columns", "t=time"]) == (
        f"error: {tmp_path / 'bag'}: --columns is for CSV logs; a bag's joints are matched by name"
    )
    bad = tmp_path / "badmeta"
    bad.mkdir()
    (bad / "metadata.yaml").write_text("rosbag2_bagfile_information:\n  version: [1\n")
    (bad / "badmeta_0.db3").write_bytes(b"")
    result = runner.invoke(app, ["identify", str(bad), *c])
    assert result.exit_code == 2
    # rosbags' YAML error spans several lines; the message is one (soft-wrapped by the CLI)
    assert result.stderr.count("\n") == 1
    assert result.stderr.startswith(f"error: {bad}: cannot read the ROS 2 bag (ReaderError: ")
    names = " ".join(["timestamp", *(f"actual_q_{k}" for k in range(6))])
    (tmp_path / "r.csv").write_text(names + "\n" + "0 0 0 0 0 0 0\n")
    assert _refused([str(tmp_path / "r.csv"), *c]) == (
        f"error: {tmp_path / 'r.csv'}: the RTDE log has no target_moment_0..5 columns; record "
        "target_moment, or actual_current with --torque-scale k1,...,k6 [N m/A]"
    )


def test_a_bag_without_header_stamps_is_timed_by_its_receive_times(tmp_path, simulated):
    """Every stamp zero: t comes from the bag's receive times, from 0; joints by name."""
    sim = simulated[0]
    short = SimulatedLog(*(getattr(sim, f)[:40] for f in SimulatedLog.__dataclass_fields__))
    _write_bag(tmp_path / "bag", short, "mcap", stamps=False)
    names = _trajectory()[0].joint_names
    log = read_log(tmp_path / "bag", names, topic="/arm/joint_states")
    np.testing.assert_allclose(log.t, short.t, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(log.q, short.q)
    np.testing.assert_array_equal(log.tau, short.tau)
    np.testing.assert_array_equal(log.qd, short.qd_true)
