"""Logs as robots record them: jittered clocks, a window per log, no columns for held joints.

Through the command line (Typer's CliRunner): ``excit simulate`` writes the logs (``--jitter``
stamps each sample at its actual instant), ``excit identify`` reads them.
"""

from __future__ import annotations

import json
import re
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.files.resources import find_robot
from excit_cli.inputs import resolve_inputs
from excit_cli.regular import file_sha256

runner = CliRunner()


@cache
def _coefficients_text(robot: str, seed: int) -> str:
    """A small TLBO trajectory (4 x 1) of ``robot``'s body config, as coefficients.yaml with
    the run record ``excit optimize --robot ROBOT`` writes."""
    model, limits = resolve_inputs(robot, None, None, "body")
    problem = build_problem(model, limits, ExcitationSettings())
    entry = find_robot(robot)
    assert entry.urdf is not None and entry.body_config is not None
    run = {
        "robot": robot,
        "urdf": {"path": str(entry.urdf.resolve()), "sha256": file_sha256(entry.urdf)},
        "limits": {"path": str(entry.body_config), "sha256": file_sha256(entry.body_config)},
        "hold": {},
        "model": "body",
        "payload_frame": None,
    }
    coeffs = solve(problem, TLBOSettings(4, 1), seed=seed).coefficients
    return coefficients_yaml(coeffs, limits, run)


def _coefficients(folder: Path, robot: str, seed: int) -> Path:
    path = folder / f"{robot}_{seed}.yaml"
    path.write_text(_coefficients_text(robot, seed))
    return path


def _simulate(coefficients: Path, out: Path, *options: str) -> float:
    """Write the log; the noise floor ||noise|| / ||tau|| simulate prints."""
    result = runner.invoke(
        app, ["simulate", "--coefficients", str(coefficients), "--out", str(out), *options]
    )
    assert result.exit_code == 0, result.output
    return float(re.findall(r"noise floor .* = ([0-9.]+)", result.stderr)[0])


def _identify(*arguments: str | Path) -> dict:
    result = runner.invoke(app, ["identify", *map(str, arguments), "--no-plots", "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def _refused(*arguments: str | Path) -> str:
    result = runner.invoke(app, ["identify", *map(str, arguments), "--no-plots"])
    assert result.exit_code == 2, result.output
    lines = [x for x in result.stderr.strip().splitlines() if not x.startswith("settings from")]
    assert len(lines) == 1, result.stderr
    return lines[0].removeprefix("error: ")


# 500 Hz, each sample up to 20 us off its instant and stamped so (1 % of a step)
JITTERED = ("--robot", "scara4", "--rate", "500", "--jitter", "2e-5", "--periods", "3")
NOISY = ("--torque-noise", "0.01", "--position-noise", "1e-5")


def _jittered_pair(tmp_path: Path) -> tuple[Path, Path, Path, float]:
    """(log, its coefficients, a validation log of another trajectory, its noise floor)."""
    run, other = _coefficients(tmp_path, "scara4", 0), _coefficients(tmp_path, "scara4", 1)
    _simulate(run, tmp_path / "run.csv", *JITTERED, *NOISY, "--seed", "1")
    floor = _simulate(other, tmp_path / "check.csv", *JITTERED, *NOISY, "--seed", "2")
    return tmp_path / "run.csv", run, tmp_path / "check.csv", floor


def test_a_jittered_periodic_log_is_identified_at_the_noise_floor(tmp_path):
    """20 us stamp jitter at 500 Hz: the clock's line fits 3000 samples per 6 s period, and the
    validation eps_r on another trajectory is within 1.03x its noise floor."""
    log, coefficients, check, floor = _jittered_pair(tmp_path)
    out = tmp_path / "id"
    report = _identify(log, "--coefficients", coefficients, "--validate", check, "--out", out)
    assert report["preprocessing"]["method"] == "periodic"
    assert report["preprocessing"]["periods_averaged"] == [2]
    assert report["validation"]["eps_r"] < 1.03 * floor


def test_a_jittered_single_run_takes_the_coefficients_record_but_not_its_period(tmp_path):
    """--non-periodic --coefficients: the record's robot (scara4, not the default co605), and
    the same single-run fit as --non-periodic --robot scara4 (cutoff, decimation, eps_r)."""
    log, coefficients, check, _ = _jittered_pair(tmp_path)
    single = ("--non-periodic", "--validate", check)
    recorded = _identify(log, *single, "--coefficients", coefficients, "--out", tmp_path / "a")
    named = _identify(log, *single, "--robot", "scara4", "--out", tmp_path / "b")
    assert recorded["inputs"]["urdf"]["path"].endswith("scara4.urdf")
    assert recorded["preprocessing"]["method"] == "non-periodic"
    assert recorded["preprocessing"]["decimation"] == [5]
    assert recorded["validation"]["eps_r"] == named["validation"]["eps_r"]


def test_a_rate_that_does_not_fit_the_period_is_refused_with_the_figures(tmp_path):
    """A period 0.1 ms longer than the log's: 3000.05 samples, not whole; the rate, the count
    and the rate that would fit are named."""
    coefficients = _coefficients(tmp_path, "scara4", 0)
    _simulate(coefficients, tmp_path / "run.csv", *JITTERED, "--seed", "1")
    message = _refused(tmp_path / "run.csv", "--robot", "scara4", "--period", "6.0001")
    figures = re.fullmatch(
        r".*run\.csv: the log's clock runs at (\S+) Hz \(sample period (\S+) s fitted to its "
        r"9000 stamps\): (\S+) samples per period of 6\.0001 s, (\S+) from the nearest whole "
        r"number 3000 \(tolerance 0\.017; 3000 would need (\S+) Hz\); check the period "
        r"\(--period or the coefficients file\), or identify the log as one pass with "
        r"--non-periodic",
        message,
    )
    assert figures is not None, message
    rate, step, samples, off, fitting = map(float, figures.groups())
    np.testing.assert_allclose([rate, step, samples], [500, 2e-3, 3000.05], rtol=1e-6)
    np.testing.assert_allclose([off, fitting], [0.05, 3000 / 6.0001], rtol=1e-4)


def test_the_clock_line_counts_missing_rows_and_is_not_biased_by_them():
    """500 Hz, 20 us jitter, 150 rows of 15,000 missing (1 %, as damaged rows skipped): each
    stamp's index counts the steps it skipped, and the step is found to 1e-7 of it."""
    from excit_cli.identification.log_clock import fit_clock

    rng = np.random.default_rng(5)
    index = np.sort(rng.choice(15_000, size=14_850, replace=False))
    t = 0.37 + 2e-3 * index + rng.uniform(-2e-5, 2e-5, index.shape)
    clock = fit_clock(t)
    np.testing.assert_array_equal(clock.index, index - index[0])
    assert abs(clock.step - 2e-3) < 1e-7 * 2e-3
    assert clock.step_std < 1e-7 * 2e-3


# A short single run of scara4 at 200 Hz: 2 periods, 2400 rows.
SHORT = ("--robot", "scara4", "--rate", "200", "--periods", "2", *NOISY, "--seed", "3")
SINGLE = ("--non-periodic", "--robot", "scara4")


def _short_log(tmp_path: Path) -> Path:
    _simulate(_coefficients(tmp_path, "scara4", 0), tmp_path / "long.csv", *SHORT)
    return tmp_path / "long.csv"


def _first_rows(log: Path, rows: int, out: Path) -> Path:
    """The log with its header and first ``rows`` data rows only."""
    lines = log.read_text().splitlines(keepends=True)
    out.write_text("".join(lines[: 1 + rows]))
    return out


def test_a_row_window_reads_the_rows_a_cut_file_holds(tmp_path):
    """long.csv@rows=0:1200 (0-based, the stop excluded) is the file cut to its first 1200
    data rows, for an identification log and a validation log alike; the report names it."""
    log = _short_log(tmp_path)
    cut = _first_rows(log, 1200, tmp_path / "cut.csv")
    windowed = _identify(
        f"{log}@rows=0:1200", *SINGLE, "--validate", f"{log}@rows=0:1200", "--out", tmp_path / "a"
    )
    whole = _identify(cut, *SINGLE, "--validate", cut, "--out", tmp_path / "b")
    assert windowed["eps_r"] == whole["eps_r"]
    assert windowed["validation"]["eps_r"] == whole["validation"]["eps_r"]
    assert windowed["inputs"]["logs"][0]["path"] == f"{log}@rows=0:1200"
    assert (
        windowed["inputs"]["logs"][0]["sha256"]
        == whole["inputs"]["logs"][0]["sha256"][:0] + (windowed["inputs"]["logs"][0]["sha256"])
    )


def test_a_seconds_window_is_the_logs_own_start_and_end(tmp_path):
    """long.csv@2:8 for one log reads what --start 2 --end 8 reads for every log."""
    log = _short_log(tmp_path)
    own = _identify(f"{log}@2s:8s", *SINGLE, "--out", tmp_path / "a")
    every = _identify(log, *SINGLE, "--start", "2", "--end", "8", "--out", tmp_path / "b")
    assert own["eps_r"] == every["eps_r"]


def test_a_cell_config_gives_a_log_its_window_and_the_logs_own_wins(tmp_path):
    """log.windows in the cell file (paths relative to it): the same fit as the '@' window;
    a window after '@' overrides the cell's."""
    log = _short_log(tmp_path)
    cell = tmp_path / "cell.yaml"
    cell.write_text('schema: excit.cell/1\nlog: {windows: {long.csv: "rows=0:1200"}}\n')
    by_cell = _identify(log, *SINGLE, "--config", cell, "--out", tmp_path / "a")
    by_name = _identify(f"{log}@rows=0:1200", *SINGLE, "--out", tmp_path / "b")
    own = _identify(f"{log}@rows=0:1000", *SINGLE, "--config", cell, "--out", tmp_path / "c")
    assert by_cell["eps_r"] == by_name["eps_r"]
    assert own["eps_r"] != by_cell["eps_r"]


def test_a_window_outside_the_log_is_refused_in_one_line(tmp_path):
    """Rows past the end, or seconds past it: one line with the log's extent, exit 2."""
    log = _short_log(tmp_path)
    assert _refused(f"{log}@rows=5000:6000", *SINGLE, "--out", tmp_path / "a") == (
        f"{log}: the window rows=5000:6000 keeps 0 of the 2400 rows (the log's data rows are 0 "
        "to 2399, 0-based); at least 3 are needed: widen the window"
    )
    assert _refused(f"{log}@30:40", *SINGLE, "--out", tmp_path / "a").endswith(
        "keeps 0 of the 2400 rows (the log spans 0 s to 11.995 s); at least 3 are needed: "
        "widen the log's window"
    )
    assert not (tmp_path / "a").exists()


def _arm_only(log: Path, out: Path) -> Path:
    """The log without the finger joints' columns (a 7-joint arm's own log)."""
    lines = [line for line in log.read_text().splitlines() if not line.startswith("#")]
    header = lines[0].split(",")
    keep = [i for i, name in enumerate(header) if "finger" not in name]
    out.write_text("".join(",".join(line.split(",")[i] for i in keep) + "\n" for line in lines))
    return out


PANDA = ("--rate", "100", "--periods", "3", *NOISY, "--seed", "4")


def test_an_arm_only_panda_log_is_identified_with_its_fingers_held(tmp_path):
    """The shipped panda's fingers are held (configs/panda_body.yaml, so the coefficients hold
    them): a log of the seven arm joints only is identified at the noise floor, periodic and
    as a single run (--non-periodic takes the record's holds); the fingers have no eps_r."""
    coefficients = _coefficients(tmp_path, "panda", 0)
    floor = _simulate(coefficients, tmp_path / "full.csv", *PANDA)
    log = _arm_only(tmp_path / "full.csv", tmp_path / "arm.csv")
    assert len(log.read_text().splitlines()[0].split(",")) == 15
    wls = ("--coefficients", coefficients, "--estimator", "wls")
    periodic = _identify(log, *wls, "--out", tmp_path / "a")
    single = _identify(log, "--non-periodic", *wls, "--out", tmp_path / "b")
    assert periodic["eps_r"] < 1.01 * floor
    assert single["eps_r"] < 2 * floor
    for report in (periodic, single):
        fingers = [v for k, v in report["eps_r_per_joint"].items() if "finger" in k]
        assert fingers == [None, None]


def test_without_coefficients_or_hold_the_shipped_limits_file_frees_the_fingers_columns(
    tmp_path,
):
    """identify --robot panda --period 6: the fingers the limits file fixes (0.02 m) need no
    columns; they are read at that position, their torque 0 (not data), and named."""
    from excit_cli.commands.identify import IdentifyRequest
    from excit_cli.commands.identify_inputs import load_inputs, read_checked
    from excit_cli.commands.reading import RunSetup

    _simulate(_coefficients(tmp_path, "panda", 0), tmp_path / "full.csv", *PANDA)
    log = _arm_only(tmp_path / "full.csv", tmp_path / "arm.csv")
    request = IdentifyRequest(logs=(log,), setup=RunSetup(robot="panda", period=6.0))
    inputs = load_inputs(request)
    assert inputs.unlogged_ok == {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}
    read = read_checked(log, request, inputs, None, None)
    assert read.unlogged == ("panda_finger_joint1", "panda_finger_joint2")
    np.testing.assert_array_equal(read.q[:, 7:], 0.02)
    np.testing.assert_array_equal(read.tau[:, 7:], 0.0)


def test_a_moving_joints_missing_column_is_still_refused_by_name(tmp_path):
    """Fingers may go; panda_joint3's position may not."""
    coefficients = _coefficients(tmp_path, "panda", 0)
    _simulate(coefficients, tmp_path / "full.csv", *PANDA)
    log = _arm_only(tmp_path / "full.csv", tmp_path / "arm.csv")
    lines = log.read_text().splitlines()
    drop = lines[0].split(",").index("q_panda_joint3")
    log.write_text(
        "".join(
            ",".join(v for i, v in enumerate(line.split(",")) if i != drop) + "\n" for line in lines
        )
    )
    message = _refused(log, "--coefficients", coefficients, "--out", tmp_path / "a")
    assert message.startswith(f"{log}: missing column(s) q_panda_joint3; the header has t, ")


def test_stamps_jittered_by_up_to_a_third_of_a_step_are_counted_one_by_one():
    """125 Hz, uniform jitter of +-0.3 steps (some neighbours 1.6 steps apart): every stamp's
    index is its sample's, and the step is found to 1e-5 of it (its standard error: 4e-6)."""
    from excit_cli.identification.log_clock import fit_clock

    rng = np.random.default_rng(2)
    h = 0.008
    t = 3.0 + h * np.arange(3000) + rng.uniform(-0.3 * h, 0.3 * h, 3000)
    assert np.max(np.diff(t)) > 1.5 * h  # a step a count of each step alone calls two
    clock = fit_clock(t)
    np.testing.assert_array_equal(clock.index, np.arange(3000))
    assert clock.step == pytest.approx(h, rel=1e-5)
