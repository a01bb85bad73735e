"""The checks of a fitted payload (calibrate's warnings): which consistency test fails, reach."""

from __future__ import annotations

import numpy as np
import pytest

from excit_cli.dynamics.inertia import pinocchio_from_matrix
from excit_cli.errors import TorqueSignError
from excit_cli.identification.payload_checks import (
    check_gain_signs,
    com_reach,
    consistency_problem,
    payload_check_warnings,
)

COM = np.array([0.05, 0.04, 0.08])  # [m]


def _parameters(mass: float, com: np.ndarray, about_com: np.ndarray) -> np.ndarray:
    """[M, M c, inertia about the origin] of a body (parallel axis theorem)."""
    about_origin = about_com + mass * (float(com @ com) * np.eye(3) - np.outer(com, com))
    return np.concatenate([[mass], mass * com, pinocchio_from_matrix(about_origin)])


@pytest.mark.parametrize(
    ("mass", "moments", "problem"),
    [
        (2.8, (0.012, 0.010, 0.006), ""),
        (2.8, (0.0, 0.0, 0.0), ""),  # a point mass: on the boundary, consistent
        (-1.0, (0.012, 0.010, 0.006), "its mass is -1 kg, not above 0"),
        (
            2.8,
            (0.012, 0.010, -0.002),
            "a principal moment of inertia about its com is negative (-0.002, 0.01, 0.012 kg m^2)",
        ),
        (
            2.8,
            (0.001, 0.002, 0.010),
            "its principal moments about its com (0.001, 0.002, 0.01 kg m^2) break the triangle "
            "inequality (the two smallest must sum to at least the largest)",
        ),
    ],
)
def test_consistency_problem_names_the_test_that_fails(mass, moments, problem):
    """A negative mass, a negative principal moment, a broken triangle inequality: named."""
    assert consistency_problem(_parameters(mass, COM, np.diag(moments))) == problem


def test_an_inconsistent_payload_far_out_gets_both_warnings():
    """2.8 kg, a negative moment, com 166 mm out with a 100 mm reach: both warnings."""
    far = np.array([0.0, 0.0, 0.166])
    x = _parameters(2.8, far, np.diag([0.012, 0.010, -0.002]))
    assert payload_check_warnings(x, "tool0", 0.1, com_given=False) == [
        "the fitted payload is not physically consistent: a principal moment of inertia about "
        "its com is negative (-0.002, 0.01, 0.012 kg m^2); the gains fitted with it are suspect "
        "(check the payload mass, --payload-frame, that the loaded and unloaded logs are not "
        "swapped, or give --payload-com)",
        "the fitted payload's com is 166 mm from the origin of tool0, beyond the 100 mm a "
        "payload of 2.8 kg plausibly reaches (docs/design.md; --max-com-distance sets it): "
        "check --payload-frame, or give --payload-com",
    ]


def test_a_given_com_is_not_warned_about_however_far():
    """--payload-com given: the com is the user's, no reach warning."""
    x = _parameters(2.8, np.array([0.0, 0.0, 0.5]), np.diag([0.012, 0.010, 0.006]))
    assert payload_check_warnings(x, "tool0", com_reach(2.8), com_given=True) == []


def test_the_default_reach_is_a_ball_of_the_mass_at_100_kg_per_m3():
    """com_reach(M) = (3 M / (4 pi 100))^(1/3): 8 times the mass, twice the radius."""
    assert com_reach(2.8) == pytest.approx(0.18837, abs=1e-5)
    assert com_reach(8 * 2.8) == pytest.approx(2 * com_reach(2.8), rel=1e-12)
    assert com_reach(2.8, 0.5) == 0.5


def test_a_negative_gain_within_three_std_is_noise_and_one_beyond_is_refused():
    """-0.2 with std 0.1 (2 std) passes; -0.4 (4 std) names its joint, the others positive."""
    names = ("joint1", "joint2", "joint3")
    std = np.array([np.inf, 0.01, 0.1])  # joint1 not fitted
    check_gain_signs(np.array([np.nan, 1.02, -0.2]), std, names)
    with pytest.raises(TorqueSignError) as refused:
        check_gain_signs(np.array([np.nan, 1.02, -0.4]), std, names)
    assert refused.value.joints == ("joint3",)
    assert refused.value.cause.startswith("the torque column of joint3 looks logged with the")
