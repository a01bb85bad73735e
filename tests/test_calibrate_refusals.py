"""calibrate and the paired identify refuse a confident wrong answer (issue 26, items 3 and 5):
torques that point the wrong way (the logs swapped, a torque column of the opposite sign) and a
held joint logged away from its declared hold. On the field logs of tests/test_calibrate.py."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from tests.field_logs import FieldRun, coefficients_file, field_log
from tests.test_calibrate import NOMINAL_TEXT, _logs

runner = CliRunner()
READ = ["--robot", "co605", "--non-periodic", "--cutoff", "4", "--no-plots"]


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[str, Path]:
    return _logs(str(tmp_path_factory.mktemp("field")))


def _edited(path: Path, column: str, edit, folder: Path) -> Path:
    """A copy of a field log in ``folder`` with one column replaced by ``edit(column)``."""
    header = path.read_text().split("\n", 1)[0]
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    k = header.split(",").index(column)
    table[:, k] = edit(table[:, k])
    copy = folder / f"{path.stem}_{column}.csv"
    np.savetxt(copy, table, fmt="%.10g", delimiter=",", header=header, comments="")
    return copy


def _negated(logs, pair: tuple[str, str], joint: str, folder: Path) -> tuple[Path, Path]:
    """Copies of a loaded and an unloaded field log with ``joint``'s torques negated in both."""
    loaded, unloaded = (_edited(logs[k], f"tau_{joint}", np.negative, folder) for k in pair)
    return loaded, unloaded


def _calibrate(loaded: Path, unloaded: Path, out: Path, *extra: str):
    args = [str(loaded), "--unloaded-log", str(unloaded), "--payload-mass", "2.8"]
    scale = ["--torque-scale", NOMINAL_TEXT, "--out", str(out)]
    return runner.invoke(app, ["calibrate", *args, *scale, *READ, *extra])


def _identify(loaded: Path, unloaded: Path, out: Path, *extra: str):
    args = [str(loaded), "--model", "payload", "--unloaded-log", str(unloaded), "--no-offsets"]
    scale = ["--torque-scale", NOMINAL_TEXT, "--out", str(out)]
    return runner.invoke(app, ["identify", *args, *scale, *READ, *extra])


def _refused(result, out: Path) -> str:
    """The one line of a refusal (exit 2, no output folder left)."""
    assert result.exit_code == 2, result.stderr
    assert not out.exists()
    (line,) = result.stderr.strip().splitlines()
    return line


SWAPPED = (
    "the loaded and unloaded logs look swapped (the log with the payload comes first, the one "
    "without it goes to --unloaded-log)"
)


def _turned(joint: str) -> str:
    return (
        f"the torque column of {joint} looks logged with the opposite sign (a drive's sign "
        "convention): negate it in both logs (--torque-scale takes positive gains only)"
    )


def test_calibrate_refuses_swapped_logs_naming_every_negative_gain(logs, tmp_path):
    """Loaded and unloaded swapped: every fitted gain factor negated, refused as a swap."""
    out = tmp_path / "cal"
    result = _calibrate(logs["cal_unloaded"], logs["cal_loaded"], out)
    assert _refused(result, out) == (
        "error: the fitted gain factor k / nominal is negative for joint3 (-0.906, std 0.0014), "
        "joint4 (-1.09, std 0.0066), joint5 (-0.903, std 0.0037), joint6 (-1.11, std 0.01): "
        f"{SWAPPED}"
    )


def test_calibrate_refuses_one_torque_column_of_the_opposite_sign(logs, tmp_path):
    """joint4's torques negated in both logs: only its gain is negative, its column is named."""
    pair = _negated(logs, ("cal_loaded", "cal_unloaded"), "joint4", tmp_path)
    out = tmp_path / "cal"
    assert _refused(_calibrate(*pair, out), out) == (
        "error: the fitted gain factor k / nominal is negative for joint4 (-1.09, std 0.0066): "
        f"{_turned('joint4')}"
    )


def test_identify_refuses_swapped_logs_by_their_negative_mass(logs, tmp_path):
    """identify --unloaded-log with the runs swapped: the unconstrained mass is -2.9 kg."""
    out = tmp_path / "id"
    result = _identify(logs["unloaded"], logs["loaded"], out)
    assert _refused(result, out) == (
        "error: the payload difference fit gives a negative mass (-2.88 kg, std 0.0075 kg, "
        f"least squares without the consistency constraint): {SWAPPED}, or torques logged with "
        "the opposite sign (every one, or those of the joints carrying most of the payload's "
        "torque)"
    )


def test_identify_refuses_a_difference_torque_pointing_against_the_payload(logs, tmp_path):
    """joint5's torques negated in both logs: its difference against the payload's, cosine -1."""
    pair = _negated(logs, ("loaded", "unloaded"), "joint5", tmp_path)
    out = tmp_path / "id"
    assert _refused(_identify(*pair, out), out) == (
        "error: the loaded-minus-unloaded torques point against the fitted payload's torque on "
        f"joint5 (-0.99) (cosine below -0.5): {_turned('joint5')}"
    )


@pytest.fixture(scope="module")
def held(logs, tmp_path_factory) -> dict[str, Path]:
    """The coefficients file (joints 1 and 2 held) and the loaded log with joint1 5 deg off."""
    folder = tmp_path_factory.mktemp("held")
    off = _edited(logs["loaded"], "q_joint1", lambda q: q + np.radians(5.0), folder)
    return {"coefficients": coefficients_file(folder), "off": off}


def test_identify_refuses_a_held_joint_logged_5_deg_from_its_hold(logs, held, tmp_path):
    """joint1 held at 82 deg by the coefficients, logged at 87: refused with both figures."""
    out = tmp_path / "id"
    result = _identify(held["off"], logs["unloaded"], out, "--coefficients", held["coefficients"])
    assert _refused(result, out) == (
        f"error: {held['off']}: joint1 is held at 82 deg by the coefficients file but logged up "
        "to 5 deg from there, beyond the 0.573 deg --hold-tolerance allows: was the log recorded "
        "at that hold? a payload fitted at the declared pose would be wrong"
    )


def test_calibrate_refuses_an_unloaded_log_whose_held_joint_is_off(logs, held, tmp_path):
    """The unloaded run's joint2 0.02 rad (1.15 deg) below its hold: refused too."""
    unloaded = _edited(logs["cal_unloaded"], "q_joint2", lambda q: q - 0.02, tmp_path)
    out = tmp_path / "cal"
    result = _calibrate(logs["cal_loaded"], unloaded, out, "--coefficients", held["coefficients"])
    assert _refused(result, out) == (
        f"error: {unloaded}: joint2 is held at -107 deg by the coefficients file but logged up "
        "to 1.15 deg from there, beyond the 0.573 deg --hold-tolerance allows: was the log "
        "recorded at that hold? a payload fitted at the declared pose would be wrong"
    )


def test_hold_tolerance_lets_a_log_within_it_through(logs, held, tmp_path):
    """--hold-tolerance 0.1 rad (5.7 deg): the 5 deg log is identified (exit 0)."""
    coefficients = ("--coefficients", str(held["coefficients"]))
    extra = (*coefficients, "--hold-tolerance", "0.1", "--estimator", "wls")
    result = _identify(held["off"], logs["unloaded"], tmp_path / "id", *extra)
    assert result.exit_code == 0, result.stderr


@pytest.mark.parametrize(
    ("rate", "every"), [(50.0, "every 20 ms (50 Hz)"), (200.0, "every 5 ms (200 Hz)")]
)
def test_identify_refuses_an_unloaded_run_logged_at_another_rate(logs, tmp_path, rate, every):
    """The unloaded run at half (or twice) the loaded run's 100 Hz: both rates named, where the
    window that pairing left had been refused as "fewer than two whole periods"."""
    unloaded = field_log(
        tmp_path / "other_rate.csv", FieldRun(delay=5.7, clock=3.0, seed=4, rate=rate)
    )
    out = tmp_path / "id"
    assert _refused(_identify(logs["loaded"], unloaded, out), out) == (
        f"error: {unloaded}: the unloaded run is logged {every}, the loaded run {logs['loaded']} "
        "every 10 ms (100 Hz): the runs are paired sample for sample, so log both at the same rate"
    )


def test_calibrate_refuses_an_unloaded_run_logged_at_half_the_rate(logs, tmp_path):
    unloaded = field_log(tmp_path / "half.csv", FieldRun(delay=4.7, clock=7.0, seed=2, rate=50.0))
    out = tmp_path / "cal"
    assert _refused(_calibrate(logs["cal_loaded"], unloaded, out), out) == (
        f"error: {unloaded}: the unloaded run is logged every 20 ms (50 Hz), the loaded run "
        f"{logs['cal_loaded']} every 10 ms (100 Hz): the runs are paired sample for sample, so "
        "log both at the same rate"
    )
