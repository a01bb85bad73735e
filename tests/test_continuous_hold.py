"""A continuous joint held near +-pi is compared with its hold modulo a turn (issue 26, item 5).

An encoder of a continuous joint (URDF type continuous) reports its angle in [-pi, pi): held at
3.14 rad it may log -3.14. co605 with joint6 made continuous, a 3-period log of a trajectory
with joint6's column replaced by a constant angle (its torques are not a held joint's, which
the hold check does not look at).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.simulate import SimulationSettings, simulate_log
from excit_cli.dynamics.drives import DriveValues
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.inputs import resolve_inputs
from tests.conftest import ROOT

runner = CliRunner()
CONTINUOUS = (
    (ROOT / "robots" / "co605.urdf")
    .read_text()
    .replace('<joint name="joint6" type="revolute">', '<joint name="joint6" type="continuous">')
)
HINT = (
    "beyond the 0.573 deg --hold-tolerance allows: was the log recorded at that hold? a payload "
    "fitted at the declared pose would be wrong"
)


@pytest.fixture(scope="module")
def simulated(tmp_path_factory) -> str:
    """A 3-period co605 log at 100 Hz of a TLBO trajectory (seed 0), as text."""
    robot, limits = resolve_inputs("co605", None, None)
    problem = build_problem(robot, limits, ExcitationSettings())
    coeffs = solve(problem, TLBOSettings(2, 1), seed=0).coefficients
    path = tmp_path_factory.mktemp("log") / "log.csv"
    simulate_log(robot, coeffs, DriveValues.zeros(6), SimulationSettings(rate=100, periods=3), path)
    return path.read_text()


def _files(folder: Path, simulated: str, logged: float) -> tuple[Path, Path]:
    """The continuous URDF and the log with joint6 logged at ``logged`` [rad] throughout."""
    lines = simulated.splitlines()
    k = lines[0].split(",").index("q_joint6")
    rows = []
    for line in lines[1:]:
        cells = line.split(",")
        cells[k] = repr(logged)
        rows.append(",".join(cells))
    log = folder / "log.csv"
    log.write_text("\n".join([lines[0], *rows]) + "\n")
    urdf = folder / "co605_continuous.urdf"
    urdf.write_text(CONTINUOUS)
    return urdf, log


def _identify(urdf: Path | None, log: Path, hold: float, out: Path):
    robot = ["--urdf", str(urdf)] if urdf is not None else ["--robot", "co605"]
    args = [str(log), "--period", "6", *robot, "--hold", f"joint6={hold!r}", "--estimator", "wls"]
    return runner.invoke(app, ["identify", *args, "--no-plots", "--out", str(out)])


def test_a_continuous_joint_held_at_pi_and_logged_at_minus_pi_is_at_its_hold(tmp_path, simulated):
    urdf, log = _files(tmp_path, simulated, -3.14159)
    result = _identify(urdf, log, 3.14159, tmp_path / "id")
    assert result.exit_code == 0, result.stderr
    assert (tmp_path / "id" / "parameters.yaml").is_file()


@pytest.mark.parametrize(
    ("hold_deg", "logged_deg", "shown"), [(179.0, -176.0, "179"), (-179.0, 176.0, "-179")]
)
def test_a_continuous_joint_5_deg_off_across_the_wrap_is_refused_as_5_deg(
    tmp_path, simulated, hold_deg, logged_deg, shown
):
    """Held at +-179 deg, logged at -+176: 5 deg off (not 355), refused with that figure."""
    urdf, log = _files(tmp_path, simulated, math.radians(logged_deg))
    result = _identify(urdf, log, math.radians(hold_deg), tmp_path / "id")
    assert result.exit_code == 2, result.stderr
    assert result.stderr.strip() == (
        f"error: {log}: joint6 is held at {shown} deg by --hold but logged up to 5 deg from "
        f"there, {HINT}"
    )
    assert not (tmp_path / "id").exists()


def test_a_revolute_joint_is_compared_without_wrapping(tmp_path, simulated):
    """The shipped co605, joint6 revolute: -176 deg is 355 deg from a hold at 179 deg."""
    _, log = _files(tmp_path, simulated, math.radians(-176.0))
    result = _identify(None, log, math.radians(179.0), tmp_path / "id")
    assert result.exit_code == 2, result.stderr
    assert result.stderr.strip() == (
        f"error: {log}: joint6 is held at 179 deg by --hold but logged up to 355 deg from there, "
        f"{HINT}"
    )
