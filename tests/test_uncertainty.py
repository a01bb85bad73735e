"""The stated covariance covers residuals correlated in time (identification.uncertainty)."""

from __future__ import annotations

import numpy as np
import pytest

from excit_cli.identification.uncertainty import (
    integrated_time,
    loewner_max,
    residual_covariance,
)

SAMPLES = 2000
T = np.arange(SAMPLES) / 100.0  # [s]
DESIGN = np.column_stack(
    [np.ones(SAMPLES), np.sin(0.7 * T), np.cos(1.3 * T), np.sin(2.1 * T + 0.3)]
)


def _ar1(rng: np.random.Generator, rho: float, samples: int = SAMPLES) -> np.ndarray:
    e = np.zeros(samples)
    w = rng.standard_normal(samples)
    for i in range(1, samples):
        e[i] = rho * e[i - 1] + w[i]
    return e


def _coverage(rho: float, runs: int = 100) -> tuple[float, float]:
    """Fraction of runs with every |x_i| within 3 std: (stated, textbook); the truth is 0."""
    rng = np.random.default_rng(7)
    stated, textbook = [], []
    for _ in range(runs):
        y = _ar1(rng, rho)
        x = np.linalg.lstsq(DESIGN, y, rcond=None)[0]
        u = residual_covariance(DESIGN, y - DESIGN @ x, 1)
        stated.append(np.abs(x) <= 3 * np.sqrt(np.diag(u.covariance)))
        textbook.append(np.abs(x) <= 3 * np.sqrt(np.diag(u.textbook)))
    return float(np.mean(stated)), float(np.mean(textbook))


def test_the_stated_std_covers_an_ar1_residual_that_the_textbook_std_misses():
    """rho 0.95 (a correlation time of ~39 samples): 3 stated std cover >= 95 % of the errors,
    3 textbook std under 60 %."""
    stated, textbook = _coverage(0.95)
    assert stated >= 0.95
    assert textbook < 0.60


def test_an_independent_residual_keeps_about_the_textbook_std():
    """White noise: the stated std within 1.3x the textbook one, a window of a few samples."""
    rng = np.random.default_rng(3)
    y = rng.standard_normal(SAMPLES)
    x = np.linalg.lstsq(DESIGN, y, rcond=None)[0]
    u = residual_covariance(DESIGN, y - DESIGN @ x, 1)
    assert np.all(u.inflation >= 1.0)
    assert np.all(u.inflation < 1.3)
    assert u.bandwidth <= 10


def test_the_integrated_time_of_an_ar1_sequence_is_near_its_theory():
    """rho 0.8: tau = (1 + rho) / (1 - rho) = 9 samples, within 25 % on 20,000 samples."""
    e = _ar1(np.random.default_rng(0), 0.8, 20_000)
    assert integrated_time(e[:, None])[0] == pytest.approx(9.0, rel=0.25)


def test_the_matrix_maximum_bounds_both_covariances():
    """C - a and C - b are positive semidefinite for random covariances a, b."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        m, n = rng.standard_normal((2, 5, 5))
        a, b = m @ m.T, n @ n.T
        c = loewner_max(a, b)
        assert np.linalg.eigvalsh(c - a).min() > -1e-9 * np.abs(c).max()
        assert np.linalg.eigvalsh(c - b).min() > -1e-9 * np.abs(c).max()


def test_segments_that_do_not_cut_whole_samples_are_refused():
    """Rows of 2 joints per sample cut into a log of 3 rows: a ValueError naming both."""
    a = np.ones((8, 1))
    with pytest.raises(ValueError, match=r"segments \(3, 5\) do not cut 8 rows of 2 per sample"):
        residual_covariance(a, np.zeros(8), 2, (3, 5))


def test_a_prediction_twice_as_sensitive_as_the_design_halves_the_std():
    """Columns built from the estimate (a fixed point): with J = 2 A, dx = (A^T J)^+ A^T dy is
    half of the plain estimate's, and so are both std."""
    rng = np.random.default_rng(5)
    y = rng.standard_normal(SAMPLES)
    x = np.linalg.lstsq(DESIGN, y, rcond=None)[0]
    plain = residual_covariance(DESIGN, y - DESIGN @ x, 1)
    fixed = residual_covariance(DESIGN, y - DESIGN @ x, 1, jacobian_w=2 * DESIGN)
    np.testing.assert_allclose(fixed.covariance, plain.covariance / 4, rtol=1e-9)
    np.testing.assert_allclose(fixed.textbook, plain.textbook / 4, rtol=1e-9)
