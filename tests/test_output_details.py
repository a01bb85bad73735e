"""Small output details: clean t, no -0, null at_t0, margins within tolerance shown as met."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from rich.console import Console
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.cli.views import margins_table
from excit_cli.domain.limits import JointLimits
from excit_cli.files.outputs import coefficients_yaml, margins_csv, motion_csv, trajectory_csv
from excit_cli.trajectory.constraints import Margins
from excit_cli.trajectory.fourier import FourierCoefficients
from excit_cli.trajectory.moves import rest_to_rest
from tests.conftest import random_coefficients

runner = CliRunner()


def test_trajectory_csv_writes_t_as_the_decimal_multiple_of_the_output_period():
    """At 1 ms over 18 s the last t reads 17.999 (not 17.998999999999999), the first 0."""
    coeffs = random_coefficients(seed=1, n=2, period=18.0)
    lines = trajectory_csv(coeffs, ("a", "b"), 0.001, 1).splitlines()
    t = [line.split(",", 1)[0] for line in lines[1:]]
    assert (t[0], t[1], t[8], t[-1], len(t)) == ("0", "0.001", "0.008", "17.999", 18000)
    assert all(len(v.split(".")[-1]) <= 3 for v in t)


def test_the_default_period_and_step_write_t_with_three_decimals_at_most():
    """6 s at 8 ms: t = 0.008 (was 0.0080000000000000002), ..., 5.992; q keeps 17 digits."""
    coeffs = random_coefficients(seed=2, n=1, period=6.0)
    rows = [line.split(",") for line in trajectory_csv(coeffs, ("a",), 0.008, 1).splitlines()[1:]]
    assert [r[0] for r in rows[:3]] == ["0", "0.008", "0.016"] and rows[-1][0] == "5.992"
    assert float(rows[1][1]) == coeffs.evaluate(np.array([0.008]))[0][0, 0]


def test_an_approach_toward_smaller_angles_writes_no_negative_zero(co605):
    """A move down every joint rests at both ends: its zeros are written 0, never -0."""
    _, limits = co605
    start = 0.5 * (limits.q_min + limits.q_max) + 0.1
    end = start - 0.2
    move = rest_to_rest(start, end, limits, step=0.002)
    text = motion_csv(*move.samples(0.002), limits.joint_names, 0.002)
    cells = [c for line in text.splitlines()[1:] for c in line.split(",")]
    assert "-0" not in cells and cells.count("0") >= 2 * 2 * len(start)


def _touching(limits: JointLimits) -> Margins:
    """Margins of a motion 5e-14 rad past joint1's upper bound, at rest at t=0."""
    idx = limits.moving
    q_hi = limits.q_max[idx].copy()
    q_hi[0] += 5e-14
    q_lo = limits.q_min[idx] + 0.1
    v, a = 0.5 * limits.qd_max[idx], 0.5 * limits.qdd_max[idx]
    zero = np.zeros(len(idx))
    return Margins.from_extrema(limits, [q_hi, v, a], [q_lo, -v, -a], zero, zero)


def test_a_margin_within_the_tolerance_shows_as_met_in_the_terminal(co605):
    """UM = -5e-14 rad is within 1e-9 of the range: the table shows 0.00, the check passes."""
    _, limits = co605
    margins = _touching(limits)
    assert margins.violations() == []
    assert "joint1,position,deg,,-160,160,-2.875221432e-12," in margins_csv(margins, limits)
    buffer = io.StringIO()
    Console(file=buffer, width=80).print(margins_table(margins, limits, "m"))
    text = buffer.getvalue()
    assert "│ joint1 │ pos. │ deg     │      - │   0.00 │" in text and "-0.00" not in text


def test_check_json_gives_null_for_the_position_at_t0(tmp_path, co605):
    """`check --json`: position rows have at_t0 null (no start condition), others a number."""
    _, limits = co605
    n = len(limits.joint_names)
    middle = 0.5 * (limits.q_min + limits.q_max)
    still = FourierCoefficients(np.zeros((n, 4)), np.zeros((n, 4)), middle, *np.zeros((2, n)), 6.0)
    path = tmp_path / "coefficients.yaml"
    path.write_text(coefficients_yaml(still, limits))
    args = ["check", str(path), "--limits", str(limits.path), "--json"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)["margins"]
    assert {r["at_t0"] is None for r in rows if r["quantity"] == "position"} == {True}
    assert {r["at_t0"] for r in rows if r["quantity"] != "position"} == {0.0}


def test_report_settings_give_the_runs_budget_as_the_optimizer_entry_does(tmp_path):
    """settings.budget is the budget the run had (N_pop (1 + 2 N_iter)), not null."""
    out = tmp_path / "run"
    args = ["optimize", "--population", "2", "--iterations", "1", "--no-plots", "--out", str(out)]
    assert runner.invoke(app, args).exit_code == 0
    report = json.loads((out / "report.json").read_text())
    assert report["settings"]["budget"] == report["optimizer"]["budget"] == 6


@pytest.mark.parametrize(
    ("rows", "violation"),
    [
        (  # qd steps 0 -> 1 rad/s in 8 ms, the qdd column says 0
            ({"t": 0}, {"t": 0.008, "q_joint1": 0.004, "qd_joint1": 1.0}),
            ["joint1: acceleration upper bound exceeded by 118"],
        ),
        (  # qd at 1.92 rad/s (bound 110 deg/s = 1.91986), q rising at 1.93125 rad/s
            ({"t": 0, "qd_joint1": 1.92}, {"t": 0.008, "q_joint1": 0.01545, "qd_joint1": 1.92}),
            [
                "joint1: velocity upper bound exceeded by 0.0114",
                "joint1: initial velocity is 1.92, not 0",
            ],
        ),
    ],
)
def test_check_holds_the_differences_of_rows_to_the_bounds(tmp_path, rows, violation):
    """A CSV whose columns stay inside the bounds but whose rows move faster: exit 3."""
    from tests.bad_inputs_verdicts import table

    path = tmp_path / "t.csv"
    path.write_text(table(*rows))
    result = runner.invoke(app, ["check", str(path), "--robot", "co605", "--json"])
    assert result.exit_code == 3, result.output
    assert json.loads(result.stdout)["violations"] == violation
