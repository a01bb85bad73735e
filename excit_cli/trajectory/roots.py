"""Stationary points of high-degree trigonometric polynomials, well conditioned at any degree.

With z = exp(i w t), z^L f'(t) is a polynomial of degree 2L in z whose roots on the unit circle
are the stationary points of f. On the unit circle the monomial basis is as well conditioned as
the discrete Fourier transform, so its companion-matrix eigenvalues stay accurate at any degree
(the half-angle substitution x = tan(w t / 2) maps the circle to the real line, where the
monomial basis of degree 2L loses about L digits: measured in docs/design.md).
"""

from __future__ import annotations

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.blas import one_blas_thread

# Harmonics of f' below this fraction of its largest are left out of the companion matrix: a
# leading coefficient of (near) zero would put roots at infinity and overflow the companion
# entries. Dropping them moves a root by about that fraction; Newton steps on the full f'
# (the caller's) take the root back.
NEGLIGIBLE_HARMONIC = 1e-13


def unit_circle_stationary_times(cos: FloatArray, sin: FloatArray, omega: float) -> FloatArray:
    """Times of the roots of f'(t) = sum_k C_k cos(k w t) + S_k sin(k w t), as angles of z.

    Every root z of z^L f' gives the candidate time angle(z) / w: the roots on the unit circle
    are the stationary points, the others are harmless extra candidates (real times all).

    Args:
        cos, sin: (m, L) coefficients C_k, S_k of f' (harmonic k in column k - 1).
        omega: fundamental angular frequency w [rad/s].

    Returns:
        (m, 2L) times in [0, T) [s]; rows of a vanishing f' and unused columns give t = 0.
    """
    m, n_h = cos.shape
    coef = 0.5 * (cos - 1j * sin)  # z^k coefficient of f' (the z^-k one is its conjugate)
    size = np.abs(coef)
    top = size.max(axis=1, initial=0.0)
    kept = size > NEGLIGIBLE_HARMONIC * top[:, None]
    degree = np.where(top > 1e-280, n_h - np.argmax(kept[:, ::-1], axis=1), 0)
    times = np.zeros((m, 2 * n_h))
    period = 2.0 * np.pi / omega
    for k in np.unique(degree[degree > 0]):
        rows = np.flatnonzero(degree == k)
        c = coef[rows, :k]
        # z^k f' = sum_j p_j z^j, lowest power first: p_{k+i} = c_i, p_{k-i} = conj(c_i).
        p = np.concatenate([np.conj(c[:, ::-1]), np.zeros((rows.size, 1)), c], axis=1)
        companion = np.zeros((rows.size, 2 * k, 2 * k), dtype=complex)
        companion[:, 0, :] = -p[:, -2::-1] / p[:, -1:]
        companion[:, np.arange(1, 2 * k), np.arange(2 * k - 1)] = 1.0
        with one_blas_thread():  # 2L x 2L: OpenBLAS's threads only oversubscribe the cores
            theta = np.angle(np.linalg.eigvals(companion))
        times[rows[:, None], np.arange(2 * k)] = np.mod(theta / omega, period)
    return times
