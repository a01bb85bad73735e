"""How noisy the processed velocities are: the width of the smoothed Coulomb sign.

The position noise std sigma_q of a log is estimated per joint from its third differences:
for white noise, q[i+2] - 3 q[i+1] + 3 q[i] - q[i-1] has variance 20 sigma_q^2, while a smooth
trajectory contributes only jerk * dt^3 (1e-9 rad at 1 kHz for 1 rad/s^3); the median absolute
value (times 1.4826) keeps it robust to the odd glitch, and encoder quantisation (uniform, step
d: sigma_q = d / sqrt(12)) is counted alike. The processed velocity's noise follows from the
preprocessing:

- periodic (P whole periods of N samples averaged, harmonics 1..L kept):
  sigma_v = sigma_q sqrt(2 sum_k (k w)^2 / (N P)), w = 2 pi / T;
- non-periodic (low-pass at f_c of samples at f_s, an ideal filter taken for the Butterworth):
  sigma_v = 2 pi sigma_q sqrt(2 f_c^3 / (3 f_s)).

Within about one sigma_v of zero the sign of a measured velocity is a coin toss, so the Coulomb
column is erf(v / (sqrt(2) sigma_v)) (:func:`~excit_cli.dynamics.regressor.coulomb_sign`), the
same in the fit and in every prediction of the call.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.domain.logs import JointLog
from excit_cli.identification.motion import moving_joints
from excit_cli.identification.preprocess import ProcessedData

_MAD_TO_STD = 1.4826  # std of a normal variable per median absolute deviation
_THIRD_DIFFERENCE_GAIN = np.sqrt(20.0)  # std of the third difference of unit white noise


def position_noise_std(q: FloatArray) -> FloatArray:
    """Per-joint position noise std [rad or m] of a raw (N, n) log, from third differences."""
    q = np.asarray(q, dtype=float)
    if q.shape[0] < 4:
        return np.zeros(q.shape[1])
    third = np.diff(q, n=3, axis=0)
    return np.asarray(
        _MAD_TO_STD * np.median(np.abs(third), axis=0) / _THIRD_DIFFERENCE_GAIN,
        dtype=np.float64,
    )


def periodic_velocity_noise(
    sigma_q: FloatArray, period: float, harmonics: int, per_period: int, periods: int
) -> FloatArray:
    """Velocity noise std [rad/s or m/s] after averaging ``periods`` and keeping 1..L.

    Args:
        sigma_q: (n,) raw position noise std [rad or m].
        period: T [s]; harmonics: L; per_period: N samples per period; periods: P averaged.
    """
    omega = 2.0 * np.pi / period
    k = np.arange(1, harmonics + 1)
    gain = np.sqrt(2.0 * float(np.sum((k * omega) ** 2)) / (per_period * max(periods, 1)))
    return np.asarray(sigma_q * gain, dtype=np.float64)


def nonperiodic_velocity_noise(sigma_q: FloatArray, cutoff: float, rate: float) -> FloatArray:
    """Velocity noise std [rad/s or m/s] of positions low-passed at ``cutoff`` [Hz] (rate [Hz])."""
    fc = min(cutoff, rate / 2.0)
    return np.asarray(2.0 * np.pi * sigma_q * np.sqrt(2.0 * fc**3 / (3.0 * rate)), dtype=np.float64)


def coulomb_width(noise: list[FloatArray]) -> tuple[float, ...]:
    """One width per joint for every log of a call: the RMS of the logs' velocity noise."""
    stacked = np.vstack(noise)
    return tuple(float(v) for v in np.sqrt(np.mean(stacked**2, axis=0)))


def velocity_noise(
    log: JointLog, data: ProcessedData, period: float | None, harmonics: int, cutoff: float
) -> FloatArray:
    """(n,) velocity noise std of ``data`` [rad/s or m/s], processed from ``log`` as above."""
    sigma_q = position_noise_std(log.q)
    if data.method == "periodic" and period is not None:
        return periodic_velocity_noise(sigma_q, period, harmonics, data.t.shape[0], data.periods)
    rate = (log.t.shape[0] - 1) / float(log.t[-1] - log.t[0]) if log.t.shape[0] > 1 else 1.0
    return nonperiodic_velocity_noise(sigma_q, cutoff, rate)


# A rest instant is accepted when the processed qd and qdd of every moving joint there are this
# likely noise around zero: the chi-square quantile of 2 m degrees of freedom (m joints).
REST_CONFIDENCE = 0.999


def _band(data: ProcessedData, harmonics: int) -> tuple[FloatArray, FloatArray]:
    """The processed period's harmonics 1..L: (L,) k w [rad/s] and (L, n) complex amplitudes."""
    n_samples = data.t.shape[0]
    period = n_samples * data.dt
    spectrum = np.fft.rfft(data.q, axis=0)[1 : harmonics + 1] * (2.0 / n_samples)
    return 2.0 * np.pi * np.arange(1, harmonics + 1) / period, spectrum


def _derivatives_at(
    tau: FloatArray, kw: FloatArray, amp: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """qd and qdd (len(tau), n) of the band at times ``tau`` after the period's first sample."""
    phase = np.exp(1j * np.outer(tau, kw))  # (T, L)
    qd = np.real(phase @ (1j * kw[:, None] * amp))
    qdd = np.real(phase @ (-(kw[:, None] ** 2) * amp))
    return qd, qdd


def rest_conditioned(
    data: ProcessedData,
    moving: NDArray[np.bool_],
    sigma_v: FloatArray,
    harmonics: int,
) -> ProcessedData | None:
    """The periodic data with its velocity error removed at the trajectory's rest, or None.

    An excit trajectory rests at t = 0 with qd = qdd = 0 for every joint; the processed qd
    and qdd there are their in-band errors. The instant t0 where the moving joints' (qd /
    sigma_v, qdd / sigma_a) is smallest (on the samples, then refined between them) is taken
    as the rest if that is likely noise (chi-square, REST_CONFIDENCE), and the errors'
    conditional mean given their values at t0 (the in-band noise being white across bins:
    weights (k w)^2 per bin) is subtracted from qd and qdd at every sample. Near t0 the
    velocity's error is then ~0, so the Coulomb sign needs no width there.
    """
    from scipy import optimize, stats

    if data.method != "periodic" or not np.any(moving) or np.any(sigma_v[moving] <= 0):
        return None
    kw, amp = _band(data, harmonics)
    ratio = np.sqrt(np.sum(kw**4) / np.sum(kw**2))  # sigma_a / sigma_v
    scale = np.concatenate([sigma_v[moving], ratio * sigma_v[moving]])

    def score(tau: FloatArray) -> FloatArray:
        qd, qdd = _derivatives_at(np.atleast_1d(tau), kw, amp)
        z = np.hstack([qd[:, moving], qdd[:, moving]]) / scale
        return np.asarray(np.sum(z**2, axis=1), dtype=np.float64)

    tau = data.t - data.t[0]
    best = int(np.argmin(score(tau)))
    dt = data.dt
    found = optimize.minimize_scalar(
        lambda x: float(score(np.array([x]))[0]),
        bounds=(tau[best] - dt, tau[best] + dt),
        method="bounded",
        options={"xatol": 1e-6 * dt},
    )
    t0 = float(found.x)
    if not float(found.fun) < stats.chi2.ppf(REST_CONFIDENCE, 2 * int(np.sum(moving))):
        return None
    v0, a0 = _derivatives_at(np.array([t0]), kw, amp)
    weights_v, weights_a = kw / np.sum(kw**2), kw**2 / np.sum(kw**4)
    phase = np.outer(tau - t0, kw)
    # error(t) = sum_k kw_k (alpha_k sin + beta_k cos)(kw_k (t - t0)), its conditional mean
    beta, alpha = np.outer(weights_v, v0[0]), np.outer(weights_a, a0[0])
    err_v = (np.sin(phase) * kw) @ alpha + (np.cos(phase) * kw) @ beta
    err_a = (np.cos(phase) * kw**2) @ alpha - (np.sin(phase) * kw**2) @ beta
    keep = ~moving
    err_v[:, keep], err_a[:, keep] = 0.0, 0.0
    return dataclasses.replace(data, qd=data.qd - err_v, qdd=data.qdd - err_a)


def coulomb_smoothing(
    log: JointLog,
    data: ProcessedData,
    period: float | None,
    harmonics: int,
    cutoff: float,
    held: NDArray[np.bool_] | None,
) -> tuple[ProcessedData, FloatArray]:
    """The data for the fit and its Coulomb width per joint [rad/s or m/s].

    A periodic log whose trajectory rests (qd = qdd = 0, as excit's do at t = 0) comes back
    conditioned on that rest (:func:`rest_conditioned`) with width 0: the plain sign. Any other
    log comes back as it is, with its velocity noise std (:func:`velocity_noise`).
    """
    noise = velocity_noise(log, data, period, harmonics, cutoff)
    moving = moving_joints(data.q)
    if held is not None:
        moving &= ~np.asarray(held, dtype=bool)
    rested = rest_conditioned(data, moving, noise, harmonics)
    if rested is None:
        return data, noise
    return rested, np.zeros_like(noise)
