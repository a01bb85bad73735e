"""After optimize: the "next" hint on the terminal (stderr); shipped configs reachable by name."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from excit_cli.cli.app import app

runner = CliRunner()
SMALL = ["--population", "2", "--iterations", "1", "--no-plots"]


def test_optimize_ends_with_check_dry_run_periods_identify_and_the_margin(tmp_path):
    """The five lines of the hint, with the run's folder, period and margin."""
    out = tmp_path / "out"
    result = runner.invoke(app, ["optimize", *SMALL, "--out", str(out)], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "next:" not in result.stdout  # a hint for the user, on stderr: stdout is the result
    hint = result.stderr[result.stderr.index("next:") :].splitlines()
    assert hint == [
        "next:",
        f"  1. excit check {out}/coefficients.yaml",
        "  2. dry run: --dry-run-scale 4 also writes the trajectory 4x slower, to play first",
        "  3. record at least 3 periods of 6 s (5 are better; identify drops the first): "
        "trajectory.csv holds 1, --cycles 5 writes 5",
        f"  4. excit identify LOG.csv --coefficients {out}/coefficients.yaml",
        "  margin: --margin 0 lets joints reach their bounds exactly; on a real robot "
        "--margin 0.05 keeps 5 % of each bound for tracking error",
    ]


def test_the_hint_names_the_dry_run_file_the_margin_and_the_payload_model(tmp_path, monkeypatch):
    """--dry-run-scale, --margin and --model payload change their lines."""
    monkeypatch.chdir(tmp_path)
    args = ["optimize", *SMALL, "--model", "payload", "--limits", "co605_payload"]
    result = runner.invoke(
        app, [*args, "--margin", "0.05", "--dry-run-scale", "3"], env={"COLUMNS": "200"}
    )
    assert result.exit_code == 0, result.output
    assert "  2. dry run: play excit-out/dry_run.csv (3x slower) first" in result.stderr
    assert "  4. excit identify LOG.csv --model payload --coefficients excit-out/" in result.stderr
    assert "  margin: --margin 0.05 keeps 5 % of each bound in reserve" in result.stderr


def test_no_hint_with_json(tmp_path):
    """--json: stdout is the report alone (it parses as one JSON document), no hint on stderr."""
    result = runner.invoke(
        app, ["optimize", *SMALL, "--json", "--out", str(tmp_path / "o")], env={"COLUMNS": "200"}
    )
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout)["schema"] == "excit.report/1"
    assert "next:" not in result.stderr and "excit check" not in result.stderr


def test_a_limits_name_that_is_no_shipped_config_is_a_missing_file(tmp_path, monkeypatch):
    """Neither ./co605_bod nor configs/co605_bod.yaml exists: the path is named as given."""
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["optimize", "--limits", "co605_bod"])
    assert result.exit_code == 2
    assert result.stderr.strip() == "error: co605_bod: no such file"
