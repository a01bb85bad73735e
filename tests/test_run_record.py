"""Settings given once: coefficients.yaml records the run, and later commands take it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.files.resources import find_robot

runner = CliRunner()
SMALL = ["--population", "2", "--iterations", "1", "--no-plots"]
Z1 = Path(str(find_robot("ur5").urdf)).parents[2] / "z1_description/urdf/z1.urdf"
# Z1 arm bounds [deg, deg/s, deg/s^2] strictly inside its URDF; the gripper is left out.
Z1_LIMITS = """schema: excit.limits/1
units: deg
joints:
  joint1: {position: [-140, 140], velocity: 150, acceleration: 600}
  joint2: {position: [10, 160], velocity: 150, acceleration: 600}
  joint3: {position: [-160, -10], velocity: 150, acceleration: 600}
  joint4: {position: [-80, 80], velocity: 150, acceleration: 600}
  joint5: {position: [-70, 70], velocity: 150, acceleration: 600}
  joint6: {position: [-150, 150], velocity: 150, acceleration: 600}
"""


@pytest.fixture(scope="module")
def z1_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A Z1 payload run with the gripper held by --hold and the payload on gripperMover."""
    folder = tmp_path_factory.mktemp("z1")
    (folder / "z1.yaml").write_text(Z1_LIMITS)
    args = ["optimize", *SMALL, "--urdf", str(Z1), "--limits", str(folder / "z1.yaml")]
    args += ["--hold", "jointGripper=0", "--model", "payload", "--payload-frame", "gripperMover"]
    result = runner.invoke(app, [*args, "--out", str(folder / "out")])
    assert result.exit_code == 0, result.output
    return folder


def test_coefficients_record_the_urdf_limits_hold_model_and_payload_frame(z1_run):
    """The run section names the URDF and limits by absolute path and sha256."""
    run = yaml.safe_load((z1_run / "out" / "coefficients.yaml").read_text())["run"]
    assert run["robot"] is None
    assert run["urdf"]["path"] == str(Z1.resolve()) and len(run["urdf"]["sha256"]) == 64
    assert run["limits"]["path"] == str((z1_run / "z1.yaml").resolve())
    assert run["hold"] == {"jointGripper": 0.0}
    assert (run["model"], run["payload_frame"]) == ("payload", "gripperMover")


def test_check_of_a_held_joint_run_needs_neither_urdf_nor_limits_nor_hold(z1_run):
    """check takes the URDF, limits and --hold from the record and says so on one line."""
    result = runner.invoke(app, ["check", str(z1_run / "out" / "coefficients.yaml")])
    assert result.exit_code == 0, result.output
    assert result.stdout.strip().endswith("OK: every margin is non-negative")
    assert result.stderr == (
        f"settings from {z1_run / 'out' / 'coefficients.yaml'}: urdf {Z1.resolve()}, limits "
        f"{(z1_run / 'z1.yaml').resolve()}, hold jointGripper=0.0\n"
    )


def test_check_given_the_limits_still_takes_the_urdf_and_hold_from_the_record(z1_run):
    """The issue's call that forgot --urdf: checked against the Z1, not co605."""
    coefficients = z1_run / "out" / "coefficients.yaml"
    args = ["check", str(coefficients), "--limits", str(z1_run / "z1.yaml"), "--json"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "hold jointGripper=0.0" in result.stderr and "limits" not in result.stderr


def test_a_changed_urdf_is_a_warning_naming_the_file(z1_run, tmp_path):
    """The URDF's sha256 is compared with the recorded one."""
    edited = tmp_path / "z1.urdf"
    edited.write_text(Z1.read_text().replace('effort="30.0"', 'effort="31.0"', 1))
    args = ["check", str(z1_run / "out" / "coefficients.yaml"), "--urdf", str(edited)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    sha = yaml.safe_load((z1_run / "out" / "coefficients.yaml").read_text())["run"]["urdf"]
    assert (
        f"warning: {edited}: this URDF differs from the one {z1_run / 'out' / 'coefficients.yaml'}"
        f" was optimised for (sha256 {sha['sha256'][:12]}...); the trajectory may not fit this "
        "robot"
    ) in " ".join(result.stderr.split())


def test_simulate_and_identify_report_in_the_recorded_payload_frame(z1_run):
    """A 20 mm com offset in gripperMover is found there without --payload-frame."""
    coefficients = str(z1_run / "out" / "coefficients.yaml")
    log = str(z1_run / "loaded.csv")
    payload = ["--payload-mass", "0.5", "--payload-com", "0,0.02,0"]
    args = ["simulate", "--coefficients", coefficients, "--out", log, "--rate", "250", *payload]
    assert runner.invoke(app, [*args, "--periods", "3"]).exit_code == 0
    args = ["identify", log, "--coefficients", coefficients, "--out", str(z1_run / "id")]
    result = runner.invoke(app, [*args, "--json", "--no-plots"])
    assert result.exit_code == 0, result.output
    assert "model payload, payload frame gripperMover" in result.stderr
    found = yaml.safe_load((z1_run / "id" / "parameters.yaml").read_text())
    assert found["frame"] == "gripperMover"
    assert found["com"]["value"] == pytest.approx([0.0, 0.02, 0.0], abs=1e-4)  # 0.1 mm


def test_from_pose_needs_no_value_for_a_held_joint(tmp_path):
    """Six values for the Z1's six moving joints: the held gripper is at its value."""
    (tmp_path / "z1.yaml").write_text(Z1_LIMITS)
    args = ["optimize", *SMALL, "--urdf", str(Z1), "--limits", str(tmp_path / "z1.yaml")]
    args += ["--hold", "jointGripper=0", "--out", str(tmp_path / "out")]
    result = runner.invoke(app, [*args, "--from-pose", "0,80,-80,0,0,0"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out" / "approach.csv").is_file()
    result = runner.invoke(app, [*args, "--from-pose", "0,80,-80,0,0"])
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: --from-pose: expected 7 numbers (joint1, joint2, joint3, joint4, joint5, "
        "joint6, jointGripper), or 6 without the held jointGripper, got 5"
    )


def test_an_old_coefficients_file_without_a_record_still_checks(tmp_path):
    """A file written before the record: the options' defaults, no note."""
    result = runner.invoke(app, ["optimize", *SMALL, "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    path = tmp_path / "out" / "coefficients.yaml"
    text = path.read_text()
    path.write_text(text[: text.index("run:")])
    result = runner.invoke(app, ["check", str(path)])
    assert result.exit_code == 0, result.output
    assert result.stderr == ""


def test_a_limits_mismatch_of_the_default_robot_says_it_is_the_default(tmp_path):
    """Limits of another robot checked against co605 name co605 as the default."""
    (tmp_path / "z1.yaml").write_text(Z1_LIMITS.replace("joint6", "joint6x"))
    result = runner.invoke(app, ["optimize", "--limits", str(tmp_path / "z1.yaml")])
    assert result.exit_code == 2
    assert result.stderr.strip().endswith("(robot: co605 (the default); give --robot or --urdf)")


def test_a_malformed_run_record_is_one_line_naming_the_key(tmp_path):
    """A run section of the wrong shape is refused in one line, exit 2."""
    result = runner.invoke(app, ["optimize", *SMALL, "--out", str(tmp_path / "out")])
    path = tmp_path / "out" / "coefficients.yaml"
    path.write_text(path.read_text().replace("  hold: {}", "  hold: [1]"))
    result = runner.invoke(app, ["check", str(path)])
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {path}: run.hold: expected joint: value pairs, got [1]"


def test_another_robot_on_the_command_line_takes_none_of_the_records_limits(z1_run):
    """--robot co605 on a Z1 run: co605's own limits are used, not the recorded Z1 ones."""
    coefficients = z1_run / "out" / "coefficients.yaml"
    result = runner.invoke(app, ["check", str(coefficients), "--robot", "co605"])
    assert result.exit_code == 2
    assert result.output.splitlines()[-1] == (
        f"error: {coefficients}: unknown joint(s) jointGripper; the robot's joints are joint1, "
        "joint2, joint3, joint4, joint5, joint6"
    )


POSE = "10,-80,100,-20,30,5"  # co605 limits are in deg


@pytest.fixture(scope="module")
def margin_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A co605 run optimised with --margin 0.05 --from-pose: its coefficients.yaml."""
    out = tmp_path_factory.mktemp("margin") / "out"
    args = ["optimize", *SMALL, "--margin", "0.05", "--from-pose", POSE]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out / "coefficients.yaml"


def _approach_s(coefficients: Path, out: Path, *extra: str) -> tuple[float, str]:
    """The approach's duration [s] an export of ``coefficients`` reports, and its stderr."""
    argv = ["export", str(coefficients), "--format", "ros2-yaml", "--out", str(out), *extra]
    result = runner.invoke(app, argv)
    assert result.exit_code == 0, result.output
    return float(re.search(r"approach 0 to (\S+) s", result.stdout)[1]), result.stderr  # type: ignore[index]


def test_export_takes_the_margin_and_pose_of_the_run_from_its_record(margin_run, tmp_path):
    """Neither given again: the approach of both given, optimize's own approach.csv's, and a
    settings line naming them."""
    recorded, said = _approach_s(margin_run, tmp_path / "a.yaml")
    given = _approach_s(margin_run, tmp_path / "b.yaml", "--margin", "0.05", "--from-pose", POSE)
    written = (margin_run.parent / "approach.csv").read_text().splitlines()[-1].split(",")[0]
    assert recorded == given[0] == float(written)
    assert "margin 0.05, from pose 10.0,-80.0,100.0,-20.0,30.0,5.0" in said


def test_a_margin_given_to_export_overrides_the_recorded_one(margin_run, tmp_path):
    """--margin 0: the pose still from the record, the approach shorter than at 0.05."""
    recorded = _approach_s(margin_run, tmp_path / "a.yaml")[0]
    assert 0 < _approach_s(margin_run, tmp_path / "b.yaml", "--margin", "0")[0] < recorded
