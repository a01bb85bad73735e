"""Right angles a URDF rounded are read as exact (issue 24, item 3; docs/design.md, "Rounded
right angles"), and optimize names a base parameter that alone makes cond(H_b) large."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.dynamics.robot import load_robot
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.files.limits import load_limits
from excit_cli.files.resources import find_robot
from tests.conftest import ROOT

CO605 = ROOT / "robots" / "co605.urdf"
CO605_BODY = ROOT / "configs" / "co605_body.yaml"
# joint4's origin and axis, joint2's origin, as co605.urdf writes them
JOINT4 = 'xyz="0 -0.4 0" rpy="1.5707963267948966 0 0"/>\n    <axis xyz="0 0 1"/>'
JOINT2 = '<child link="link2"/>\n    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>'
runner = CliRunner()

# xArm7's joints move inside their URDF ranges (joint2 [-2.059, 2.0944], joint4 [-0.19, 3.93],
# joint6 [-1.69, 3.14] rad); a few degrees inside them.
XARM7_LIMITS = """schema: excit.limits/1
units: deg
joints:
  joint1: {position: [-160, 160], velocity: [-110, 110], acceleration: [-400, 400]}
  joint2: {position: [-100, 100], velocity: [-110, 110], acceleration: [-400, 400]}
  joint3: {position: [-160, 160], velocity: [-110, 110], acceleration: [-400, 400]}
  joint4: {position: [0, 200], velocity: [-110, 110], acceleration: [-400, 400]}
  joint5: {position: [-160, 160], velocity: [-140, 140], acceleration: [-600, 600]}
  joint6: {position: [-80, 160], velocity: [-140, 140], acceleration: [-600, 600]}
  joint7: {position: [-160, 160], velocity: [-140, 140], acceleration: [-600, 600]}
"""


def _co605_edited(tmp_path: Path, old: str, new: str) -> Path:
    text = CO605.read_text()
    assert text.count(old) == 1
    path = tmp_path / "co605_edited.urdf"
    path.write_text(text.replace(old, new))
    return path


def _rnea(model: pin.Model) -> np.ndarray:
    q, v, a = np.full(model.nq, 0.3), np.full(model.nv, 0.5), np.full(model.nv, 0.7)
    return pin.rnea(model, model.createData(), q, v, a)


def test_xarm7_as_published_has_the_base_set_and_cond_of_its_exact_right_angle_file(tmp_path):
    """rpy="1.5708" (3.7e-6 rad off pi/2) gives the exact file's base set and cond(H_b)."""
    share = Path(str(find_robot("ur5").urdf)).parents[2]
    published = share / "xarm_description" / "urdf" / "xarm7.urdf"
    text = published.read_text()
    assert 'rpy="1.5708 0 0"' in text
    exact = tmp_path / "xarm7_exact.urdf"
    exact.write_text(text.replace("1.5708", repr(math.pi / 2)))
    (tmp_path / "xarm7.yaml").write_text(XARM7_LIMITS)
    problems = []
    for path in (published, exact):
        robot = load_robot(path)
        limits = load_limits(tmp_path / "xarm7.yaml", robot)
        problems.append(build_problem(robot, limits, ExcitationSettings()))
    rounded, right = problems
    assert rounded.base.names == right.base.names
    assert rounded.base.n_base == right.base.n_base
    x = np.random.default_rng(3).normal(scale=0.3, size=right.n_vars)
    assert abs(rounded.objective(x) / right.objective(x) - 1.0) < 0.05


def test_a_rounded_right_angle_is_read_as_exact_with_one_warning_naming_its_joint(tmp_path):
    """co605 with joint4's rpy written 1.5708: one line naming joint4; the exact model."""
    path = _co605_edited(tmp_path, JOINT4, JOINT4.replace("1.5707963267948966", "1.5708"))
    robot = load_robot(path)
    (warning,) = robot.warnings
    assert "'joint4'" in warning and "'joint2'" not in warning and "\n" not in warning
    assert "read as exact right angles" in warning
    np.testing.assert_array_equal(_rnea(robot.model), _rnea(load_robot(CO605).model))


def test_an_axis_rounded_off_a_coordinate_axis_is_read_as_that_axis(tmp_path):
    """joint4's axis 'z' written (5e-5, 0, 1): a warning naming joint4, the exact z axis."""
    path = _co605_edited(tmp_path, JOINT4, JOINT4.replace('"0 0 1"', '"0.00005 0 1"'))
    robot = load_robot(path)
    (warning,) = robot.warnings
    assert "'joint4'" in warning
    assert robot.model.joints[4].shortname() == "JointModelRZ"
    np.testing.assert_array_equal(_rnea(robot.model), _rnea(load_robot(CO605).model))


def test_an_angle_beyond_the_tolerance_is_kept_as_written_without_a_warning(tmp_path):
    """1.571 is 2.0e-4 rad off pi/2, above the 1e-4 rad tolerance: the file's own model."""
    path = _co605_edited(tmp_path, JOINT4, JOINT4.replace("1.5707963267948966", "1.571"))
    robot = load_robot(path)
    assert robot.warnings == ()
    np.testing.assert_array_equal(_rnea(robot.model), _rnea(pin.buildModelFromUrdf(str(path))))


def test_optimize_names_the_base_parameter_that_alone_makes_cond_large(tmp_path):
    """joint2 at -1.571 rad (beyond the tolerance): one more base parameter than co605's, and
    the warning names a joint-2 parameter whose removal divides cond(H_b) by 100 or more."""
    path = _co605_edited(tmp_path, JOINT2, JOINT2.replace("-1.5707963267948966", "-1.571"))
    args = ["optimize", "--population", "2", "--iterations", "1", "--no-plots", "--json"]
    out = str(tmp_path / "o")
    result = runner.invoke(
        app, [*args, "--urdf", str(path), "--limits", str(CO605_BODY), "--out", out]
    )
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    robot = load_robot(CO605)
    exact = build_problem(robot, load_limits(CO605_BODY, robot), ExcitationSettings()).base
    assert report["n_base"] == exact.n_base + 1
    (warning,) = report["cond_warnings"]
    found = re.match(
        r"base parameter '(\w+)' alone makes cond\(H_b\) (\S+) \((\S+) without", warning
    )
    assert found is not None, warning
    name, cond, without = found.group(1), float(found.group(2)), float(found.group(3))
    assert name.rstrip("R").endswith("2") and name in report["base_parameters"]
    assert cond == pytest.approx(report["cond"], rel=1e-2) and cond >= 100 * without
    assert f"warning: base parameter '{name}' alone" in " ".join(result.stderr.split())
