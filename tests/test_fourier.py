"""The trajectory model (eq. 11-13) and its continuous-time extrema."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from excit_cli.errors import EXIT_INTERNAL, SettingsError, ShapeError
from excit_cli.trajectory.fourier import FourierCoefficients, TrigPoly
from excit_cli.trajectory.sampling import whole_count
from tests.conftest import random_coefficients


def test_position_matches_equation_11_term_by_term():
    """q(t) equals eq. 11-13 written out by hand."""
    c = random_coefficients(0, n=1)
    w = c.omega
    t = np.linspace(0, 6, 97)
    i = np.arange(1, 5)[:, None]
    main = (
        c.a[0][:, None] / (i * w) * np.sin(i * w * t)
        - c.b[0][:, None] / (i * w) * np.cos(i * w * t)
    ).sum(axis=0)
    offset = c.q0[0] - c.qd0[0] / w * np.sin(w * t) + c.qdd0[0] / w**2 * np.cos(w * t)
    np.testing.assert_allclose(c.evaluate(t)[0][0], main + offset, rtol=0, atol=1e-13)


def test_derivatives_equal_central_finite_differences():
    """qd and qdd (and the jerk) agree with central differences of the level below."""
    c = random_coefficients(1)
    t = np.linspace(0.1, 5.9, 200)
    h = 1e-5
    signals = c.signals(3)
    for lower, upper in itertools.pairwise(signals):
        fd = (lower(t + h) - lower(t - h)) / (2 * h)
        np.testing.assert_allclose(upper(t), fd, rtol=0, atol=1e-6 * np.abs(upper(t)).max())


def test_offsets_of_equation_15_and_17_zero_the_initial_velocity_and_acceleration():
    """With qd0 = sum a_i and qdd0 = sum i w b_i, qd(0) = qdd(0) = 0."""
    c = random_coefficients(2)
    w = c.omega
    fixed = FourierCoefficients(
        c.a, c.b, c.q0, c.a.sum(axis=1), (c.b * w * np.arange(1, 5)).sum(axis=1), c.period
    )
    _, qd, qdd = fixed.evaluate(np.array([0.0]))
    np.testing.assert_allclose(qd, 0.0, atol=1e-14)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-14)


@given(arrays(np.float64, (2, 9), elements=st.floats(-10, 10)))
def test_extrema_are_never_below_a_dense_grid_and_never_above_the_true_extremum(coef):
    """The root-based maximum is >= every value on a 20001-point grid, within round-off."""
    poly = TrigPoly(coef[:, 0], coef[:, 1:5], coef[:, 5:9], 2 * np.pi / 6.0)
    hi, lo = poly.extrema()
    grid = poly(np.linspace(0, 6, 20001))
    scale = 1.0 + np.abs(coef).sum(axis=1)
    assert np.all(hi >= grid.max(axis=1) - 1e-12 * scale)
    assert np.all(lo <= grid.min(axis=1) + 1e-12 * scale)
    # The grid is within (max curvature) h^2 / 8 of the true extremum.
    curvature = (np.abs(coef[:, 1:]) * np.tile((np.arange(1, 5) * poly.omega) ** 2, 2)).sum(1)
    slack = curvature * (6 / 20000) ** 2 / 8 + 1e-12 * scale
    assert np.all(hi <= grid.max(axis=1) + slack)
    assert np.all(lo >= grid.min(axis=1) - slack)


def test_extrema_of_a_signal_without_its_top_harmonic_are_exact():
    """A vanishing highest harmonic (lower-degree polynomial) still gives the exact extrema."""
    poly = TrigPoly(np.array([0.5]), np.array([[1.0, 0, 0, 0]]), np.zeros((1, 4)), 1.0)
    hi, lo = poly.extrema()
    np.testing.assert_allclose([hi[0], lo[0]], [1.5, -0.5], rtol=0, atol=1e-12)


def test_whole_count_accepts_6_over_0_008_despite_round_off():
    """6 / 0.008 is 750 up to round-off; a naive modulo test would reject it."""
    assert 6.0 % 0.008 != 0.0
    assert whole_count(6.0, 0.008) == 750


def test_whole_count_rejects_a_sample_period_that_does_not_divide_the_period():
    """0.007 s does not fit a whole number of times in 6 s."""
    with pytest.raises(SettingsError, match="does not divide the period 6 s"):
        whole_count(6.0, 0.007)


def test_coefficients_reject_mismatched_shapes_and_say_what_they_got():
    """The error names the field, the expected shape and the shape received."""
    assert ShapeError.exit_code == EXIT_INTERNAL  # a wrong shape here is a bug in excit
    with pytest.raises(
        ShapeError,
        match=r"FourierCoefficients.b: expected shape \(n_joints, L\), "
        r"got \(2, 3\)",
    ):
        FourierCoefficients(
            np.zeros((2, 4)), np.zeros((2, 3)), np.zeros(2), np.zeros(2), np.zeros(2), 6.0
        )
