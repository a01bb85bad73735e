"""From logs to q, qd, qdd, tau: period averaging with spectral derivatives, and filtering."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from excit_cli.domain.logs import JointLog
from excit_cli.errors import LogError, SettingsError, ShapeError
from excit_cli.identification.preprocess import ProcessedData, process_nonperiodic, process_periodic
from tests.conftest import random_coefficients

PATH = Path("synthetic.csv")
DT = 1e-3


def _log(t: np.ndarray, q: np.ndarray, tau: np.ndarray) -> JointLog:
    names = tuple(f"joint{i + 1}" for i in range(q.shape[1]))
    return JointLog(PATH, names, t, q, tau)


def _trajectory(seed: int = 0, n: int = 3, harmonics: int = 4, period: float = 6.0):
    return random_coefficients(seed, n, harmonics, period)


def _peak_error(actual: np.ndarray, expected: np.ndarray) -> float:
    """Largest error relative to the largest value of the expected signal."""
    return float(np.abs(actual - expected).max() / np.abs(expected).max())


def test_a_known_fourier_trajectory_is_differentiated_to_round_off():
    """L = 4, T = 6 s, 1 kHz, 5 periods: q, qd, qdd match eq. 11-13 to 1e-9 of their peak."""
    c = _trajectory()
    t = np.arange(5 * 6000) * DT
    q, _, _ = c.evaluate(t)
    out = process_periodic(_log(t, q.T, 2.0 * q.T), period=6.0, harmonics=4)
    q_ref, qd_ref, qdd_ref = (x.T for x in c.evaluate(out.t))
    assert out.method == "periodic" and out.periods == 4
    assert out.t.shape == (6000,) and out.t[0] == pytest.approx(6.0, abs=1e-12)
    assert _peak_error(out.q, q_ref) < 1e-12
    assert _peak_error(out.qd, qd_ref) < 1e-10
    assert _peak_error(out.qdd, qdd_ref) < 1e-9
    np.testing.assert_allclose(out.tau, 2.0 * q_ref, rtol=0, atol=1e-12 * np.abs(q_ref).max())


def test_averaging_divides_torque_noise_by_the_root_of_the_period_count():
    """8 averaged periods shrink white torque noise by sqrt(8); noise_var recovers sigma^2."""
    rng = np.random.default_rng(42)
    period, count = 1.0, 9
    t = np.arange(count * 1000) * DT
    clean = np.column_stack([np.sin(2 * np.pi * t), 3 + np.cos(4 * np.pi * t)])
    sigma = np.array([0.5, 0.05])
    noisy = clean + sigma * rng.standard_normal(clean.shape)
    out = process_periodic(_log(t, clean, noisy), period=period, harmonics=2)
    assert out.periods == count - 1
    residual = out.tau - clean[:1000]
    np.testing.assert_allclose(residual.std(axis=0), sigma / np.sqrt(out.periods), rtol=0.1)
    np.testing.assert_allclose(out.noise_var, sigma**2, rtol=0.1)


def test_settling_and_trailing_partial_periods_are_dropped():
    """The first period (a transient) and the last half period do not touch the average."""
    period = 0.5
    t = np.arange(int(4.5 * 500)) * DT
    clean = np.column_stack([np.cos(2 * np.pi * t / period)])
    disturbed = (
        clean
        + np.where(t < period, 5.0, 0.0)[:, None]
        + np.where(t >= 4.0 * period, 7.0, 0.0)[:, None]
    )
    out = process_periodic(_log(t, disturbed, disturbed), period=period, harmonics=1)
    assert out.periods == 3
    np.testing.assert_allclose(out.q, clean[:500], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out.tau, clean[:500], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out.raw_tau, disturbed[500:2000], rtol=0, atol=0)
    np.testing.assert_array_equal(out.raw_index, np.tile(np.arange(500), 3))
    assert out.t[0] == pytest.approx(period, abs=1e-12)


def test_raw_samples_map_to_the_phase_they_were_averaged_into():
    """Averaging raw_tau by raw_index gives back tau (no tau_harmonics)."""
    rng = np.random.default_rng(5)
    t = np.arange(4 * 200) * DT
    tau = rng.normal(size=(800, 2))
    out = process_periodic(_log(t, np.zeros((800, 2)), tau), period=0.2, harmonics=3)
    for j in range(2):
        sums = np.bincount(out.raw_index, weights=out.raw_tau[:, j])
        np.testing.assert_allclose(sums / out.periods, out.tau[:, j], rtol=0, atol=1e-15)


def test_tau_harmonics_removes_torque_content_above_that_harmonic():
    """With tau_harmonics = 4 a 7th-harmonic torque ripple vanishes; by default it stays."""
    period = 1.0
    t = np.arange(3 * 1000) * DT
    w = 2 * np.pi / period
    low = 1.0 + np.cos(w * t) + 0.2 * np.sin(4 * w * t)
    tau = (low + 0.5 * np.sin(7 * w * t))[:, None]
    q = np.zeros_like(tau)
    kept = process_periodic(_log(t, q, tau), period, 4, settle_periods=0)
    filtered = process_periodic(_log(t, q, tau), period, 4, settle_periods=0, tau_harmonics=4)
    np.testing.assert_allclose(kept.tau[:, 0], tau[:1000, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(filtered.tau[:, 0], low[:1000], rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("seconds", "period", "harmonics", "options", "message"),
    [
        (
            30.0,
            6.0005,
            4,
            {},
            "the log's clock runs at 1000 Hz (sample period 0.001 s fitted to its 30000 stamps): "
            "6000.5 samples per period of 6.0005 s, 0.5 from the nearest whole number 6000 "
            "(tolerance 0.01; 6000 would need 999.916674 Hz); check the period (--period or "
            "the coefficients file), or identify the log as one pass with --non-periodic",
        ),
        (
            2.5,
            1.0,
            4,
            {},
            "fewer than two whole periods of 1 s remain after dropping 1 settling period(s) "
            "(the log holds 2.5 periods); give --settle-periods 0 (settling periods dropped), "
            "record a longer log, or identify it as one pass with --non-periodic",
        ),
        (
            1.9,
            1.0,
            4,
            {"settle_periods": 0},
            "fewer than two whole periods of 1 s remain after dropping 0 settling period(s) "
            "(the log holds 1.9 periods); record a longer log, or identify it as one pass with "
            "--non-periodic",
        ),
        (
            1.0,
            0.01,
            5,
            {},
            "harmonics 5 is not below half the 10 samples per period; the log's sample period "
            "0.001 s is too coarse for it",
        ),
        (
            1.0,
            0.01,
            4,
            {"tau_harmonics": 6},
            "tau_harmonics 6 is not below half the 10 samples per period; the log's sample "
            "period 0.001 s is too coarse for it",
        ),
    ],
)
def test_periodic_processing_refuses_a_log_that_does_not_fit(
    seconds, period, harmonics, options, message
):
    """Each mismatch between log and trajectory is a one-line LogError naming the file."""
    t = np.arange(round(seconds / DT)) * DT
    log = _log(t, np.zeros((t.size, 1)), np.zeros((t.size, 1)))
    with pytest.raises(LogError) as error:
        process_periodic(log, period, harmonics, **options)
    assert str(error.value) == f"synthetic.csv: {message}"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((0.0, 4), "the trajectory period must be a positive time [s], got 0.0"),
        ((1.0, 0), "the number of harmonics must be at least 1, got 0"),
        ((1.0, 4, -1), "settle_periods must be 0 or more, got -1"),
        ((1.0, 4, 1, -2), "tau_harmonics must be 0 or more, got -2"),
    ],
)
def test_periodic_settings_out_of_range_are_refused(args, message):
    """Non-positive period, no harmonics or negative counts are SettingsErrors."""
    t = np.arange(5000) * DT
    log = _log(t, np.zeros((5000, 1)), np.zeros((5000, 1)))
    with pytest.raises(SettingsError) as error:
        process_periodic(log, *args)
    assert str(error.value) == message


def test_non_periodic_processing_recovers_a_slow_sinusoid():
    """0.5 Hz with 1e-6 rad noise, 10 Hz cutoff: qd, qdd within 1e-3 of their peak inside."""
    rng = np.random.default_rng(11)
    w = 2 * np.pi * 0.5
    t = np.arange(10001) * DT
    q = np.sin(w * t + 0.3) + 1e-6 * rng.standard_normal(t.size)
    out = process_nonperiodic(_log(t, q[:, None], q[:, None]), cutoff=10.0)
    inside = (t >= 0.3) & (t <= t[-1] - 0.3)  # 3 / cutoff from each end
    assert out.method == "non-periodic" and out.periods == 0
    assert _peak_error(out.q[inside, 0], np.sin(w * t[inside] + 0.3)) < 1e-5
    assert _peak_error(out.qd[inside, 0], w * np.cos(w * t[inside] + 0.3)) < 1e-3
    assert _peak_error(out.qdd[inside, 0], -(w**2) * np.sin(w * t[inside] + 0.3)) < 1e-3


def test_non_periodic_noise_var_is_the_variance_the_filter_removes():
    """White torque noise: noise_var within 10 % of sigma^2, filtered tau much closer to truth."""
    rng = np.random.default_rng(2)
    t = np.arange(5000) * DT
    clean = np.column_stack([np.sin(2 * np.pi * 0.7 * t), 2 * np.cos(2 * np.pi * 0.3 * t)])
    sigma = np.array([0.2, 0.02])
    noisy = clean + sigma * rng.standard_normal(clean.shape)
    out = process_nonperiodic(_log(t, clean, noisy), cutoff=5.0)
    np.testing.assert_allclose(out.noise_var, sigma**2, rtol=0.1)
    inside = slice(600, -600)
    assert np.all((out.tau - clean)[inside].std(axis=0) < 0.2 * sigma)


def test_decimation_keeps_every_nth_sample_and_scores_the_raw_torques_of_those_samples():
    """decimation = 4 keeps t[::4]; the raw samples scored are the kept ones, each its own row."""
    t = np.arange(1003) * DT
    q = np.sin(2 * np.pi * t)[:, None]
    full = process_nonperiodic(_log(t, q, q), cutoff=20.0)
    kept = process_nonperiodic(_log(t, q, q), cutoff=20.0, decimation=4)
    np.testing.assert_array_equal(kept.t, t[::4])
    np.testing.assert_array_equal(kept.qdd, full.qdd[::4])
    np.testing.assert_array_equal(kept.raw_tau, q[::4])
    np.testing.assert_array_equal(kept.raw_index, np.arange(251))


@pytest.mark.parametrize(
    ("samples", "cutoff", "options", "message"),
    [
        (
            1000,
            500.0,
            {},
            "the cutoff 500 Hz is not below the Nyquist frequency 500 Hz of the log's 1000 Hz "
            "sampling; give --cutoff below 500 Hz (by default this log gets --cutoff 10 "
            "--decimate 10)",
        ),
        (
            1000,
            100.0,
            {"decimation": 5},
            "the cutoff 100 Hz is not below the Nyquist frequency 100 Hz of the log's 1000 Hz "
            "sampling decimated by 5; give --cutoff below 100 Hz or --decimate 4 or less (by "
            "default this log gets --cutoff 10 --decimate 10)",
        ),
        (
            15,
            10.0,
            {},
            "the log has 15 samples but the order-4 zero-phase filter needs more than 15; "
            "record a longer log",
        ),
    ],
)
def test_non_periodic_processing_refuses_a_log_that_does_not_fit(samples, cutoff, options, message):
    """Cutoff above Nyquist (after decimation) or a log shorter than the filter padding."""
    t = np.arange(samples) * DT
    log = _log(t, np.zeros((samples, 1)), np.zeros((samples, 1)))
    with pytest.raises(LogError) as error:
        process_nonperiodic(log, cutoff, **options)
    assert str(error.value) == f"synthetic.csv: {message}"


def test_the_shortest_log_the_filter_accepts_is_processed():
    """16 samples are one more than the order-4 padding and pass."""
    t = np.arange(16) * DT
    out = process_nonperiodic(_log(t, t[:, None], t[:, None]), cutoff=10.0)
    assert out.q.shape == (16, 1)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((0.0,), "the cutoff frequency must be positive [Hz], got 0.0"),
        ((10.0, 0), "the decimation must be 1 or more, got 0"),
        ((10.0, 1, 0), "the filter order must be 1 or more, got 0"),
    ],
)
def test_non_periodic_settings_out_of_range_are_refused(args, message):
    """Non-positive cutoff, decimation or order are SettingsErrors."""
    t = np.arange(100) * DT
    log = _log(t, np.zeros((100, 1)), np.zeros((100, 1)))
    with pytest.raises(SettingsError) as error:
        process_nonperiodic(log, *args)
    assert str(error.value) == message


def test_processed_data_rejects_mismatched_shapes():
    """ProcessedData checks that qd, qdd and tau have the shape of q."""
    z = np.zeros((4, 2))
    with pytest.raises(ShapeError) as error:
        ProcessedData(
            np.arange(4.0), z, z, np.zeros((4, 3)), z, "periodic", 2, np.zeros(2), z, np.arange(4)
        )
    assert str(error.value) == "ProcessedData.qdd: expected shape (M, n), got (4, 3)"


def test_a_fitted_clock_a_few_ppm_off_folds_on_the_nearest_whole_period():
    """125 Hz, 6 s, a step 1.5e-6 off (a jittered clock's line fit over 3,000 stamps): 0.0011
    samples per period from 750, 0.005 of a sample of drift over the log: folded on P = 750."""
    t = np.arange(3000) * 0.008 * (1 + 1.5e-6)
    q = np.sin(2 * np.pi * t / 6.0)[:, None]
    data = process_periodic(_log(t, q, np.cos(q)), 6.0, 4, settle_periods=0)
    assert data.t.shape[0] == 750
    assert data.periods == 4
