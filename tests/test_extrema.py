"""Continuous-time extrema at every accepted degree (issue 11): exact, feasible, and one verdict.

The reference is independent of the root finder under test: the signal on a dense FFT grid
(64 points per harmonic) and Newton steps on f' = 0 from every local extremum of that grid.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.check import check_file
from excit_cli.domain.limits import JointLimits
from excit_cli.files.outputs import coefficients_yaml, read_coefficients, trajectory_csv
from excit_cli.trajectory.constraints import BOUND_TOL, START_TOL, MovingBounds, apply_algorithm1
from excit_cli.trajectory.fourier import MAX_HARMONICS, FourierCoefficients, TrigPoly
from tests.conftest import examples

FloatArray = NDArray[np.float64]
PERIOD = 6.0
DEGREES = (2, 4, 8, 16, 17, 32, 50, 64, 80, MAX_HARMONICS)


def dense_values(poly: TrigPoly, n: int) -> FloatArray:
    """f - const at t_j = j T / n by an inverse real FFT, (m, n)."""
    spectrum = np.zeros((poly.cos.shape[0], n // 2 + 1), dtype=complex)
    spectrum[:, 1 : poly.harmonics + 1] = (poly.cos - 1j * poly.sin) * (n / 2)
    return np.fft.irfft(spectrum, n, axis=1)


def refined_roots(poly: TrigPoly, n: int) -> FloatArray:
    """Stationary times: every local extremum of the dense grid, polished by Newton on f'.

    Returns:
        (m, K) times (rows padded with their first time).
    """
    values = dense_values(poly, n)
    before, after = np.roll(values, 1, axis=1), np.roll(values, -1, axis=1)
    turning = ((values >= before) & (values >= after)) | ((values <= before) & (values <= after))
    width = max(int(turning.sum(axis=1).max()), 1)
    h = 2 * np.pi / poly.omega / n
    times = np.array([np.resize(np.flatnonzero(row), width) * h for row in turning])
    d1 = poly.derivative()
    d2 = d1.derivative()
    for _ in range(12):
        slope, curve = d1.at(times), d2.at(times)
        step = np.divide(slope, curve, out=np.zeros_like(slope), where=curve != 0)
        times = times - np.clip(step, -h, h)
    return times


def reference_extrema(poly: TrigPoly) -> tuple[FloatArray, FloatArray]:
    """(max, min) from the dense grid and the refined roots."""
    n = max(4096, 64 * poly.harmonics)
    grid = dense_values(poly, n) + poly.const[:, None]
    at_roots = poly.at(refined_roots(poly, n))
    return (
        np.maximum(grid.max(axis=1), at_roots.max(axis=1)),
        np.minimum(grid.min(axis=1), at_roots.min(axis=1)),
    )


def _coefficients(rng: np.random.Generator, n: int, harmonics: int, decay: float):
    k = np.arange(1, harmonics + 1)
    return rng.normal(size=(n, harmonics)) / k**decay, rng.normal(size=(n, harmonics)) / k**decay


@pytest.mark.parametrize("harmonics", DEGREES)
def test_extrema_match_a_dense_reference_to_1e_12_at_every_accepted_degree(harmonics):
    """Random and excitation-like (decaying) coefficients: max and min to 1e-12 relative."""
    rng = np.random.default_rng(harmonics)
    for decay in (0.0, 1.5):
        a, b = _coefficients(rng, 3, harmonics, decay)
        coeffs = FourierCoefficients(a, b, rng.normal(size=3), a.sum(1), rng.normal(size=3), 6.0)
        for poly in coeffs.signals(2):
            hi, lo = poly.extrema()
            ref_hi, ref_lo = reference_extrema(poly)
            scale = np.maximum(np.abs(ref_hi), np.abs(ref_lo))
            np.testing.assert_array_less(ref_hi - hi, 1e-12 * scale)
            np.testing.assert_array_less(lo - ref_lo, 1e-12 * scale)


def certified_max(poly: TrigPoly, n: int) -> FloatArray:
    """An upper bound of max f, proved by Taylor's theorem around every point of an n-grid.

    Within h / 2 of a grid point, f <= f_j + f'_j s + f''_j s^2 / 2 + M3 |s|^3 / 6 with
    M3 = sum_k (k w)^3 |c_k|, a bound of |f'''|; the quadratic's maximum is in closed form.
    """
    d1 = poly.derivative()
    d2 = d1.derivative()
    f, a, b = (dense_values(p, n) for p in (poly, d1, d2))
    r = np.pi / poly.omega / n
    k = poly.omega * np.arange(1, poly.harmonics + 1)
    m3 = (k**3 * np.hypot(poly.cos, poly.sin)).sum(axis=1)
    vertex = np.clip(-a / np.where(b < 0, b, -1.0), -r, r)
    quadratic = np.maximum.reduce([f + a * s + b * s**2 / 2 for s in (-r, r, vertex)])
    return poly.const + quadratic.max(axis=1) + m3 * r**3 / 6


@pytest.mark.parametrize("harmonics", (17, 50, MAX_HARMONICS))
def test_extrema_reach_a_certified_upper_bound_to_1e_10(harmonics):
    """No maximum is missed: each is within 1e-10 of the signal's scale of a proved bound."""
    rng = np.random.default_rng(100 + harmonics)
    a, b = _coefficients(rng, 2, harmonics, 1.0)
    coeffs = FourierCoefficients(a, b, rng.normal(size=2), a.sum(1), rng.normal(size=2), 6.0)
    for poly in coeffs.signals(2):
        for signal in (poly, TrigPoly(-poly.const, -poly.cos, -poly.sin, poly.omega)):
            hi, lo = signal.extrema()
            bound = certified_max(signal, 2**19)
            scale = np.maximum(np.abs(hi), np.abs(lo))
            assert np.all(hi <= bound)
            np.testing.assert_array_less(bound - hi, 1e-10 * scale)


def _assert_feasible(coeffs: FourierCoefficients, bounds: MovingBounds) -> None:
    """Within every bound (BOUND_TOL) on the dense grid and at the refined roots."""
    width = bounds.q_max - bounds.q_min
    tolerances = (BOUND_TOL * width, BOUND_TOL * bounds.qd_max, BOUND_TOL * bounds.qdd_max)
    uppers = (bounds.q_max, bounds.qd_max, bounds.qdd_max)
    lowers = (bounds.q_min, -bounds.qd_max, -bounds.qdd_max)
    for poly, upper, lower, tol in zip(coeffs.signals(2), uppers, lowers, tolerances, strict=True):
        hi, lo = reference_extrema(poly)
        assert np.all(hi <= upper + tol), (hi - upper) / tol
        assert np.all(lo >= lower - tol), (lower - lo) / tol
    _, qd, qdd = coeffs.signals(2)
    assert np.all(np.abs(qd(0.0)) <= START_TOL * bounds.qd_max)
    assert np.all(np.abs(qdd(0.0)) <= START_TOL * bounds.qdd_max)


@settings(max_examples=examples(15, ci=400))
@given(
    harmonics=st.one_of(st.integers(2, 16), st.integers(17, MAX_HARMONICS), st.just(MAX_HARMONICS)),
    joints=st.integers(1, 2),
    decay=st.sampled_from([0.0, 1.0, 2.0]),
    magnitude=st.sampled_from([1e-150, 1.0, 1e150]),
    seed=st.integers(0, 2**32 - 1),
    width=st.floats(np.radians(0.1), 10.0),
    vel=st.floats(-3, 3),
    acc=st.floats(-3, 3),
)
def test_algorithm1_is_feasible_at_every_t_for_every_degree_up_to_the_cap(
    harmonics, joints, decay, magnitude, seed, width, vel, acc
):
    """Algorithm 1 for L up to MAX_HARMONICS: within bounds everywhere, qd(0) = qdd(0) = 0."""
    rng = np.random.default_rng(seed)
    a, b = _coefficients(rng, joints, harmonics, decay)
    centre = rng.uniform(-10, 10, size=joints)
    bounds = MovingBounds(
        centre - width / 2,
        centre + width / 2,
        np.full(joints, 10.0**vel),
        np.full(joints, 10.0**acc),
    )
    out = apply_algorithm1(a * magnitude, b * magnitude, bounds, PERIOD)
    _assert_feasible(FourierCoefficients(*out, PERIOD), bounds)


def _verdicts(result) -> set[str]:
    """'joint: quantity' of every violation, without the amounts."""
    return {v.split(" bound exceeded")[0].split(" is ")[0] for v in result.violations()}


@settings(max_examples=examples(4, ci=100))
@given(
    harmonics=st.one_of(st.integers(2, 16), st.integers(17, MAX_HARMONICS)),
    seed=st.integers(0, 2**32 - 1),
    stretch=st.sampled_from([1.0, 1.0 + 1e-7, 1.001, 1.05]),
)
def test_check_on_coefficients_and_on_their_1ms_csv_never_disagree(co605, harmonics, seed, stretch):
    """Coefficients that pass give a CSV that passes; a CSV violation is a coefficient one."""
    _, limits = co605
    coeffs = _full_coefficients(limits, harmonics, seed, stretch)
    with tempfile.TemporaryDirectory() as folder:
        yaml_path, csv_path = Path(folder) / "c.yaml", Path(folder) / "t.csv"
        yaml_path.write_text(coefficients_yaml(coeffs, limits))
        csv_path.write_text(trajectory_csv(coeffs, limits.joint_names, 0.001, 1))
        continuous, sampled = check_file(yaml_path, limits), check_file(csv_path, limits)
    assert _verdicts(sampled) <= _verdicts(continuous)
    if stretch == 1.0:
        assert continuous.ok and sampled.ok, continuous.violations()


def _full_coefficients(
    limits: JointLimits, harmonics: int, seed: int, stretch: float
) -> FourierCoefficients:
    """Algorithm 1 on random shapes for the moving joints, velocities stretched afterwards."""
    rng = np.random.default_rng(seed)
    idx = limits.moving
    a, b = _coefficients(rng, len(idx), harmonics, 1.0)
    ca, cb, q0, qd0, qdd0 = apply_algorithm1(a, b, MovingBounds.from_limits(limits), PERIOD)
    n = len(limits.joint_names)
    full = [np.zeros((n, harmonics)), np.zeros((n, harmonics))] + [np.zeros(n) for _ in range(3)]
    full[2] = np.where(limits.fixed, limits.fixed_value, 0.0)
    for target, value in zip(full, (ca, cb, q0, qd0, qdd0), strict=True):
        target[idx] = value
    for k in (0, 1, 3, 4):
        full[k][idx] *= stretch
    return FourierCoefficients(*full, PERIOD)


@pytest.mark.slow  # a whole 70-harmonic run checked on 2^21 points: CI's profile
def test_issue_11_run_with_70_harmonics_is_feasible_on_two_million_points(tmp_path, co605):
    """optimize --harmonics 70 (population 2, one iteration, seed 0): feasible at 2^21 points."""
    _, limits = co605
    runner = CliRunner()
    out = tmp_path / "run"
    argv = ["optimize", "--harmonics", "70", "--population", "2", "--iterations", "1"]
    result = runner.invoke(app, [*argv, "--seed", "0", "--out", str(out)])
    assert result.exit_code == 0, result.stderr
    coeffs = read_coefficients(out / "coefficients.yaml", limits.joint_names)
    idx = limits.moving
    width = limits.q_max[idx] - limits.q_min[idx]
    q, qd, qdd = coeffs.signals(2)
    q_dense = dense_values(q, 2**21)[idx] + q.const[idx, None]
    assert np.all(q_dense.max(axis=1) <= limits.q_max[idx] + BOUND_TOL * width)
    assert np.all(q_dense.min(axis=1) >= limits.q_min[idx] - BOUND_TOL * width)
    for poly, bound in ((qd, limits.qd_max[idx]), (qdd, limits.qdd_max[idx])):
        peak = np.abs(dense_values(poly, 2**21)[idx]).max(axis=1)
        assert np.all(peak <= bound * (1 + BOUND_TOL))
    body = str(Path(__file__).resolve().parents[1] / "configs" / "co605_body.yaml")
    for name in ("coefficients.yaml", "trajectory.csv"):
        checked = runner.invoke(app, ["check", str(out / name), "--limits", body])
        assert checked.exit_code == 0, (name, checked.stdout)
