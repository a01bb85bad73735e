"""Limits YAML: units, fixed joints, and the messages for bad files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from excit_cli.errors import ConfigError
from excit_cli.files.limits import load_limits, parse_limits

CO605_TABLE_I = {
    "joint1": ([-160, 160], 110, 380),
    "joint2": ([-160, -30], 110, 380),
    "joint3": ([-20, 220], 230, 780),
    "joint4": ([-170, 170], 230, 780),
    "joint5": ([-115, 115], 230, 780),
    "joint6": ([-170, 170], 230, 780),
}


def _doc(**overrides):
    joints = {
        name: {"position": list(p), "velocity": v, "acceleration": a}
        for name, (p, v, a) in CO605_TABLE_I.items()
    }
    joints.update(overrides)
    return {"units": "deg", "joints": joints}


def test_table_i_config_is_read_in_si(co605):
    """configs/co605_body.yaml is Table I, converted from degrees to radians."""
    _, limits = co605
    np.testing.assert_allclose(np.degrees(limits.q_min), [-160, -160, -20, -170, -115, -170])
    np.testing.assert_allclose(np.degrees(limits.q_max), [160, -30, 220, 170, 115, 170])
    np.testing.assert_allclose(np.degrees(limits.qd_max), [110, 110, 230, 230, 230, 230])
    np.testing.assert_allclose(np.degrees(limits.qdd_max), [380, 380, 780, 780, 780, 780])
    assert not limits.fixed.any() and limits.warnings == ()


def test_fixed_joints_hold_their_value_and_take_no_bounds(co605):
    """{fixed: 82} (Table XIII) holds joint 1 at 82 deg."""
    robot, _ = co605
    limits = parse_limits(_doc(joint1={"fixed": 82}), robot)
    assert limits.fixed.tolist() == [True] + [False] * 5
    assert limits.fixed_value[0] == pytest.approx(math.radians(82))
    assert limits.moving.tolist() == [1, 2, 3, 4, 5]


def test_prismatic_joints_are_in_metres_whatever_the_units(scara4):
    """scara4's joint 3 bounds are read as metres although units: deg."""
    _, limits = scara4
    assert limits.units == "deg" and limits.prismatic.tolist() == [False, False, True, False]
    assert limits.q_min[2] == pytest.approx(-0.19) and limits.qd_max[2] == pytest.approx(0.5)
    assert limits.unit_names(2) == ("m", "m/s", "m/s^2")


def test_a_range_wider_than_the_urdf_is_intersected_with_a_warning(co605):
    """The URDF's own limit wins and the user is told which."""
    robot, _ = co605
    limits = parse_limits(
        _doc(joint1={"position": [-200, 160], "velocity": 110, "acceleration": 380}), robot
    )
    assert math.degrees(limits.q_min[0]) == pytest.approx(-170.0, abs=1e-4)
    assert limits.warnings == (
        "joints.joint1.position is wider than the URDF limits; using the "
        "intersection [-170, 160] deg (the URDF wins)",
    )


def test_an_asymmetric_velocity_interval_is_narrowed_to_symmetric(co605):
    """[-100, 110] becomes [-100, 100], with a warning."""
    robot, _ = co605
    limits = parse_limits(
        _doc(joint2={"position": [-160, -30], "velocity": [-100, 110], "acceleration": 380}), robot
    )
    assert math.degrees(limits.qd_max[1]) == pytest.approx(100.0)
    assert limits.warnings == (
        "joints.joint2.velocity: [-100, 110] is not symmetric; narrowed to [-100, 100] deg/s",
    )


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        (
            _doc(joint7={"fixed": 0}),
            "limits: joint 'joint7' is not in the URDF (did you mean "
            "'joint6'?); its joints are: joint1, joint2, joint3, joint4, joint5, joint6",
        ),
        (
            {"units": "deg", "joints": {"joint1": {"fixed": 0}}},
            "limits: no bounds for joint(s) joint2, joint3, joint4, joint5, joint6; give each a "
            "position/velocity/acceleration entry or hold it still with {fixed: value} (or --hold "
            "joint=value)",
        ),
        ({**_doc(), "units": "degrees"}, "limits: units: 'degrees' is not one of deg, rad"),
        ({**_doc(), "unit": "deg"}, "limits: unknown top-level key 'unit' (did you mean 'units'?)"),
        (
            _doc(joint1={"position": [10, 10], "velocity": 1, "acceleration": 1}),
            "limits: joints.joint1.position: min 10 must be below max 10",
        ),
        (
            _doc(joint1={"position": [-10, 10], "velocity": 0, "acceleration": 1}),
            "limits: joints.joint1.velocity: the bound must be positive, got 0",
        ),
        (
            _doc(joint1={"position": [-10, 10], "velocity": "fast", "acceleration": 1}),
            "limits: joints.joint1.velocity: expected a number, got 'fast'",
        ),
        (
            _doc(joint1={"position": [-10, 10], "velocity": 1, "acceleraton": 1}),
            "limits: unknown key of joints.joint1 'acceleraton' (did you mean 'acceleration'?)",
        ),
        (
            _doc(joint1={"fixed": 175}),
            "limits: joints.joint1.fixed: 175 deg is outside the URDF limits [-170, 170] deg",
        ),
    ],
)
def test_bad_limits_are_refused_with_a_message_naming_the_key_and_the_fix(co605, doc, message):
    """Each mistake gets one line that says where it is and what is valid."""
    robot, _ = co605
    with pytest.raises(ConfigError) as err:
        parse_limits(doc, robot)
    assert str(err.value) == message


def test_duplicate_joints_in_the_yaml_are_refused(co605, tmp_path: Path):
    """PyYAML would silently keep the last; excit says which key is duplicated."""
    robot, _ = co605
    path = tmp_path / "dup.yaml"
    path.write_text("units: deg\njoints:\n  joint1: {fixed: 0}\n  joint1: {fixed: 1}\n")
    with pytest.raises(
        ConfigError,
        match=r"dup.yaml: malformed YAML at line 4, column 3: "
        "duplicate key 'joint1'",
    ):
        load_limits(path, robot)


def test_a_moving_mimic_joint_is_not_supported():
    """Panda's finger joint2 mimics joint1 in the URDF: moving it is refused."""
    from tests.conftest import robot_and_limits

    robot, limits = robot_and_limits("panda")
    assert robot.mimic == {"panda_finger_joint2": ("panda_finger_joint1", 1.0, 0.0)}
    name = "panda_finger_joint2"
    doc = {
        "units": "rad",
        "joints": {
            n: {"fixed": float(limits.fixed_value[k])}
            if limits.fixed[k]
            else {
                "position": [float(limits.q_min[k]), float(limits.q_max[k])],
                "velocity": float(limits.qd_max[k]),
                "acceleration": float(limits.qdd_max[k]),
            }
            for k, n in enumerate(robot.joint_names)
        },
    }
    doc["joints"][name] = {"position": [0.0, 0.03], "velocity": 0.1, "acceleration": 0.1}
    with pytest.raises(ConfigError, match=f"'{name}' is a URDF mimic joint of"):
        parse_limits(doc, robot)
