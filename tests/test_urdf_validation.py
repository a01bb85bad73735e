"""URDF validation before pinocchio (issue 11): bad co605.urdf edits are refused in one line
naming the link or joint and the value; real URDFs still load as they did."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.dynamics.robot import load_robot
from excit_cli.errors import ConfigError, UrdfError
from excit_cli.files.limits import load_limits
from excit_cli.files.resources import find_robot
from tests.bad_inputs_urdf import (
    CO605_TEXT,
    JOINT1_AXIS,
    JOINT3_ENTRY,
    JOINT3_LIMITS,
    LINK3_MASS,
    LOOP,
    URDF_EDITS,
)
from tests.conftest import ROOT

BODY = ROOT / "configs" / "co605_body.yaml"
EXCIT = [sys.executable, "-m", "excit_cli"]
LINK3_INERTIA = 'ixx="0.0219042" ixy="0" ixz="0" iyy="0.004375" iyz="-0.0008" izz="0.0219042"'
# Principal moments 0.001, 0.001, 0.01: PSD but Ixx + Iyy < Izz (pr2's sensor_mount_link).
THIN_DISC = 'ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"'
runner = CliRunner()


def _edited(tmp_path: Path, *edits: tuple[str, str], name: str = "r.urdf") -> Path:
    text = CO605_TEXT
    for old, new in edits:
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def _rnea(model: pin.Model) -> np.ndarray:
    """Torques at a fixed non-trivial state (continuous joints at their neutral angle)."""
    q = pin.neutral(model) if model.nq != model.nv else np.full(model.nq, 0.3)
    v, a = np.full(model.nv, 0.5), np.full(model.nv, 0.7)
    return pin.rnea(model, model.createData(), q, v, a)


@pytest.mark.parametrize(
    ("case", "old", "new", "message"), URDF_EDITS, ids=[e[0] for e in URDF_EDITS]
)
def test_bad_urdf_is_refused_by_load_robot_with_the_exact_message(
    tmp_path, case, old, new, message
):
    """load_robot raises UrdfError '<path>: <message>' and nothing reaches file descriptor 2."""
    path = _edited(tmp_path, (old, new))
    with pytest.raises(UrdfError) as err:
        load_robot(path)
    assert str(err.value) == f"{path}: {message}"


def test_urdfdom_text_never_reaches_stderr_and_stderr_works_after(tmp_path, capfd):
    """urdfdom's C++ errors are captured at the descriptor level, which is restored afterwards."""
    path = _edited(tmp_path, (LINK3_MASS, ""))
    with pytest.raises(UrdfError, match="urdfdom: Inertial element must have a mass element"):
        load_robot(path)
    malformed = tmp_path / "malformed.urdf"
    malformed.write_text("<robot name='x'><link name='a'></robot>")  # <link> never closed
    with pytest.raises(UrdfError) as err:
        load_robot(malformed)
    assert str(err.value) == (
        f"{malformed}: pinocchio cannot build a model (The file {malformed} does not contain a "
        "valid URDF model.) (urdfdom: Error=XML_ERROR_MISMATCHED_ELEMENT ErrorID=14 (0xe) Line "
        "number=1: XMLElement name=link)"
    )
    os.write(2, b"still here\n")
    assert capfd.readouterr().err == "still here\n"


def test_kinematic_loop_exits_2_in_a_subprocess_without_a_segfault(tmp_path):
    """The link with two parents (a pinocchio segfault, exit 139) is exit 2 with one line."""
    path = _edited(tmp_path, ("</robot>", LOOP))
    run = subprocess.run(
        # --no-plots: no plot child Python starts beside it (the error comes before any figure)
        [*EXCIT, "optimize", "--urdf", str(path), "--limits", str(BODY), "--no-plots"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert run.returncode == 2
    assert run.stderr == (
        f"error: {path}: link 'link3' has two parent joints ('joint3' and 'loop'): a kinematic "
        "loop; excit needs a tree\n"
    )
    assert not (tmp_path / "excit-out").exists()


def test_locked_urdf_joint_must_be_held(tmp_path):
    """lower == upper locks the joint: moving it is refused, holding it at that value is not."""
    path = _edited(tmp_path, (JOINT3_LIMITS, 'lower="0.5" upper="0.5"'))
    robot = load_robot(path)
    k = robot.index("joint3")
    assert robot.lower[k] == robot.upper[k] == 0.5
    assert robot.is_locked().tolist() == [False, False, True, False, False, False]
    with pytest.raises(ConfigError, match=r"joints\.joint3: the URDF locks 'joint3' at "):
        load_limits(BODY, robot)
    held = tmp_path / "held.yaml"
    held.write_text(BODY.read_text().replace(JOINT3_ENTRY, "joint3: {fixed: 28.64788975654116}"))
    limits = load_limits(held, robot)
    assert limits.fixed[k] and abs(limits.fixed_value[k] - 0.5) <= 1e-12
    held.write_text(BODY.read_text().replace(JOINT3_ENTRY, "joint3: {fixed: 10}"))
    with pytest.raises(ConfigError, match=r"joints\.joint3\.fixed: 10\.0 deg; the URDF locks"):
        load_limits(held, robot)


def test_non_unit_axis_is_normalised_as_pinocchio_does(tmp_path):
    """An axis '0 0 2' loads and gives the same torques as '0 0 1' (urdfdom normalises it)."""
    robot = load_robot(_edited(tmp_path, (JOINT1_AXIS, '<axis xyz="0 0 2"/>')))
    reference = load_robot(ROOT / "robots" / "co605.urdf")
    np.testing.assert_allclose(_rnea(robot.model), _rnea(reference.model), rtol=1e-12, atol=1e-12)


def test_massless_link_loads_without_warning(tmp_path):
    """Zero mass with zero inertia is a massless link: accepted."""
    zero = 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'
    robot = load_robot(_edited(tmp_path, (LINK3_MASS, '<mass value="0"/>'), (LINK3_INERTIA, zero)))
    assert robot.warnings == ()
    assert robot.model.inertias[robot.model.getJointId("joint3")].mass == 0.0


def test_inconsistent_inertia_of_a_moving_link_is_a_one_line_warning(tmp_path):
    """A triangle-inequality violation (found in published URDFs) warns; the CLI prints it."""
    path = _edited(tmp_path, (LINK3_INERTIA, THIN_DISC))
    warning = (
        f"{path}: link 'link3' has a physically inconsistent inertia (principal moments 0.001, "
        "0.001, 0.01 kg m^2 break the triangle inequality); simulated and nominal torques use it "
        "as given"
    )
    assert load_robot(path).warnings == (warning,)
    not_psd = 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="-0.001"'
    assert (
        "not positive semidefinite: principal moments -0.001, 0.01, 0.01 kg m^2"
        in (load_robot(_edited(tmp_path, (LINK3_INERTIA, not_psd), name="psd.urdf")).warnings[0])
    )
    out = tmp_path / "out"
    args = ["optimize", "--urdf", str(path), "--limits", str(BODY), "--out", str(out)]
    result = runner.invoke(app, [*args, "--population", "2", "--iterations", "1", "--no-plots"])
    assert result.exit_code == 0, result.stderr
    assert f"warning: {warning}\n" in result.stderr


def test_links_fixed_to_the_root_are_not_inertia_checked(tmp_path):
    """base_link never moves on a fixed base, so its inertia does not enter the dynamics."""
    base = CO605_TEXT[CO605_TEXT.index('<link name="base_link"') :]
    inertia = base[base.index("<inertia ") : base.index("/>", base.index("<inertia ")) + 2]
    path = _edited(tmp_path, (inertia, f"<inertia {THIN_DISC}/>"))
    assert load_robot(path).warnings == ()


@pytest.mark.parametrize(
    "name",
    ["co605", "scara4", "ur5", "panda", "ur10", "z1", "kinova"],
)
def test_shipped_and_example_robot_data_robots_still_load_unchanged(name):
    """The robots the tests use load without warnings, with pinocchio's own model (xArm7 and
    so100 round right angles: tests/test_urdf_rounding.py)."""
    paths = {
        "ur10": "ur_description/urdf/ur10_robot.urdf",
        "z1": "z1_description/urdf/z1.urdf",
        "kinova": "kinova_description/robots/kinova.urdf",
    }
    if name in paths:
        share = Path(str(find_robot("ur5").urdf)).parents[2]
        path = share / paths[name]
    else:
        path = Path(str(find_robot(name).urdf))
    robot = load_robot(path)
    direct = pin.buildModelFromUrdf(str(path))
    assert robot.warnings == () and not robot.is_locked().any()
    assert robot.model.nv == direct.nv == robot.n_joints
    np.testing.assert_array_equal(_rnea(robot.model), _rnea(direct))
