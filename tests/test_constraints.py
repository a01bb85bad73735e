"""Algorithm 1: every corrected trajectory is feasible in continuous time."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from excit_cli.errors import SettingsError
from excit_cli.trajectory.constraints import (
    BOUND_TOL,
    DEGENERATE_SHAPE,
    MovingBounds,
    apply_algorithm1,
)
from excit_cli.trajectory.fourier import FourierCoefficients

PERIOD = 6.0
DENSE = np.linspace(0.0, PERIOD, 6001)


def _bounds(q_min, q_max, qd_max, qdd_max) -> MovingBounds:
    return MovingBounds(
        *(np.atleast_1d(np.asarray(v, dtype=float)) for v in (q_min, q_max, qd_max, qdd_max))
    )


@st.composite
def joint_bounds(draw):
    """Asymmetric intervals far from zero, ranges down to 0.1 deg, any vel/acc mix."""
    centre = draw(st.floats(-1e3, 1e3))
    width = draw(st.floats(np.radians(0.1), 10.0))
    offset = draw(st.floats(-0.5, 0.5)) * width
    vel = 10 ** draw(st.floats(-3, 3))
    acc = 10 ** draw(st.floats(-3, 3))
    return centre + offset - width / 2, centre + offset + width / 2, vel, acc


@st.composite
def coefficient_rows(draw, harmonics):
    kind = draw(st.sampled_from(["normal", "huge", "tiny", "zero", "sparse", "first"]))
    values = np.array(
        draw(st.lists(st.floats(-3, 3), min_size=2 * harmonics, max_size=2 * harmonics))
    )
    if kind == "huge":
        values *= 1e150
    elif kind == "tiny":
        values *= 1e-150
    elif kind == "zero":
        values[:] = 0.0
    elif kind == "first":  # harmonics 2..L far below the first (near the degenerate case)
        shrink = 10 ** draw(st.floats(-12, 0))
        values[1:harmonics] *= shrink
        values[harmonics + 1 :] *= shrink
    elif kind == "sparse":
        values[draw(st.integers(0, 2 * harmonics - 1))] = 0.0
    return values


def _check_feasible(a, b, q0, qd0, qdd0, bounds):
    coeffs = FourierCoefficients(a, b, q0, qd0, qdd0, PERIOD)
    q, qd, qdd = coeffs.signals(2)
    width = bounds.q_max - bounds.q_min
    # Continuous time: root-based extrema.
    q_hi, q_lo = q.extrema()
    v_hi, v_lo = qd.extrema()
    a_hi, a_lo = qdd.extrema()
    assert np.all(q_hi <= bounds.q_max + BOUND_TOL * width)
    assert np.all(q_lo >= bounds.q_min - BOUND_TOL * width)
    assert np.all(np.maximum(v_hi, -v_lo) <= bounds.qd_max * (1 + BOUND_TOL))
    assert np.all(np.maximum(a_hi, -a_lo) <= bounds.qdd_max * (1 + BOUND_TOL))
    # Independent second check on a dense grid.
    qs, qds, qdds = q(DENSE), qd(DENSE), qdd(DENSE)
    assert np.all(qs.max(axis=1) <= bounds.q_max + BOUND_TOL * width)
    assert np.all(qs.min(axis=1) >= bounds.q_min - BOUND_TOL * width)
    assert np.all(np.abs(qds).max(axis=1) <= bounds.qd_max * (1 + BOUND_TOL))
    assert np.all(np.abs(qdds).max(axis=1) <= bounds.qdd_max * (1 + BOUND_TOL))
    np.testing.assert_allclose(qd(0.0), 0.0, rtol=0, atol=1e-12 * bounds.qd_max.max())
    np.testing.assert_allclose(qdd(0.0), 0.0, rtol=0, atol=1e-12 * bounds.qdd_max.max())
    return (
        (q_hi - q_lo) / width,
        np.maximum(v_hi, -v_lo) / bounds.qd_max,
        np.maximum(a_hi, -a_lo) / bounds.qdd_max,
    )


@given(
    st.integers(1, 6).flatmap(
        lambda h: st.tuples(
            st.just(h),
            st.lists(st.tuples(joint_bounds(), coefficient_rows(h)), min_size=1, max_size=4),
        )
    )
)
def test_corrected_trajectory_is_feasible_and_touches_one_bound_per_joint(case):
    """Any coefficients, any bounds: feasible at every t, one bound reached per moving joint."""
    harmonics, joints = case
    bounds = _bounds(*zip(*(j[0] for j in joints), strict=True))
    ab = np.array([j[1] for j in joints])
    a, b = ab[:, :harmonics], ab[:, harmonics:]
    out = apply_algorithm1(a, b, bounds, PERIOD)
    assert all(np.all(np.isfinite(v)) for v in out)
    ratios = _check_feasible(*out, bounds)
    top = np.maximum.reduce(ratios)
    # Harmonics 2..L give a joint its shape; the offsets cancel a first harmonic exactly.
    higher = np.abs(np.concatenate([ab[:, 1:harmonics], ab[:, harmonics + 1 :]], axis=1))
    largest = np.abs(ab).max(axis=1)
    shape = higher.max(axis=1, initial=0.0) / np.where(largest > 0, largest, 1.0)
    moves = shape > 2 * DEGENERATE_SHAPE
    np.testing.assert_allclose(top[moves], 1.0, rtol=0, atol=1e-9)
    # Only harmonics 0..L are present: the DFT of one sampled period has nothing above L.
    samples = FourierCoefficients(*out, PERIOD).evaluate(np.arange(64) * PERIOD / 64)[0]
    spectrum = np.abs(np.fft.rfft(samples, axis=1))
    scale = np.maximum(spectrum.max(axis=1, keepdims=True), 1e-300)
    assert np.all(spectrum[:, harmonics + 1 :] <= 1e-9 * scale)
    # A joint with no shape (zero, or a first harmonic only) rests at its interval centre.
    rest = shape < 0.5 * DEGENERATE_SHAPE
    np.testing.assert_array_equal(out[0][rest], 0.0)
    np.testing.assert_allclose(out[2][rest], (bounds.q_min + bounds.q_max)[rest] / 2, rtol=1e-15)


def test_scaled_trajectory_centres_the_position_range():
    """Central translation makes UM = LM for the position (Table IV's symmetry)."""
    rng = np.random.default_rng(4)
    bounds = _bounds([-0.3, 1.0], [1.2, 4.0], [2.0, 4.0], [6.0, 13.0])
    a, b, q0, qd0, qdd0 = apply_algorithm1(
        rng.normal(size=(2, 4)), rng.normal(size=(2, 4)), bounds, PERIOD
    )
    q_hi, q_lo = FourierCoefficients(a, b, q0, qd0, qdd0, PERIOD).position().extrema()
    np.testing.assert_allclose(bounds.q_max - q_hi, q_lo - bounds.q_min, rtol=0, atol=1e-12)


def test_all_zero_coefficients_rest_at_the_interval_centre_without_dividing_by_zero():
    """Zero coefficients give a still joint at the centre, no NaN, no warning."""
    bounds = _bounds([0.2], [0.6], [1.0], [2.0])
    with np.errstate(all="raise"):
        a, b, q0, qd0, qdd0 = apply_algorithm1(np.zeros((1, 4)), np.zeros((1, 4)), bounds, PERIOD)
    np.testing.assert_array_equal(np.concatenate([a[0], b[0], qd0, qdd0]), 0.0)
    assert q0[0] == pytest.approx(0.4, abs=1e-15)


def test_safety_margin_shrinks_every_bound_by_the_fraction():
    """A 10% margin keeps the trajectory within 90% of each bound, about the same centre."""
    from excit_cli.domain.limits import JointLimits

    limits = JointLimits(
        ("j",),
        np.array([False]),
        np.array([np.nan]),
        np.array([-1.0]),
        np.array([3.0]),
        np.array([2.0]),
        np.array([5.0]),
        "rad",
        np.array([False]),
    )
    bounds = MovingBounds.from_limits(limits, 0.1)
    np.testing.assert_allclose(
        [bounds.q_min[0], bounds.q_max[0], bounds.qd_max[0], bounds.qdd_max[0]],
        [-0.8, 2.8, 1.8, 4.5],
    )
    with pytest.raises(
        SettingsError,
        match=r"the safety margin must be a fraction in \[0, 1\), "
        "got 1.0",
    ):
        MovingBounds.from_limits(limits, 1.0)
