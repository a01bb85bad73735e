"""Shared fixtures: shipped robots, the example-robot-data URDFs, a fixed hypothesis profile."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from excit_cli.fourier import FourierCoefficients
from excit_cli.limits import JointLimits, load_limits
from excit_cli.resources import find_robot
from excit_cli.robot import Robot, load_robot

ROOT = Path(__file__).resolve().parents[1]
ASSETS = Path(__file__).parent / "assets"

settings.register_profile("excit", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("excit")


def random_coefficients(
    seed: int, n: int = 3, harmonics: int = 4, period: float = 6.0
) -> FourierCoefficients:
    """Unconstrained random coefficients (normal), for tests of the trajectory model."""
    rng = np.random.default_rng(seed)
    return FourierCoefficients(
        rng.normal(size=(n, harmonics)),
        rng.normal(size=(n, harmonics)),
        rng.normal(size=n),
        rng.normal(size=n),
        rng.normal(size=n),
        period,
    )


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
