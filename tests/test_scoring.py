"""eps_r and the RMS error on every processed sample (issue 23, item 3).

A single run and a validation run with long rests (100 Hz, 1e-4 rad positions), fitted by OLS
(the estimator does not matter here): the rows where a joint crawls are left out of the fit
by default, never out of the score.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.identify import IdentifyOutcome, IdentifyRequest, run_identify
from excit_cli.commands.reading import ReadingOptions, RunSetup
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.formats.log_reader import read_log
from excit_cli.identification.estimators import relative_error
from excit_cli.identification.preprocess import process_nonperiodic
from excit_cli.inputs import resolve_inputs

runner = CliRunner()
FIELD = ["--rate", "100", "--single-pass", "--periods", "1", "--position-quantum", "1e-4"]
FIELD += ["--torque-noise", "0.01", "--lead-in", "1"]


@cache
def _coefficients_text(seed: int) -> str:
    """A feasible co605 trajectory of 6 s (2 x 1 TLBO: cheap), as coefficients.yaml."""
    robot, limits = resolve_inputs("co605", None, None)
    problem = build_problem(robot, limits, ExcitationSettings(period=6.0))
    return coefficients_yaml(solve(problem, TLBOSettings(2, 1), seed=seed).coefficients, limits)


def _log(folder: Path, name: str, traj: int, seed: int, delay: float) -> Path:
    """One simulated single pass after ``delay`` s at rest, and 1 s of lead-in."""
    coefficients = folder / f"c{traj}.yaml"
    coefficients.write_text(_coefficients_text(traj))
    out = folder / name
    args = ["simulate", "--coefficients", str(coefficients), "--out", str(out), *FIELD]
    result = runner.invoke(app, [*args, "--delay", str(delay), "--seed", str(seed)])
    assert result.exit_code == 0, result.stderr
    return out


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> tuple[Path, Path]:
    """(identification log, 2 s at rest; validation log of another trajectory, 4 s at rest)."""
    folder = tmp_path_factory.mktemp("scoring")
    return _log(folder, "run.csv", 0, 1, 2.0), _log(folder, "check.csv", 1, 2, 4.0)


@pytest.fixture(scope="module")
def outcome(logs, tmp_path_factory) -> IdentifyOutcome:
    run, check = logs
    out = tmp_path_factory.mktemp("id") / "id"
    request = IdentifyRequest(
        (run,),
        RunSetup(plots=False),
        validate=check,
        estimator="ols",
        out=out,
        reading=ReadingOptions(non_periodic=True),
    )
    return run_identify(request)


def _by_hand(outcome: IdentifyOutcome, check: Path) -> tuple[int, np.ndarray, np.ndarray]:
    """(data lines of the validation CSV, its raw torques, the fit's prediction of each)."""
    assert outcome.body is not None
    robot, _ = resolve_inputs("co605", None, None)
    data = process_nonperiodic(read_log(check, robot.joint_names), None, None)
    lines = [row for row in check.read_text().splitlines() if not row.startswith("#")]
    return len(lines) - 1, data.raw_tau, outcome.body.predict(robot, data)  # - the header


def test_the_validation_eps_r_is_the_relative_error_over_every_sample_of_a_log_with_rests(
    outcome, logs
):
    """Every line of the validation CSV is scored (its 4 s rest too): eps_r as computed by hand."""
    lines, measured, predicted = _by_hand(outcome, logs[1])
    validation = outcome.document()["validation"]
    assert measured.shape[0] == lines == validation["rows"]["samples"]
    assert validation["rows"]["slow_rows"] > 400  # the rest and the lead-in's crawl are in
    eps, per_joint = relative_error(measured, predicted)
    assert validation["eps_r"] == pytest.approx(eps, rel=1e-12)
    assert list(validation["eps_r_per_joint"].values()) == pytest.approx(per_joint, rel=1e-12)


def test_the_rms_error_per_joint_in_report_json_is_the_root_mean_square_residual_in_n_m(
    outcome, logs
):
    """validation.rms_error_per_joint = sqrt(mean((tau_m - tau_p)^2)) over every sample [N m]."""
    _, measured, predicted = _by_hand(outcome, logs[1])
    rms = np.sqrt(np.mean((measured - predicted) ** 2, axis=0))
    report = outcome.document()
    assert list(report["validation"]["rms_error_per_joint"].values()) == pytest.approx(rms)
    assert set(report["torque_units"].values()) == {"N m"}
    assert all(v > 0 for v in report["rms_error_per_joint"].values())


def test_every_log_counts_the_rows_the_fit_leaves_out_and_the_fit_is_scored_both_ways(outcome):
    """Identification: its slow rows left out of the fit; validation: none; eps_r both ways."""
    report = outcome.document()
    (rows,) = report["preprocessing"]["rows"]
    assert rows["rows_left_out"] == rows["slow_rows"] > 200 and rows["samples"] == rows["rows"]
    assert report["validation"]["rows"]["rows_left_out"] == 0
    # the crawling rows' Coulomb signs are guesses: every sample scores worse than the fitted
    assert report["eps_r_fitted_rows"]["eps_r"] < 0.5 * report["eps_r"]


def test_the_terminal_shows_eps_r_and_the_rms_error_per_joint_and_max_eps_r_reads_every_sample(
    outcome, logs, tmp_path
):
    """Per joint eps_r and RMS error [N m] are printed; a --max-eps-r between the fitted rows'
    eps_r and every sample's fails the run (exit 3)."""
    fitted, every = outcome.document()["eps_r_fitted_rows"]["eps_r"], outcome.document()["eps_r"]
    run, check = logs
    args = ["identify", str(run), "--non-periodic", "--validate", str(check), "--no-plots"]
    args += ["--estimator", "ols"]
    gate = ["--max-eps-r", f"{(fitted + every) / 2:.6f}", "--out", str(tmp_path / "id")]
    result = runner.invoke(app, [*args, *gate], terminal_width=200)
    assert result.exit_code == 3, result.stderr
    rms = outcome.document()["validation"]["rms_error_per_joint"]["joint2"]
    eps = outcome.document()["validation"]["eps_r_per_joint"]["joint2"]
    row = next(line for line in result.stdout.splitlines() if "joint2" in line and "N m" in line)
    assert f"{100 * eps:.2f} %" in row and f"{rms:.4g} N m" in row
    line = next(line for line in result.stdout.splitlines() if "eps_r (validation)" in line)
    assert f"{100 * outcome.document()['validation']['eps_r']:.2f} % (every sample)" in line


def test_slow_rows_keep_fits_every_row_and_is_refused_for_a_periodic_log(logs, tmp_path):
    """--slow-rows keep: no row left out (eps_r both ways equal); with --period: exit 2."""
    run, _ = logs
    out = tmp_path / "keep"
    args = ["identify", str(run), "--non-periodic", "--slow-rows", "keep", "--no-plots"]
    result = runner.invoke(app, [*args, "--estimator", "ols", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["preprocessing"]["rows"][0]["rows_left_out"] == 0
    assert report["eps_r_fitted_rows"]["eps_r"] == report["eps_r"]
    refused = runner.invoke(app, ["identify", str(run), "--period", "6", "--slow-rows", "keep"])
    assert refused.exit_code == 2
    assert refused.stderr.strip() == (
        "error: --slow-rows is for --non-periodic logs (a periodic log's period-averaged "
        "velocities have no slow rows); add --non-periodic or leave it out"
    )
