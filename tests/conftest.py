"""Shared fixtures: shipped robots, the example-robot-data URDFs, a fixed hypothesis profile."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

from excit_cli.limits import JointLimits, load_limits
from excit_cli.resources import find_robot
from excit_cli.robot import Robot, load_robot

ROOT = Path(__file__).resolve().parents[1]
ASSETS = Path(__file__).parent / "assets"

settings.register_profile("excit", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("excit")


def robot_and_limits(name: str) -> tuple[Robot, JointLimits]:
    entry = find_robot(name)
    assert entry.urdf is not None and entry.body_config is not None
    robot = load_robot(entry.urdf)
    return robot, load_limits(entry.body_config, robot)


@pytest.fixture(scope="session")
def co605() -> tuple[Robot, JointLimits]:
    return robot_and_limits("co605")


@pytest.fixture(scope="session")
def scara4() -> tuple[Robot, JointLimits]:
    return robot_and_limits("scara4")


@pytest.fixture(scope="session", params=["co605", "scara4", "ur5", "panda"])
def any_robot(request: pytest.FixtureRequest) -> tuple[Robot, JointLimits]:
    return robot_and_limits(request.param)
