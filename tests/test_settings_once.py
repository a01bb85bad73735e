"""Settings given once, for export and calibrate: the run record and --config fill them in."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from excit_cli.cli.app import app
from tests.test_run_record import SMALL, Z1, Z1_LIMITS

runner = CliRunner()
PAYLOAD = ["--payload-mass", "0.5", "--payload-com", "0,0.02,0"]  # [kg], [m] in gripperMover


@pytest.fixture(scope="module")
def z1(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A Z1 payload run (gripper held, payload on gripperMover) and its simulated logs.

    loaded.csv carries PAYLOAD, unloaded.csv nothing; 250 Hz, 3 periods, no noise, logged
    values = torques (gains 1).
    """
    folder = tmp_path_factory.mktemp("z1")
    (folder / "z1.yaml").write_text(Z1_LIMITS)
    args = ["optimize", *SMALL, "--urdf", str(Z1), "--limits", str(folder / "z1.yaml")]
    args += ["--hold", "jointGripper=0", "--model", "payload", "--payload-frame", "gripperMover"]
    result = runner.invoke(app, [*args, "--out", str(folder / "out")])
    assert result.exit_code == 0, result.output
    coefficients = str(folder / "out" / "coefficients.yaml")
    simulate = ["simulate", "--coefficients", coefficients, "--rate", "250", "--periods", "3"]
    for name, payload in (("loaded", PAYLOAD), ("unloaded", [])):
        result = runner.invoke(app, [*simulate, "--out", str(folder / f"{name}.csv"), *payload])
        assert result.exit_code == 0, result.output
    return folder


def _edited_urdf(folder: Path) -> Path:
    """The Z1's URDF with one effort limit changed (same dynamics, another sha256)."""
    edited = folder / "z1.urdf"
    edited.write_text(Z1.read_text().replace('effort="30.0"', 'effort="31.0"', 1))
    return edited


def _cell(folder: Path, text: str) -> Path:
    path = folder / "cell.yaml"
    path.write_text("schema: excit.cell/1\n" + text)
    return path


def _calibrate(z1: Path, out: Path, *extra: str) -> tuple[str, dict]:
    """calibrate loaded.csv against unloaded.csv on 0.5 kg: its stderr and report."""
    args = ["calibrate", str(z1 / "loaded.csv"), "--unloaded-log", str(z1 / "unloaded.csv")]
    args += ["--payload-mass", "0.5", "--out", str(out), "--json", "--no-plots", *extra]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return result.stderr, json.loads(result.stdout)


UNDETERMINED = (
    "warning: the data do not determine the gain of jointGripper (std above 5 %, or the joint "
    "does not move or carry the payload): kept the nominal value\n"
)


def test_export_of_a_held_joint_run_needs_neither_urdf_nor_limits_nor_hold(z1, tmp_path):
    """export takes the URDF, limits, model and hold from the record and says so on one line."""
    coefficients = z1 / "out" / "coefficients.yaml"
    out = tmp_path / "trajectory.yaml"
    result = runner.invoke(
        app, ["export", str(coefficients), "--format", "ros2-yaml", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert result.stderr == (
        f"settings from {coefficients}: urdf {Z1.resolve()}, limits {(z1 / 'z1.yaml').resolve()}, "
        "model payload, hold jointGripper=0.0\n"
    )
    # libyaml's safe loader: the same data as safe_load, read 10x faster (a whole trajectory)
    message = yaml.load(out.read_text(), Loader=yaml.CSafeLoader)
    assert message["joint_names"][-1] == "jointGripper"


def test_export_uses_the_limits_given_on_the_command_line_not_the_records(z1, tmp_path):
    """1 deg/s limits on the command line refuse the trajectory: they, not the record's, apply."""
    slow = tmp_path / "slow.yaml"
    slow.write_text(Z1_LIMITS.replace("velocity: 150", "velocity: 1"))
    coefficients = z1 / "out" / "coefficients.yaml"
    args = ["export", str(coefficients), "--format", "ros2-yaml", "--out", str(tmp_path / "t.yaml")]
    result = runner.invoke(app, [*args, "--limits", str(slow)])
    assert result.exit_code == 2
    note, warning, error = result.stderr.splitlines()
    assert note == (
        f"settings from {coefficients}: urdf {Z1.resolve()}, model payload, hold jointGripper=0.0"
    )
    assert warning.startswith(f"warning: {slow}: this limits file differs from the one ")
    assert error.startswith(f"error: {coefficients}: the trajectory violates its limits (joint")
    assert not (tmp_path / "t.yaml").exists()


def test_export_takes_urdf_limits_and_hold_from_a_cell_config(z1, tmp_path):
    """A coefficients file without a record exports with --config alone."""
    text = (z1 / "out" / "coefficients.yaml").read_text()
    old = tmp_path / "old.yaml"
    old.write_text(text[: text.index("run:")])
    limits = z1 / "z1.yaml"
    cell = _cell(tmp_path, f"urdf: {Z1}\nlimits: {limits}\nhold: {{jointGripper: 0}}\n")
    out = tmp_path / "trajectory.yaml"
    args = ["export", str(old), "--format", "ros2-yaml", "--out", str(out), "--config", str(cell)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert result.stderr == (
        f"settings from {cell}: urdf {Z1}, limits {limits}, hold jointGripper=0.0\n"
    )
    assert out.is_file()


def test_export_warns_of_a_urdf_that_differs_from_the_recorded_one(z1, tmp_path):
    """The URDF's sha256 is compared with the recorded one; the export still runs."""
    edited = _edited_urdf(tmp_path)
    coefficients = z1 / "out" / "coefficients.yaml"
    out = tmp_path / "t.yaml"
    args = ["export", str(coefficients), "--format", "ros2-yaml", "--out", str(out)]
    result = runner.invoke(app, [*args, "--urdf", str(edited)])
    assert result.exit_code == 0, result.output
    sha = yaml.safe_load(coefficients.read_text())["run"]["urdf"]["sha256"]
    assert (
        f"warning: {edited}: this URDF differs from the one {coefficients} was optimised for "
        f"(sha256 {sha[:12]}...); the trajectory may not fit this robot"
    ) in " ".join(result.stderr.split())


def test_calibrate_takes_the_robot_and_payload_frame_from_the_record(z1, tmp_path):
    """The 20 mm com offset in gripperMover is found there, the gains at 1, no --urdf given."""
    coefficients = z1 / "out" / "coefficients.yaml"
    stderr, report = _calibrate(z1, tmp_path / "cal", "--coefficients", str(coefficients))
    assert stderr == (
        f"settings from {coefficients}: urdf {Z1.resolve()}, payload frame gripperMover\n"
        + UNDETERMINED
    )
    assert report["payload"]["com"] == pytest.approx([0.0, 0.02, 0.0], abs=1e-9)
    assert list(report["torque_scale"].values()) == pytest.approx([1.0] * 7, rel=1e-9)


def test_a_payload_frame_given_to_calibrate_wins_over_the_record(z1, tmp_path):
    """--payload-frame link06: the com comes out in link06 (0.1 m behind gripperMover)."""
    coefficients = z1 / "out" / "coefficients.yaml"
    args = ["--coefficients", str(coefficients), "--payload-frame", "link06"]
    stderr, report = _calibrate(z1, tmp_path / "cal", *args)
    assert stderr == f"settings from {coefficients}: urdf {Z1.resolve()}\n" + UNDETERMINED
    assert report["payload"]["com"] == pytest.approx([0.1, 0.02, 0.0], abs=1e-9)


def test_calibrate_takes_urdf_frame_and_nominal_gains_from_a_cell_config(z1, tmp_path):
    """Nominal gains 0.5 from the cell: the moving joints' gains still come out at 1 (the
    nominal does not compound), the held gripper keeps the cell's 0.5."""
    cell = _cell(tmp_path, f"urdf: {Z1}\npayload_frame: gripperMover\n")
    cell.write_text(cell.read_text() + "log: {torque_scale: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]}\n")
    coefficients = z1 / "out" / "coefficients.yaml"
    args = ["--config", str(cell), "--coefficients", str(coefficients)]
    stderr, report = _calibrate(z1, tmp_path / "cal", *args)
    assert stderr == (
        f"settings from {cell}: urdf {Z1}, payload frame gripperMover, torque scale "
        + ",".join(["0.5"] * 7)
        + "\n"
        + UNDETERMINED
    )
    assert list(report["torque_scale"].values()) == pytest.approx([1.0] * 6 + [0.5], rel=1e-9)
    assert report["payload"]["com"] == pytest.approx([0.0, 0.02, 0.0], abs=1e-9)


def test_calibrate_warns_of_a_urdf_that_differs_from_the_recorded_one(z1, tmp_path):
    """--urdf of an edited copy with --coefficients: the sha256 warning, then the calibration."""
    edited = _edited_urdf(tmp_path)
    coefficients = z1 / "out" / "coefficients.yaml"
    args = ["--coefficients", str(coefficients), "--urdf", str(edited)]
    stderr, _ = _calibrate(z1, tmp_path / "cal", *args)
    sha = yaml.safe_load(coefficients.read_text())["run"]["urdf"]["sha256"]
    assert (
        f"warning: {edited}: this URDF differs from the one {coefficients} was optimised for "
        f"(sha256 {sha[:12]}...); the trajectory may not fit this robot"
    ) in " ".join(stderr.split())
