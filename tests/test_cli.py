"""The command line, through Typer's runner and as a subprocess."""

from __future__ import annotations

import csv
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.optimize import OUTPUT_FILES
from tests.conftest import ROOT

runner = CliRunner()
SMALL = ["--population", "2", "--iterations", "1", "--no-plots"]


def _margins_non_negative(path: Path) -> None:
    with (path / "margins.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert rows
    for row in rows:
        bound = float(row["upper_bound"]) - float(row["lower_bound"])
        assert float(row["UM"]) >= -1e-9 * bound, row
        assert float(row["LM"]) >= -1e-9 * bound, row


@pytest.mark.slow  # the paper's full default run (315 evaluations): CI's profile
def test_default_run_as_a_subprocess_writes_every_file_with_non_negative_margins(tmp_path):
    """`python -m excit_cli optimize` (co605, paper defaults) writes all six files, feasible."""
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "excit_cli", "optimize", "--out", str(out)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
        env={**os.environ, "COLUMNS": "120"},
    )
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_FILES)
    _margins_non_negative(out)
    report = json.loads((out / "report.json").read_text())
    assert report["feasible"] is True and report["evaluations"] == 315
    assert report["n_base"] == 52 and report["seed"] == 0
    assert report["cond"] == report["criterion"]["value"] < 100
    assert "cond(H_b)" in proc.stdout and "│ joint1 │ pos. │ deg     │      - │" in proc.stdout


def test_report_json_has_every_documented_key(tmp_path):
    """report.json carries the keys consumers rely on (docs/design.md, "Files, units ...")."""
    result = runner.invoke(app, ["optimize", *SMALL, "--out", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    for key in (
        "schema",
        "excit_version",
        "inputs",
        "seed",
        "settings",
        "cond",
        "criterion",
        "n_base",
        "evaluations",
        "wall_time_s",
        "processes",
        "total_time_s",
        "feasible",
        "start_pose",
        "max_jerk",
        "peak_torque",
        "cond_warnings",
        "history",
    ):
        assert key in report, key
    assert report == json.loads((tmp_path / "report.json").read_text())
    assert len(report["inputs"]["urdf"]["sha256"]) == 64
    assert report["inputs"]["urdf"]["warnings"] == report["cond_warnings"] == []
    assert report["evaluations"] == 6 and len(report["history"]) == 2
    assert report["processes"] == 1  # 6 evaluations: not worth a second process


def test_single_step_run_writes_a_feasible_trajectory(tmp_path):
    """N_iter 1, N_pop 2 on co605 (Table III's setting)."""
    result = runner.invoke(app, ["optimize", *SMALL, "--out", str(tmp_path), "--json"])
    report = json.loads(result.stdout)
    assert report["feasible"] is True
    _margins_non_negative(tmp_path)


def test_trajectory_csv_starts_at_rest_and_repeats_for_cycles_at_the_output_period(tmp_path):
    """Rows at t = j * dt_out for `--cycles` periods; velocity and acceleration 0 at t = 0."""
    result = runner.invoke(
        app,
        ["optimize", *SMALL, "--out", str(tmp_path), "--cycles", "2", "--output-period", "0.001"],
    )
    assert result.exit_code == 0, result.stderr
    with (tmp_path / "trajectory.csv").open() as f:
        rows = list(csv.reader(f))
    header, first = rows[0], [float(v) for v in rows[1]]
    assert header[:4] == ["t", "q_joint1", "qd_joint1", "qdd_joint1"] and len(header) == 19
    assert len(rows) - 1 == 12000
    assert float(rows[-1][0]) == pytest.approx(11.999)
    assert all(abs(first[i]) < 1e-12 for i in range(2, 19, 3))
    assert all(abs(first[i]) < 1e-12 for i in range(3, 19, 3))
    # Period 2 repeats period 1.
    assert [float(v) for v in rows[6001]][1:] == pytest.approx(first[1:], abs=1e-9)


def test_max_cond_not_met_exits_3_and_still_writes_the_files(tmp_path):
    """A quality gate missed is exit code 3, files kept for inspection."""
    result = runner.invoke(app, ["optimize", *SMALL, "--out", str(tmp_path), "--max-cond", "1"])
    assert result.exit_code == 3
    assert "is above --max-cond 1" in result.stderr
    assert (tmp_path / "trajectory.csv").is_file()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--urdf", "robots/co605.urdf"],
            "error: --urdf needs --limits: a URDF has no acceleration "
            "limits, so excit cannot choose safe bounds for you (see configs/ for examples)",
        ),
        (
            ["--robot", "co6o5"],
            "error: unknown robot 'co6o5' (did you mean 'co605'?); valid: co605, "
            "panda, scara4, ur5",
        ),
        (["--criterion", "foo"], "error: unknown criterion 'foo'; valid: cond, hadamard, logdet"),
        (["--population", "1"], "error: the population must be at least 2, got 1"),
        (
            ["--harmonics", "1"],
            "error: the number of harmonics must be at least 2 (the offsets cancel a first "
            "harmonic alone), got 1",
        ),
        (
            ["--sample-period", "0.007"],
            "error: the sample period 0.007 s does not divide the period "
            "6 s (857.143 steps); choose a sample period that fits a whole number of times",
        ),
        (["--period", "0"], "error: the period must be a positive number of seconds, got 0.0"),
        (["--margin", "1.5"], "error: the safety margin must be a fraction in [0, 1), got 1.5"),
        (["--limits", "nope.yaml"], "error: nope.yaml: no such file"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, args, message):
    """Each bad input: exit code 2, one line on stderr, no traceback, no output directory."""
    out = tmp_path / "out"
    result = runner.invoke(app, ["optimize", *args, "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 2
    assert result.stderr.strip() == message
    assert not out.exists()


def test_version_help_and_module_entry_point_work():
    """`--version`, `-h` and `python -m excit_cli` answer."""
    assert runner.invoke(app, ["--version"]).stdout.startswith("excit ")
    assert "optimize" in runner.invoke(app, ["-h"]).stdout
    proc = subprocess.run(
        [sys.executable, "-m", "excit_cli", "--version"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0 and proc.stdout.startswith("excit ")


def test_robots_lists_the_shipped_and_packaged_robots():
    """`excit robots --json` names co605, scara4, ur5 and panda with their configs."""
    result = runner.invoke(app, ["robots", "--json"])
    names = {r["name"]: r for r in json.loads(result.stdout)}
    assert set(names) == {"co605", "scara4", "ur5", "panda"}
    assert names["co605"]["body_config"].endswith("co605_body.yaml")


@pytest.mark.parametrize("robot", ["scara4", "ur5", "panda"])
def test_other_robots_run_end_to_end(tmp_path, robot):
    """SCARA (prismatic joint), UR5 and the Panda (fingers held fixed) give feasible runs."""
    result = runner.invoke(
        app, ["optimize", "--robot", robot, *SMALL, "--out", str(tmp_path), "--json"]
    )
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["feasible"] is True and report["cond"] is not None
    _margins_non_negative(tmp_path)
    if robot == "panda":
        with (tmp_path / "trajectory.csv").open() as f:
            rows = list(csv.DictReader(f))
        assert {float(r["q_panda_finger_joint1"]) for r in rows} == {0.02}


def test_any_urdf_path_with_a_limits_file_is_accepted(tmp_path):
    """--urdf PATH --limits YAML outside robots/ and configs/: that URDF, those bounds."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    urdf = elsewhere / "arm.urdf"
    urdf.write_bytes((ROOT / "robots" / "scara4.urdf").read_bytes())
    limits = elsewhere / "arm_limits.yaml"
    # joint1's position bound narrowed from +-140 deg: only this file has it
    shipped = (ROOT / "configs" / "scara4_body.yaml").read_text()
    limits.write_text(shipped.replace("position: [-140, 140]", "position: [-100, 100]"))
    out = tmp_path / "o"
    args = ["optimize", "--urdf", str(urdf), "--limits", str(limits), *SMALL, "--json"]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.stderr
    inputs = json.loads(result.stdout)["inputs"]
    assert inputs["urdf"]["path"] == str(urdf) and inputs["limits"]["path"] == str(limits)
    assert inputs["urdf"]["sha256"] == hashlib.sha256(urdf.read_bytes()).hexdigest()
    with (out / "trajectory.csv").open() as f:
        header = next(csv.reader(f))
    assert header[1::3] == ["q_joint1", "q_joint2", "q_joint3", "q_joint4"]
    with (out / "margins.csv").open() as f:
        joint1 = next(r for r in csv.DictReader(f) if r["joint"] == "joint1")
    assert (joint1["quantity"], joint1["lower_bound"], joint1["upper_bound"]) == (
        "position",
        "-100",
        "100",
    )


def test_same_seed_gives_byte_identical_files_and_reports_equal_but_for_timing(tmp_path):
    """Reproducibility: trajectory.csv, coefficients.yaml, margins.csv byte-identical."""
    reports = []
    for run in ("a", "b"):
        result = runner.invoke(
            app,
            [
                "optimize",
                "--population",
                "4",
                "--iterations",
                "2",
                "--seed",
                "7",
                "--no-plots",
                "--out",
                str(tmp_path / run),
            ],
        )
        assert result.exit_code == 0, result.stderr
        reports.append(json.loads((tmp_path / run / "report.json").read_text()))
    for name in ("trajectory.csv", "coefficients.yaml", "margins.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    for report in reports:
        assert report["seed"] == 7
        del report["wall_time_s"], report["total_time_s"]
    assert reports[0] == reports[1]


def test_a_urdf_whose_meshes_are_missing_still_works(tmp_path):
    """Meshes do not matter for dynamics: a visual pointing at a missing file is ignored."""
    text = (ROOT / "robots" / "scara4.urdf").read_text()
    visual = '<visual><geometry><mesh filename="package://nowhere/link.stl"/></geometry></visual>'
    urdf = tmp_path / "meshy.urdf"
    urdf.write_text(text.replace('<link name="link1">', f'<link name="link1">{visual}', 1))
    assert "nowhere" in urdf.read_text()
    result = runner.invoke(
        app,
        [
            "optimize",
            "--urdf",
            str(urdf),
            "--limits",
            str(ROOT / "configs" / "scara4_body.yaml"),
            *SMALL,
            "--out",
            str(tmp_path / "o"),
        ],
    )
    assert result.exit_code == 0, result.stderr


def test_debug_shows_the_traceback_of_a_bad_input(tmp_path):
    """--debug prints the traceback as well as the one-line message, same exit code."""
    result = runner.invoke(
        app, ["--debug", "optimize", "--population", "1", "--out", str(tmp_path)]
    )
    assert result.exit_code == 2
    assert "Traceback" in result.stderr and "the population must be at least 2" in result.stderr


def test_hold_adds_fixed_joints_the_limits_file_leaves_out(tmp_path):
    """--hold joint=value holds a joint missing from the limits (limits units)."""
    limits = tmp_path / "l.yaml"
    limits.write_text(
        "\n".join(
            line
            for line in (ROOT / "configs" / "co605_body.yaml").read_text().splitlines()
            if "joint6" not in line
        )
        + "\n"
    )
    result = runner.invoke(
        app,
        [
            "optimize",
            "--limits",
            str(limits),
            "--hold",
            "joint6=30",
            *SMALL,
            "--out",
            str(tmp_path / "o"),
            "--json",
        ],
    )
    assert result.exit_code == 0, result.stderr
    with (tmp_path / "o" / "trajectory.csv").open() as f:
        rows = list(csv.DictReader(f))
    values = {float(r["q_joint6"]) for r in rows}
    assert len(values) == 1 and values.pop() == pytest.approx(np.radians(30.0), rel=1e-15)


def _check(path: Path, limits: Path):
    return runner.invoke(app, ["check", str(path), "--limits", str(limits), "--json"])


def test_check_passes_excit_output_and_flags_a_tighter_limits_file(tmp_path):
    """excit check: exit 0 on our own trajectory, exit 3 with violations against tighter bounds."""
    runner.invoke(app, ["optimize", *SMALL, "--out", str(tmp_path)])
    body = ROOT / "configs" / "co605_body.yaml"
    ok = _check(tmp_path / "coefficients.yaml", body)
    assert ok.exit_code == 0 and json.loads(ok.stdout)["continuous_time"] is True
    sampled = _check(tmp_path / "trajectory.csv", body)
    assert sampled.exit_code == 0 and json.loads(sampled.stdout)["continuous_time"] is False
    tight = tmp_path / "tight.yaml"
    tight.write_text(body.read_text().replace("velocity: [-110, 110]", "velocity: [-50, 50]"))
    bad = _check(tmp_path / "coefficients.yaml", tight)
    assert bad.exit_code == 3
    report = json.loads(bad.stdout)
    assert report["ok"] is False
    assert any(v.startswith("joint1: velocity") for v in report["violations"])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["optimize", "--population", "abc"],
            "error: Invalid value for '--population': Input should "
            "be a valid integer, unable to parse string as an integer",
        ),
        (["optimize", "--no-such-option"], "error: No such option: --no-such-option"),
        (["nope"], "error: No such command 'nope'."),
    ],
)
def test_usage_errors_of_the_installed_command_are_one_line_with_exit_2(tmp_path, args, message):
    """The console script turns click's usage errors into one line, exit code 2."""
    proc = subprocess.run(
        [sys.executable, "-m", "excit_cli", *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == message
