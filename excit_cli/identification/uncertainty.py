"""The uncertainty an estimate states: a covariance that covers correlated residuals.

The textbook covariance of a least-squares estimate, sigma^2 (A^T A)^+, holds for residuals
that are independent from row to row. Those of a robot's torque fit are not: a low-pass
makes neighbouring samples' noise alike, and a model error (friction that follows the load,
a gain, a flexible joint) leaves a residual that follows the motion for seconds. Both make
the textbook std too small, by the square root of the residual's correlation length.

:func:`residual_covariance` states the larger of two covariances (in the matrix order, so
every linear combination of the parameters, a COM x = MX / M as well, gets the larger of its
two variances):

- the textbook one;
- a heteroskedasticity-and-autocorrelation-consistent (HAC) sandwich (A^T A)^+ S (A^T A)^+,
  with S the overlapping-batch-means estimate of the scores' long-run covariance (the
  Bartlett kernel): per sample t the score s_t = sum over its joint rows of a_i r_i, over
  windows of L consecutive samples. L is tied to the residual: BANDWIDTH_FACTOR times its
  integrated autocorrelation time (Sokal's window), at most a quarter of a log. Windows never
  cross from one log into the next (separate runs' residuals are independent).

:func:`residual_structure` tells a model error from noise: a residual whose power sits in
the motion's band (well above its level between that band and the cutoff) is systematic,
where noise would be flat (docs/design.md, "Uncertainty").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from excit_cli.arrays import FloatArray

# Bartlett's bias on an AR(1)-like residual is about tau / (2 L): 10 % at L = 5 tau.
BANDWIDTH_FACTOR = 5.0
# Sokal's automatic window: the sum of autocorrelations stops at the first lag M >= c tau(M).
SOKAL_C = 5.0
MAX_BANDWIDTH_FRACTION = 0.25  # of a log's samples: beyond, S is mostly its own noise
# Residual power in the motion's band this many times its level above the band: structured.
STRUCTURE_RATIO = 10.0
MOTION_ENERGY = 0.99  # the motion's band holds this fraction of the torque's varying energy


@dataclass(frozen=True)
class Uncertainty:
    """The covariance an estimate states, and how it was found.

    Attributes:
        covariance: (p, p) the stated covariance: the larger of ``textbook`` and the HAC one.
        textbook: (p, p) sigma^2 (A_w^T A_w)^+, for independent residuals.
        bandwidth: L, the HAC window [samples].
        correlation_time: (joints,) integrated autocorrelation time of each joint's weighted
            residual [samples] (1 for independent residuals), in the order of the rows.
        inflation: (p,) stated std / textbook std per parameter (>= 1; NaN: not determined).
    """

    covariance: FloatArray
    textbook: FloatArray
    bandwidth: int
    correlation_time: FloatArray
    inflation: FloatArray


def residual_covariance(
    a_w: FloatArray,
    r_w: FloatArray,
    per_sample: int,
    segments: tuple[int, ...] = (),
    jacobian_w: FloatArray | None = None,
) -> Uncertainty:
    """The covariance of a weighted least-squares estimate from its residual (module docs).

    Args:
        a_w: (rows, p) the weighted design; rows sample-major, ``per_sample`` per sample.
        r_w: (rows,) the weighted residual y_w - A_w x at the estimate.
        per_sample: rows per sample (the moving joints).
        segments: rows of each log, in order (default: one log).
        jacobian_w: (rows, p) the weighted derivative J of the prediction by the parameters,
            where columns of A are built from the estimate itself (a fixed point A(x)^T (y -
            A(x) x) = 0, the load-friction columns): then dx = (A^T J)^+ A^T dy and the bread
            is (A^T J)^+ (default: J = A).
    """
    rows, p = a_w.shape
    j_w = a_w if jacobian_w is None else jacobian_w
    bread = np.linalg.pinv(a_w.T @ j_w)
    dof = max(rows - p, 1)
    textbook = np.asarray(
        float(r_w @ r_w) / dof * (bread @ (a_w.T @ a_w) @ bread.T), dtype=np.float64
    )
    segments = segments or (rows,)
    if sum(segments) != rows or any(s % per_sample for s in segments):
        raise ValueError(f"segments {segments} do not cut {rows} rows of {per_sample} per sample")
    cuts = np.cumsum(segments)[:-1]
    parts = list(zip(np.split(a_w, cuts), np.split(r_w, cuts), strict=True))
    resid = [r.reshape(-1, per_sample) for _, r in parts]
    tau = np.max([integrated_time(r) for r in resid], axis=0)
    shortest = min(r.shape[0] for r in resid)
    bandwidth = int(
        np.clip(
            np.ceil(BANDWIDTH_FACTOR * float(np.max(tau))),
            1,
            max(1, int(MAX_BANDWIDTH_FRACTION * shortest)),
        )
    )
    meat = np.zeros((p, p))
    for a, r in parts:
        scores = (a * r[:, None]).reshape(-1, per_sample, p).sum(axis=1)
        meat += _batch_means(scores, bandwidth)
    hac = bread @ meat @ bread.T
    covariance = loewner_max(textbook, (hac + hac.T) / 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        inflation = np.sqrt(np.diag(covariance) / np.diag(textbook))
    return Uncertainty(covariance, textbook, bandwidth, tau, inflation)


def _batch_means(scores: FloatArray, length: int) -> FloatArray:
    """(p, p) estimate of Var(sum_t s_t) by overlapping batch means of ``length`` samples.

    With B_t the sum of s_t .. s_{t+L-1}, T / (T - L + 1) sum_t B_t B_t^T / L: the sum of
    s s^T (White's estimator) at L = 1, the Bartlett-kernel long-run covariance times T.
    """
    samples = scores.shape[0]
    length = min(length, samples)
    cum = np.vstack([np.zeros((1, scores.shape[1])), np.cumsum(scores, axis=0)])
    batches = cum[length:] - cum[:-length]
    windows = batches.shape[0]
    return np.asarray(batches.T @ batches * samples / (windows * length), dtype=np.float64)


def integrated_time(residual: FloatArray) -> FloatArray:
    """(n,) integrated autocorrelation time of each column of (T, n) [samples].

    tau = 1 + 2 sum_{k=1}^{M} rho(k), the sum cut at Sokal's window (the first M >= c tau(M));
    1 for an independent sequence, about (1 + rho) / (1 - rho) for an AR(1) one.
    """
    x = residual - residual.mean(axis=0)
    samples = x.shape[0]
    size = 1 << int(np.ceil(np.log2(2 * samples)))
    spectrum = np.fft.rfft(x, n=size, axis=0)
    acov = np.fft.irfft(np.abs(spectrum) ** 2, n=size, axis=0)[:samples]
    out = np.ones(x.shape[1])
    for j in range(x.shape[1]):
        if acov[0, j] <= 0:
            continue
        taus = 1.0 + 2.0 * np.cumsum(acov[1:, j] / acov[0, j])
        lags = np.arange(1, samples)
        stop = np.flatnonzero(lags >= SOKAL_C * taus)
        out[j] = max(1.0, float(taus[stop[0]] if stop.size else taus[-1]))
    return out


def loewner_max(a: FloatArray, b: FloatArray) -> FloatArray:
    """The covariance C >= a and C >= b (matrix order) that keeps a's eigenbasis stretched only
    where b is larger: C = a^(1/2) max(I, a^(-1/2) b a^(-1/2)) a^(1/2), on a's range.

    Directions outside a's range (parameters the data do not determine, variance 0 in the
    pseudo-inverse) stay 0.
    """
    vals, vecs = np.linalg.eigh((a + a.T) / 2)
    keep = vals > max(float(vals.max(initial=0.0)), 0.0) * 1e-12
    if not keep.any():
        return np.zeros_like(a)
    half = vecs[:, keep] * np.sqrt(vals[keep])
    inv_half = vecs[:, keep] / np.sqrt(vals[keep])
    m = inv_half.T @ b @ inv_half
    m_vals, m_vecs = np.linalg.eigh((m + m.T) / 2)
    stretched = (m_vecs * np.maximum(m_vals, 1.0)) @ m_vecs.T
    return np.asarray(half @ stretched @ half.T, dtype=np.float64)


@dataclass(frozen=True)
class ResidualStructure:
    """How much of each joint's residual is systematic rather than noise.

    Attributes:
        ratio: (joints,) mean residual power in the motion's band over its mean power
            between twice that band and the cutoff (about 1 for noise; NaN: no band above).
        band_hz: the motion's band [Hz]: where MOTION_ENERGY of the torques' varying energy is.
        structured: (joints,) ratio above STRUCTURE_RATIO.
    """

    ratio: FloatArray
    band_hz: float
    structured: FloatArray


def residual_structure(
    residual: FloatArray, torque: FloatArray, rate: float, cutoff: float | None
) -> ResidualStructure:
    """Tell a systematic residual from noise by its spectrum (module docs).

    Args:
        residual: (T, n) torque residual of one log on a uniform grid [N m or N].
        torque: (T, n) the measured torques there (their spectrum gives the motion's band).
        rate: the grid's sample rate [Hz].
        cutoff: the low-pass cutoff the torques went through [Hz] (None: none below Nyquist).
    """
    samples = residual.shape[0]
    freq = np.fft.rfftfreq(samples, 1.0 / rate)
    power = np.abs(np.fft.rfft(residual - residual.mean(axis=0), axis=0)) ** 2
    tau_power = np.abs(np.fft.rfft(torque - torque.mean(axis=0), axis=0)) ** 2
    energy = np.cumsum(tau_power.sum(axis=1))
    band = float(freq[min(np.searchsorted(energy, MOTION_ENERGY * energy[-1]), len(freq) - 1)])
    top = 0.8 * min(cutoff if cutoff is not None else rate / 2, rate / 2)
    low = (freq > 0) & (freq <= band)
    high = (freq > 2 * band) & (freq <= top)
    ratio = np.full(residual.shape[1], np.nan)
    if low.sum() >= 1 and high.sum() >= 4:
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = power[low].mean(axis=0) / power[high].mean(axis=0)
    return ResidualStructure(ratio, band, np.asarray(ratio > STRUCTURE_RATIO))
