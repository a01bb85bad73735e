"""Terminal tables at 80 columns: joints as rows, the longest example-robot-data names whole."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.files.resources import find_robot

runner = CliRunner()
SMALL = ["--population", "2", "--iterations", "1", "--no-plots"]
SHARE = Path(str(find_robot("ur5").urdf)).parents[2]

# Bounds strictly inside each URDF's limits [deg, deg/s, deg/s^2].
KINOVA_LIMITS = """schema: excit.limits/1
units: deg
joints:
  j2s6s200_joint_1: {position: [-170, 170], velocity: [-35, 35], acceleration: [-100, 100]}
  j2s6s200_joint_2: {position: [50, 310], velocity: [-35, 35], acceleration: [-100, 100]}
  j2s6s200_joint_3: {position: [25, 335], velocity: [-35, 35], acceleration: [-100, 100]}
  j2s6s200_joint_4: {position: [-170, 170], velocity: [-45, 45], acceleration: [-150, 150]}
  j2s6s200_joint_5: {position: [35, 325], velocity: [-45, 45], acceleration: [-150, 150]}
  j2s6s200_joint_6: {position: [-170, 170], velocity: [-45, 45], acceleration: [-150, 150]}
"""
UR10_LIMITS = """schema: excit.limits/1
units: deg
joints:
""" + "".join(
    f"  {j}: {{position: [-170, 170], velocity: [-100, 100], acceleration: [-300, 300]}}\n"
    for j in (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    )
)
ROBOTS = {
    "kinova": ("kinova_description/robots/kinova.urdf", KINOVA_LIMITS),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", UR10_LIMITS),
}


Run = tuple[str, list[str], Path, Path]


def _optimize(folder: Path, name: str) -> Run:
    """optimize at 80 columns: its stdout, the joints, the limits file and the output folder."""
    urdf, limits_text = ROBOTS[name]
    limits = folder / f"{name}.yaml"
    limits.write_text(limits_text)
    args = ["optimize", *SMALL, "--urdf", str(SHARE / urdf), "--limits", str(limits)]
    result = runner.invoke(app, [*args, "--out", str(folder / "out")], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.output
    names = [line.split()[0] for line in limits_text.splitlines() if line.startswith("  ")]
    return result.stdout, [n.rstrip(":") for n in names], limits, folder / "out"


@pytest.fixture(scope="module")
def optimized(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], Run]:
    """One optimize run per robot for the whole module."""
    runs: dict[str, Run] = {}

    def run(name: str) -> Run:
        if name not in runs:
            runs[name] = _optimize(tmp_path_factory.mktemp(name), name)
        return runs[name]

    return run


def _fits_with_whole_names(text: str, joints: list[str]) -> None:
    tables = [line for line in text.splitlines() if not line.startswith("written to ")]
    assert max(len(line) for line in tables) <= 80
    assert "…" not in text
    for joint in joints:
        assert sum(f"│ {joint} " in line for line in text.splitlines()) == 1, joint


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_the_margins_table_of_optimize_fits_80_columns_with_whole_joint_names(optimized, name):
    """Kinova's j2s6s200_joint_1 and UR10's shoulder_pan_joint each head one row, uncut."""
    stdout, joints, _, _ = optimized(name)
    _fits_with_whole_names(stdout, joints)
    assert f"│ {joints[1]} │ pos. │ deg     │      - │" in stdout


def test_the_margins_table_of_check_fits_80_columns_with_whole_joint_names(optimized):
    """`excit check` of the Kinova run prints the same joints-as-rows table, uncut."""
    _, joints, limits, out = optimized("kinova")
    urdf = str(SHARE / ROBOTS["kinova"][0])
    coefficients = str(out / "coefficients.yaml")
    args = ["check", coefficients, "--limits", str(limits), "--urdf", urdf]
    result = runner.invoke(app, args, env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.output
    _fits_with_whole_names(result.stdout, joints)
    assert result.stdout.rstrip().endswith("OK: every margin is non-negative")


def test_excit_robots_prints_each_urdf_path_whole_at_80_columns():
    """The listing's purpose is the path: every URDF path appears whole, on one line."""
    result = runner.invoke(app, ["robots"], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.output
    for name in ("co605", "scara4", "ur5", "panda"):
        assert f"  URDF         {find_robot(name).urdf}\n" in result.stdout
