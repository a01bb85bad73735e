"""Field logs (issue 13): simulate writes them with a known truth, identify reads them.

Items 8 (simulate's field options), 4 (damaged rows), 2 (single runs: cutoff, decimation,
settling periods, slow samples) and 3 (logged velocities).
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.simulate import (
    Payload,
    SimulationSettings,
)
from excit_cli.commands.simulate_field import FieldSettings, motion, sample_times, simulate_field
from excit_cli.domain.logs import JointLog
from excit_cli.dynamics.drives import load_drives
from excit_cli.errors import LogError, SettingsError
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.formats.log_reader import read_log
from excit_cli.identification.preprocess import process_nonperiodic, process_periodic
from excit_cli.identification.preprocess_options import single_run_rule
from excit_cli.inputs import resolve_inputs
from tests.conftest import ROOT

runner = CliRunner()
DRIVES = ROOT / "robots" / "co605.drives.yaml"
GAINS = (1.1, 0.9, 1.1, 0.9, 1.1, 0.9)


@cache
def _trajectory(seed: int = 0, period: float = 6.0):
    """co605, its limits and a feasible trajectory (2 x 1 TLBO: cheap, every candidate feasible)."""
    robot, limits = resolve_inputs("co605", None, None)
    problem = build_problem(robot, limits, ExcitationSettings(period=period))
    return robot, limits, solve(problem, TLBOSettings(2, 1), seed=seed).coefficients


def _coefficients(tmp_path: Path, seed: int = 0, period: float = 6.0) -> Path:
    _, limits, coeffs = _trajectory(seed, period)
    path = tmp_path / f"c{seed}_{period:g}.yaml"
    path.write_text(coefficients_yaml(coeffs, limits))
    return path


def _simulate(
    tmp_path: Path, name: str, *options: str, seed: int = 1, period: float = 6.0, traj: int = 0
):
    """Run `excit simulate` of trajectory ``traj`` into tmp_path/name; (log path, stderr)."""
    out = tmp_path / name
    args = ["simulate", "--coefficients", str(_coefficients(tmp_path, traj, period))]
    result = runner.invoke(app, [*args, "--out", str(out), "--seed", str(seed), *options])
    assert result.exit_code == 0, result.stderr
    return out, result.stderr


def test_the_lead_in_starts_at_rest_and_joins_the_trajectory_at_phase_zero():
    """delay 1 s, lead-in 2 s: rest at q(-1), smooth qd/qdd, then q(t - 3) exactly."""
    _, _, coeffs = _trajectory()
    field = FieldSettings(delay=1.0, lead_in=2.0)
    t = np.arange(0, 8, 1e-3)
    q, qd, qdd = motion(coeffs, t, field)
    start = coeffs.evaluate(np.array([-1.0]))[0][:, 0]
    np.testing.assert_allclose(q[t < 1.0], np.tile(start, ((t < 1.0).sum(), 1)), atol=0)
    assert np.all(qd[t <= 1.0] == 0) and np.all(qdd[t <= 1.0] == 0)
    after = t >= 3.0
    traj = [v.T for v in coeffs.evaluate(t[after] - 3.0)]
    for got, want in zip((q, qd, qdd), traj, strict=True):
        np.testing.assert_allclose(got[after], want, rtol=0, atol=1e-12)
    # qd and qdd are the derivatives of q through the lead-in (central differences, 1 ms)
    inside = (t > 1.01) & (t < 2.99)
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[inside], qd[inside], atol=1e-5)
    np.testing.assert_allclose(np.gradient(qd, t, axis=0)[inside], qdd[inside], atol=1e-4)


def test_jittered_stamps_stay_within_the_jitter_and_increase():
    """100 Hz, 2 ms: every stamp within 2 ms of k / rate, the first at t >= 0, all increasing."""
    settings = SimulationSettings(rate=100, periods=1, seed=4)
    t = sample_times(settings, FieldSettings(jitter=0.002, single_pass=True), 6.0, 13)
    nominal = np.arange(t.size) / 100
    assert t.size == 601 and t[0] >= 0 and np.all(np.diff(t) > 0)
    assert np.max(np.abs(t - nominal)) <= 0.002 and np.max(np.abs(t - nominal)) > 0.0019


def test_jitter_of_half_a_sample_period_is_refused():
    """A jitter that could reorder the stamps is a one-line SettingsError naming the bound."""
    settings = SimulationSettings(rate=100, periods=1)
    with pytest.raises(SettingsError) as error:
        sample_times(settings, FieldSettings(jitter=0.005), 6.0, 13)
    assert str(error.value) == (
        "--jitter 0.005 s must be below half the sample period 0.005 s at --rate 100 Hz "
        "(stamps would go back)"
    )


def test_the_field_log_holds_torque_over_the_gains_and_quantised_positions(tmp_path):
    """tau columns x gains = the true torque; q on the 1e-4 rad grid; a comment says so."""
    gains = ",".join(map(str, GAINS))
    path, _ = _simulate(
        tmp_path, "f.csv", "--rate", "100", "--periods", "1", "--gains", gains,
        "--position-quantum", "1e-4",
    )  # fmt: skip
    lines = path.read_text().splitlines()
    assert lines[0] == (
        "# excit field log: t [s] (actual sample times), q [rad or m], tau_<joint> [torque / "
        "k_j (a drive current: read with --torque-scale k)]"
    )
    robot, _, coeffs = _trajectory()
    log = read_log(path, robot.joint_names, torque_scale=GAINS)
    q, qd, qdd = (v.T for v in coeffs.evaluate(log.t))
    drives = load_drives(DRIVES, robot.joint_names)
    from excit_cli.commands.simulate import robot_torques

    np.testing.assert_allclose(log.tau, robot_torques(robot, q, qd, qdd, drives), atol=1e-9)
    np.testing.assert_allclose(log.q / 1e-4, np.round(log.q / 1e-4), atol=1e-6)
    assert np.max(np.abs(log.q - q)) <= 0.5e-4 + 1e-12


def test_the_payload_raises_coulomb_friction_by_the_load_friction_fraction_on_average():
    """g = 0.2: the added torque is 0.2 fc |tau_p| / mean|tau_p| sign(qd); no payload: none."""
    robot, _, coeffs = _trajectory()
    drives = load_drives(DRIVES, robot.joint_names)
    settings = SimulationSettings(rate=100, periods=1)
    payload = Payload(2.8, np.array([0.0, 0.0, 0.05]), np.diag([0.01, 0.01, 0.005]))
    plain = simulate_field(robot, coeffs, drives, settings, FieldSettings(single_pass=True))
    grown = FieldSettings(single_pass=True, load_friction=0.2)
    without = simulate_field(robot, coeffs, drives, settings, grown)
    np.testing.assert_array_equal(without.tau, plain.tau)
    base = simulate_field(robot, coeffs, drives, settings, FieldSettings(single_pass=True), payload)
    loaded = simulate_field(robot, coeffs, drives, settings, grown, payload)
    added = loaded.tau - base.tau
    moving = np.abs(loaded.qd_true) > 1e-9
    ratio = np.abs(added).sum(axis=0) / (drives.coulomb * moving.sum(axis=0))
    np.testing.assert_allclose(ratio, 0.2, rtol=0.1)  # |tau_p| averages ~ over moving samples


def test_damaged_lines_are_truncated_and_the_reader_skips_them_with_a_warning(tmp_path):
    """--damage-lines 2: two rows lose fields; read_log skips them and names their lines."""
    path, _ = _simulate(tmp_path, "d.csv", "--rate", "100", "--periods", "2", "--damage-lines", "2")
    robot, _, _ = _trajectory()
    log = read_log(path, robot.joint_names)
    widths = [line.count(",") + 1 for line in path.read_text().splitlines()[2:]]
    bad = tuple(k + 3 for k, w in enumerate(widths) if w != 13)  # line 1 comment, 2 header
    assert len(bad) == 2 and log.skipped_count == 2 and log.skipped_lines == bad
    assert log.warnings[0].startswith(f"{path}: skipped 2 damaged row(s) of 1200 (lines ")
    assert log.t.shape == (1200,) and log.resampled  # the two gaps interpolated over


def test_a_default_simulate_log_is_byte_identical_with_the_field_options_at_zero(tmp_path):
    """Every field option at its default writes exactly the plain simulated log."""
    plain, _ = _simulate(tmp_path, "plain.csv", "--rate", "250", "--periods", "2")
    zeros = ["--jitter", "0", "--position-quantum", "0", "--lead-in", "0", "--delay", "0"]
    field, _ = _simulate(tmp_path, "zero.csv", "--rate", "250", "--periods", "2", *zeros)
    assert plain.read_bytes() == field.read_bytes()
    assert plain.read_text().startswith("t,q_joint1,")


def _two_joint_log(tmp_path: Path, rows: list[str]) -> Path:
    path = tmp_path / "log.csv"
    good = [f"{0.001 * k:g},{0.1 * k:g},{0.2 * k:g},{1 + k:g},{2 + k:g}" for k in range(200)]
    for k, row in rows:
        good[k] = row
    path.write_text("t,q_j1,q_j2,tau_j1,tau_j2\n" + "\n".join(good) + "\n")
    return path


@pytest.mark.parametrize(
    ("rows", "reason"),
    [
        ([(50, "0.05,5,10,51")], "line 52 has 4 fields, line 1 has 5"),
        ([(50, "0.05,5,x,51,52")], "line 52, column 'q_j2': 'x' is not a number"),
        (
            [(50, "0.001,5,10,51,52")],
            "time goes back at line 52 (0.001 s after 0.049 s at line 51)",
        ),
        (
            [(50, "9,5,10,51,52")],
            "time stamp 9 s at line 52 is ahead of the next one (0.051 s at line 53)",
        ),
    ],
)
def test_one_damaged_row_of_200_is_skipped_with_its_line_and_reason(tmp_path, rows, reason):
    """A wrong field count, a non-number, a stamp going back or jumping ahead: one row left out."""
    path = _two_joint_log(tmp_path, rows)
    log = read_log(path, ("j1", "j2"))
    assert (log.skipped_count, log.skipped_lines, log.t.shape) == (1, (52,), (200,))  # bridged
    assert log.warnings == (
        f"{path}: skipped 1 damaged row(s) of 200 (line 52); the first: {reason}",
    )


def test_three_damaged_rows_of_200_are_refused_naming_their_lines(tmp_path):
    """More than 1 % damaged: refused, with the first reason, the count and the lines."""
    path = _two_joint_log(tmp_path, [(10, "1,2"), (20, "0.02,a,b,c,d"), (30, "0,1,2,3,4")])
    with pytest.raises(LogError) as error:
        read_log(path, ("j1", "j2"))
    assert str(error.value) == (
        f"{path}: line 12 has 2 fields, line 1 has 5; 3 of 200 data rows are damaged (lines 12, "
        "22, 32), more than the 1 % that is skipped with a warning: repair the file or the logger"
    )


@pytest.mark.parametrize(
    ("rate", "given", "chosen"),
    [
        (1000.0, (None, None), (10.0, 10)),
        (100.0, (None, None), (10.0, 1)),
        (250.0, (None, None), (10.0, 2)),
        (20.0, (None, None), (4.0, 1)),
        (100.0, (None, 4), (5.0, 4)),
        (1000.0, (2.0, None), (2.0, 50)),
    ],
)
def test_the_single_run_rule_picks_cutoff_and_decimation_from_the_rate(rate, given, chosen):
    """cutoff = min(10 Hz, 0.2 x processed rate); processed rate >= 10 x cutoff."""
    assert single_run_rule(rate, *given) == pytest.approx(chosen, rel=1e-12)


def _sine_log(rate: float, seconds: float, qd: bool = False) -> JointLog:
    t = np.arange(round(seconds * rate)) / rate
    q = np.column_stack([np.sin(2 * np.pi * 0.5 * t), 0.5 * np.cos(2 * np.pi * 0.3 * t)])
    dq = np.column_stack([np.pi * np.cos(np.pi * t), -0.3 * np.pi * np.sin(0.6 * np.pi * t)])
    return JointLog("run.csv", ("j1", "j2"), t, q, 3 * q, dq if qd else None)


def test_a_cutoff_above_the_decimated_nyquist_frequency_names_the_values_that_work():
    """100 Hz decimated by 10: 5 Hz Nyquist; the message gives --cutoff, --decimate, the rule."""
    with pytest.raises(LogError) as error:
        process_nonperiodic(_sine_log(100.0, 20.0), 10.0, 10)
    assert str(error.value) == (
        "run.csv: the cutoff 10 Hz is not below the Nyquist frequency 5 Hz of the log's 100 Hz "
        "sampling decimated by 10; give --cutoff below 5 Hz or --decimate 4 or less (by default "
        "this log gets --cutoff 10 --decimate 1)"
    )


def test_too_few_periods_after_settling_name_the_settle_periods_that_fit():
    """2.5 periods with 1 settling period: --settle-periods 0 is offered; it works."""
    log = _sine_log(100.0, 25.0)
    with pytest.raises(LogError) as error:
        process_periodic(log, 10.0, 4)
    assert "give --settle-periods 0 (settling periods dropped), record a longer log" in str(
        error.value
    )
    assert process_periodic(log, 10.0, 4, settle_periods=0).periods == 2


def test_logged_velocities_are_used_when_present_and_said_when_left_out():
    """--velocities logged: qd from the log (low-passed); by default differentiated, warned."""
    log = _sine_log(100.0, 20.0, qd=True)
    used = process_nonperiodic(log, None, None, velocities="logged")
    assert used.velocities == "logged" and used.warnings == ()
    inside = slice(100, -100)
    np.testing.assert_allclose(used.qd[inside], log.qd[inside], atol=1e-6)  # type: ignore[index]
    left = process_nonperiodic(log, None, None)
    assert left.velocities == "differentiated"
    assert left.warnings == (
        "run.csv: the logged velocities (qd_<joint>) are not used: the positions are "
        "differentiated (--velocities differentiate, the default); --velocities logged uses "
        "them",
    )
    assert process_periodic(log, 10.0, 4, 0, velocities="logged").velocities == "logged"
    with pytest.raises(LogError) as error:
        process_nonperiodic(_sine_log(100.0, 20.0), None, None, velocities="logged")
    assert str(error.value) == (
        "run.csv: --velocities logged: the log has no qd_<joint> column for every joint; map "
        "them with --columns qd_<joint>=..., or use --velocities differentiate"
    )


def test_samples_at_rest_are_left_out_of_the_fit_of_a_single_run_and_raw_samples_follow():
    """1 s at rest before a sine: every row is kept and counted; the fit's rows leave it out."""
    rate = 100.0
    t = np.arange(1000) / rate
    moving = np.clip(t - 1.0, 0, None)
    q = np.column_stack([np.sin(2 * np.pi * 0.2 * moving) ** 2, 0.5 * moving])
    q = 1e-4 * np.round(q / 1e-4)
    log = JointLog("run.csv", ("j1", "j2"), t, q, 3 * q)
    out = process_nonperiodic(log, None, None, drop_slow=True)
    np.testing.assert_array_equal(out.t, t)
    assert out.slow_rows == out.rows_left_out and 95 <= out.slow_rows < 110  # onset blurred
    fit = out.fitted()
    assert 0.9 < fit.t[0] < 1.0 and fit.t.size == t.size - out.slow_rows
    np.testing.assert_array_equal(fit.raw_tau, log.tau[np.isin(t, fit.t)])
    np.testing.assert_array_equal(fit.t[fit.raw_index], t[np.isin(t, fit.t)])


def test_body_identification_on_one_100_hz_field_run_fits_its_rows_within_the_noise_floor(
    tmp_path,
):
    """Issue 13: a single pass, 2 ms jitter, 1e-4 rad, gains, a damaged line: the fitted rows'
    eps_r < 1.5 floor (every sample's holds the slow rows' Coulomb signs: docs/design.md)."""
    field = ["--rate", "100", "--single-pass", "--periods", "1", "--jitter", "0.002"]
    field += ["--position-quantum", "1e-4", "--torque-noise", "0.01", "--lead-in", "2"]
    field += ["--delay", "1.5", "--gains", ",".join(map(str, GAINS)), "--damage-lines", "1"]
    run, said = _simulate(tmp_path, "run.csv", *field, seed=1, period=20.0)
    check, _ = _simulate(tmp_path, "check.csv", *field, seed=2, period=20.0, traj=1)
    floor = float(said.rsplit("= ", 1)[1])
    scale = ["--torque-scale", ",".join(map(str, GAINS))]
    args = ["identify", str(run), "--non-periodic", "--validate", str(check), *scale]
    args += ["--estimator", "wls", "--no-plots"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path / "id")])
    assert result.exit_code == 0, result.stderr
    report = json.loads((tmp_path / "id" / "report.json").read_text())
    assert report["preprocessing"]["cutoff_hz"] == [10.0]
    assert report["preprocessing"]["decimation"] == [1]
    assert len(report["warnings"]) == 2 and "skipped 1 damaged row(s)" in result.stderr
    assert report["eps_r_fitted_rows"]["eps_r"] < 1.5 * floor


def test_cutoff_and_decimate_without_non_periodic_are_refused_before_any_file_is_read():
    """--cutoff with --period would be ignored: exit 2, one line naming the option to add."""
    args = ["identify", "none.csv", "--period", "6", "--cutoff", "5", "--decimate", "2"]
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: --cutoff and --decimate are for --non-periodic logs (a periodic log is "
        "differentiated in the frequency domain); add --non-periodic or leave them out"
    )


def test_two_periods_after_a_delay_identify_with_settle_periods_0_and_start(tmp_path):
    """A 100 Hz log of 2 periods after 1 s at rest: refused with 1 settling period, fits with 0."""
    run, _ = _simulate(tmp_path, "p.csv", "--rate", "100", "--periods", "2", "--delay", "1")
    base = ["identify", str(run), "--coefficients", str(_coefficients(tmp_path)), "--start", "1"]
    base += ["--estimator", "wls", "--no-plots", "--out", str(tmp_path / "id")]
    refused = runner.invoke(app, base)
    assert refused.exit_code == 2 and "give --settle-periods 0 (settling periods" in refused.stderr
    result = runner.invoke(app, [*base, "--settle-periods", "0"])
    assert result.exit_code == 0, result.stderr
    report = json.loads((tmp_path / "id" / "report.json").read_text())
    assert report["preprocessing"]["periods_averaged"] == [2] and report["eps_r"] < 1e-3
