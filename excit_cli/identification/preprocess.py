"""From a robot log to q, qd, qdd and tau ready for identification.

Periodic logs (the paper's Fig. 1): the robot ran the excitation trajectory for several periods.
The settling period(s) are dropped, the remaining whole periods are averaged sample by sample
(the torque noise variance drops by the number of periods), and the positions are
differentiated exactly in the frequency domain: the trajectory holds harmonics 0..L only, so
every other DFT bin is noise and is zeroed (a rectangular window), and each kept bin k is
multiplied by (i k w) per derivative. Nothing is lost at the period boundaries because the
averaged period is periodic by construction.

Non-periodic logs: a zero-phase Butterworth low-pass on positions and torques, central
differences of the filtered positions, then decimation.

Velocities: with ``velocities="logged"`` the logged qd are used instead of differentiated
positions, treated as q is (period-averaged and band-limited, or low-passed), and qdd is
their derivative (the logged qdd when the log has them). By default (or "differentiate")
logged qd are left out, and the processed data says so in its ``warnings``.

Non-periodic settings (docs/design.md, "Single runs"): by default cutoff = min(10 Hz, 0.2 x
the processed rate) and the decimation d = max(1, floor(rate / (10 x cutoff))), so a 1 kHz
log is filtered at 10 Hz and decimated by 10 and a 100 Hz log at 10 Hz without decimation;
either may be given, and each is checked against the log's rate.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray, IndexArray
from excit_cli.domain.logs import JointLog
from excit_cli.errors import LogError, SettingsError, ShapeError, TooFewPeriodsError
from excit_cli.identification.log_clock import fit_clock
from excit_cli.identification.preprocess_options import (
    single_run_rule,
    slow_samples,
    velocity_source,
    zero_phase_filter,
)
from excit_cli.trajectory.sampling import LOG_DRIFT, LOGGED_STEP_TOLERANCE, steps_per_period


@dataclass(frozen=True)
class ProcessedData:
    """Signals ready for identification, SI units.

    Attributes:
        t: (M,) sample times [s], uniform.
        q: (M, n) positions [rad or m].
        qd: (M, n) velocities [rad/s or m/s].
        qdd: (M, n) accelerations [rad/s^2 or m/s^2].
        tau: (M, n) joint torques or forces [N m or N].
        method: "periodic" or "non-periodic".
        periods: whole periods averaged (0 for non-periodic).
        noise_var: (n,) variance of one raw torque sample per joint [(N m)^2 or N^2]. Periodic:
            the period-to-period variance (ddof=1) at each phase, averaged over the period.
            Non-periodic: the variance (ddof=1) of tau minus its low-passed version.
        raw_tau: (K, n) the raw torque samples on the processed grid, those eps_r scores
            [N m or N]: periodic, every sample of the periods averaged; non-periodic, the raw
            torque of each kept (every d-th) sample.
        raw_index: (K,) for each raw sample, the index into t of its phase (periodic) or of its
            own row (non-periodic).
        cutoff: the low-pass cutoff used [Hz] (None: periodic).
        decimation: samples per kept sample (1 for periodic).
        velocities: "logged" or "differentiated", where qd came from.
        warnings: one-line warnings of the log and its processing (skipped rows, unused qd).
        skipped_count, skipped_lines: the log's damaged rows skipped, and the first 20 lines.
        slow_rows: processed rows where a moving joint is slower than the log's velocity
            resolution (single runs; :func:`slow_samples`).
        fit_rows: (M,) True for the rows the fit uses (None: every row); every row is scored.
        unlogged: held joints the log has no columns for (their q held, tau 0: not data).
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    tau: FloatArray
    method: Literal["periodic", "non-periodic"]
    periods: int
    noise_var: FloatArray
    raw_tau: FloatArray
    raw_index: IndexArray
    cutoff: float | None = None
    decimation: int = 1
    velocities: Literal["logged", "differentiated"] = "differentiated"
    warnings: tuple[str, ...] = ()
    skipped_count: int = 0
    skipped_lines: tuple[int, ...] = ()
    slow_rows: int = 0
    fit_rows: NDArray[np.bool_] | None = None
    unlogged: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1:
            raise ShapeError("ProcessedData.t", "(M,)", t.shape)
        object.__setattr__(self, "t", t)
        q = np.asarray(self.q, dtype=float)
        if q.ndim != 2 or q.shape[0] != t.shape[0]:
            raise ShapeError("ProcessedData.q", "(M, n)", q.shape)
        object.__setattr__(self, "q", q)
        for name in ("qd", "qdd", "tau"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != q.shape:
                raise ShapeError(f"ProcessedData.{name}", "(M, n)", value.shape)
            object.__setattr__(self, name, value)
        n = q.shape[1]
        noise_var = np.asarray(self.noise_var, dtype=float)
        if noise_var.shape != (n,):
            raise ShapeError("ProcessedData.noise_var", "(n,)", noise_var.shape)
        object.__setattr__(self, "noise_var", noise_var)
        raw_tau = np.asarray(self.raw_tau, dtype=float)
        if raw_tau.ndim != 2 or raw_tau.shape[1] != n:
            raise ShapeError("ProcessedData.raw_tau", "(K, n)", raw_tau.shape)
        object.__setattr__(self, "raw_tau", raw_tau)
        raw_index = np.asarray(self.raw_index, dtype=np.intp)
        if raw_index.shape != raw_tau.shape[:1]:
            raise ShapeError("ProcessedData.raw_index", "(K,)", raw_index.shape)
        object.__setattr__(self, "raw_index", raw_index)
        if self.method not in ("periodic", "non-periodic"):
            raise SettingsError(f"unknown processing method '{self.method}'")
        if self.fit_rows is not None:
            fit_rows = np.asarray(self.fit_rows, dtype=bool)
            if fit_rows.shape != t.shape:
                raise ShapeError("ProcessedData.fit_rows", "(M,)", fit_rows.shape)
            object.__setattr__(self, "fit_rows", fit_rows)

    @property
    def rows_left_out(self) -> int:
        """Processed rows the fit leaves out (0: it uses every row)."""
        return 0 if self.fit_rows is None else int(np.sum(~self.fit_rows))

    def fitted(self) -> ProcessedData:
        """The rows the fit uses and their raw samples (itself when that is every row)."""
        if self.fit_rows is None:
            return self
        rows = self.fit_rows
        raw = rows[self.raw_index]
        renumbered = (np.cumsum(rows) - 1)[self.raw_index[raw]]
        picked = {name: getattr(self, name)[rows] for name in ("t", "q", "qd", "qdd", "tau")}
        return dataclasses.replace(
            self, **picked, raw_tau=self.raw_tau[raw], raw_index=renumbered, fit_rows=None
        )

    @property
    def dt(self) -> float:
        """Sample period of the processed signals [s]."""
        return float((self.t[-1] - self.t[0]) / max(self.t.shape[0] - 1, 1))


def process_periodic(
    log: JointLog,
    period: float,
    harmonics: int,
    settle_periods: int = 1,
    tau_harmonics: int | None = None,
    velocities: str | None = None,
) -> ProcessedData:
    """Average the whole periods of a periodic log and differentiate in the frequency domain.

    Args:
        log: a log of the trajectory run for several periods.
        period: the trajectory period T [s].
        harmonics: L, the highest harmonic of the trajectory; position bins above it are zeroed.
        settle_periods: whole periods dropped from the start (transients, friction settling).
        tau_harmonics: if given, torque bins above it are zeroed too; by default the torques
            are only averaged (they hold harmonics above L through the nonlinear dynamics).
        velocities: "logged", "differentiate", or None (differentiate).

    Returns:
        One period of P = T / dt samples, starting at the first sample used (log time).

    Raises:
        SettingsError: for a non-positive period, harmonics < 1 or settle_periods < 0.
        LogError: if the log does not fit: T not a whole number of samples, fewer than two whole
            periods after settling, or harmonics not below P / 2.
    """
    _check_periodic_settings(period, harmonics, settle_periods, tau_harmonics)
    logged, warnings = velocity_source(log, velocities)
    P = _samples_per_period(log, period, harmonics, tau_harmonics)
    first, whole = _whole_periods(log, period, P, settle_periods)
    used = slice(first, first + whole * P)
    n = log.n_joints
    q_periods = log.q[used].reshape(whole, P, n)
    tau_periods = log.tau[used].reshape(whole, P, n)
    q, qd, qdd = _spectral_derivatives(q_periods.mean(axis=0), period, harmonics)
    if logged:
        qd, qdd = _logged_periodic(log, used, whole, period, harmonics)
    tau = tau_periods.mean(axis=0)
    if tau_harmonics is not None:
        tau_spectrum = np.fft.rfft(tau, axis=0)
        tau_spectrum[tau_harmonics + 1 :] = 0.0
        tau = np.fft.irfft(tau_spectrum, n=P, axis=0)
    return ProcessedData(
        t=log.t[first] + period / P * np.arange(P),  # the period's grid
        q=q,
        qd=qd,
        qdd=qdd,
        tau=tau,
        method="periodic",
        periods=whole,
        noise_var=tau_periods.var(axis=0, ddof=1).mean(axis=0),
        raw_tau=log.tau[used].copy(),
        raw_index=np.tile(np.arange(P), whole),
        velocities="logged" if logged else "differentiated",
        warnings=log.warnings + warnings,
        skipped_count=log.skipped_count,
        skipped_lines=log.skipped_lines,
        unlogged=log.unlogged,
    )


def _logged_periodic(
    log: JointLog, used: slice, whole: int, period: float, harmonics: int
) -> tuple[FloatArray, FloatArray]:
    """qd, qdd (P, n) of one period from the logged qd (and qdd), averaged and band-limited."""
    assert log.qd is not None

    def mean(values: FloatArray) -> FloatArray:
        return values[used].reshape(whole, -1, log.n_joints).mean(axis=0)

    qd, qdd, _ = _spectral_derivatives(mean(log.qd), period, harmonics)
    if log.qdd is not None:
        qdd = _spectral_derivatives(mean(log.qdd), period, harmonics)[0]
    return qd, qdd


def _check_periodic_settings(
    period: float, harmonics: int, settle_periods: int, tau_harmonics: int | None
) -> None:
    """Refuse settings of :func:`process_periodic` that no log could fit."""
    if not (np.isfinite(period) and period > 0):
        raise SettingsError(f"the trajectory period must be a positive time [s], got {period}")
    if harmonics < 1:
        raise SettingsError(f"the number of harmonics must be at least 1, got {harmonics}")
    if settle_periods < 0:
        raise SettingsError(f"settle_periods must be 0 or more, got {settle_periods}")
    if tau_harmonics is not None and tau_harmonics < 0:
        raise SettingsError(f"tau_harmonics must be 0 or more, got {tau_harmonics}")


def _samples_per_period(
    log: JointLog, period: float, harmonics: int, tau_harmonics: int | None
) -> int:
    """P, the whole number of log samples in one period, fine enough for the harmonics.

    The sample period is the line through the stamps (:func:`fit_clock`: on a grid the
    reader made uniform it is the grid's step; on stamps kept as logged, within 1 % of a
    step of it, the line's slope, which the jitter does not bias).
    """
    dt = fit_clock(log.t).step
    tolerance = max(LOGGED_STEP_TOLERANCE, LOG_DRIFT / log.t.shape[0])  # relative
    P = steps_per_period(period, dt, tolerance)
    if P is None:
        ratio = period / dt
        near = max(round(ratio), 1)
        raise LogError(
            log.path,
            f"the log's clock runs at {1 / dt:.9g} Hz (sample period {dt:.9g} s fitted to its "
            f"{log.t.shape[0]} stamps): {ratio:.9g} samples per period of {period:g} s, "
            f"{abs(ratio - near):.3g} from the nearest whole number {near} (tolerance "
            f"{tolerance * ratio:.2g}; {near} would need {near / period:.9g} Hz); "
            "check the period (--period or the coefficients file), "
            "or identify the log as one pass with --non-periodic",
        )
    for name, value in (("harmonics", harmonics), ("tau_harmonics", tau_harmonics)):
        if value is not None and 2 * value >= P:
            raise LogError(
                log.path,
                f"{name} {value} is not below half the {P} samples per period; the log's "
                f"sample period {dt:.9g} s is too coarse for it",
            )
    return P


def _whole_periods(log: JointLog, period: float, P: int, settle_periods: int) -> tuple[int, int]:
    """(first sample used, whole periods used) after the settling periods; at least two."""
    N = log.t.shape[0]
    first = settle_periods * P
    whole = max(N - first, 0) // P
    if whole < 2:
        most = N // P - 2
        fix = (
            f"give --settle-periods {most}"
            + (" or less" if most > 0 else "")
            + " (settling periods dropped), "
            if 0 <= most < settle_periods
            else ""
        )
        raise TooFewPeriodsError(
            log.path,
            f"fewer than two whole periods of {period:g} s remain after dropping "
            f"{settle_periods} settling period(s) (the log holds {N / P:.3g} periods); {fix}"
            "record a longer log, or identify it as one pass with --non-periodic",
            N / P,
            period,
            settle_periods,
        )
    return first, whole


def _spectral_derivatives(
    q_mean: FloatArray, period: float, harmonics: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """q, qd, qdd (P, n) of one averaged period, harmonics 0..L kept, (i k w) per derivative."""
    P = q_mean.shape[0]
    omega = 2.0 * np.pi / period
    spectrum = np.fft.rfft(q_mean, axis=0)
    spectrum[harmonics + 1 :] = 0.0
    iw = (1j * omega * np.arange(spectrum.shape[0]))[:, None]
    q = np.fft.irfft(spectrum, n=P, axis=0)
    qd = np.fft.irfft(spectrum * iw, n=P, axis=0)
    qdd = np.fft.irfft(spectrum * iw**2, n=P, axis=0)
    return q, qd, qdd


def process_nonperiodic(
    log: JointLog,
    cutoff: float | None,
    decimation: int | None = 1,
    order: int = 4,
    velocities: str | None = None,
    drop_slow: bool = False,
) -> ProcessedData:
    """Low-pass (zero phase), differentiate by central differences, decimate.

    A Butterworth filter forward and backward (scipy ``sosfiltfilt``: order 2 * ``order``, no
    phase lag), then second-order central differences of q (or of the logged qd). The ends are
    padded by odd reflection over about 3 / cutoff s: qdd is biased within that of either end.

    Args:
        cutoff: low-pass cutoff frequency [Hz], or None for the rule of :func:`single_run_rule`;
            must be below the Nyquist frequency of the decimated signal, 1 / (2 dt decimation).
        decimation: keep every ``decimation``-th sample after filtering and differentiating
            (None: the rule).
        order: Butterworth order of each pass.
        velocities: "logged", "differentiate", or None (differentiate).
        drop_slow: leave the rows where a moving joint is slower than the log's velocity
            resolution (:func:`slow_samples`; docs/design.md, "Single runs") out of the fit
            (``fit_rows``); they are counted (``slow_rows``) either way, and always scored.

    Raises:
        SettingsError: for a non-positive cutoff, decimation or order.
        LogError: if the cutoff is not below the Nyquist frequency or the log is too short for
            the filter's edge padding.
    """
    logged, warnings = velocity_source(log, velocities)
    cutoff, decimation = single_run_rule(1.0 / log.dt, cutoff, decimation)
    q_f, qd, qdd, tau_f = _filtered(log, cutoff, decimation, order, logged)
    kept = slice(None, None, decimation)
    slow = slow_samples(log.q, q_f, qd, cutoff)[kept]
    return ProcessedData(
        t=log.t[kept],
        q=q_f[kept],
        qd=qd[kept],
        qdd=qdd[kept],
        tau=tau_f[kept],
        method="non-periodic",
        periods=0,
        noise_var=(log.tau - tau_f).var(axis=0, ddof=1),
        # scored on the processed grid: the raw torque of each kept sample (docs/design.md)
        raw_tau=log.tau[kept].copy(),
        raw_index=np.arange(slow.shape[0]),
        cutoff=cutoff,
        slow_rows=int(slow.sum()),
        fit_rows=_fast_rows(log, slow) if drop_slow else None,
        decimation=decimation,
        velocities="logged" if logged else "differentiated",
        warnings=log.warnings + warnings,
        skipped_count=log.skipped_count,
        skipped_lines=log.skipped_lines,
        unlogged=log.unlogged,
    )


def _filtered(
    log: JointLog, cutoff: float, decimation: int, order: int, logged: bool
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(N, n) low-passed q, qd, qdd and tau (qd: the logged one if ``logged``, else from q)."""
    from scipy import signal  # imported here: seconds of start-up, used by this path only

    sos, pad = zero_phase_filter(log, cutoff, decimation, order)
    q_f = signal.sosfiltfilt(sos, log.q, axis=0, padlen=pad)
    tau_f = signal.sosfiltfilt(sos, log.tau, axis=0, padlen=pad)
    if logged:
        assert log.qd is not None
        qd = signal.sosfiltfilt(sos, log.qd, axis=0, padlen=pad)
    else:
        qd = np.gradient(q_f, log.t, axis=0, edge_order=2)
    if logged and log.qdd is not None:
        qdd = signal.sosfiltfilt(sos, log.qdd, axis=0, padlen=pad)
    else:
        qdd = np.gradient(qd, log.t, axis=0, edge_order=2)
    return q_f, qd, qdd, tau_f


# Fewer samples left after drop_slow: the log is mostly rest, refused.
MIN_FAST_FRACTION = 0.1


def _fast_rows(log: JointLog, slow: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(M,) the processed rows that are not slow; refused when fewer than a tenth are left."""
    rows = ~slow
    if rows.sum() < MIN_FAST_FRACTION * rows.shape[0]:
        raise LogError(
            log.path,
            f"only {rows.sum()} of {rows.shape[0]} samples move faster than the log's velocity "
            "resolution; is the robot moving in this log? (cut its rest with --start/--end)",
        )
    return rows
