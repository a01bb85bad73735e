"""Options of the preprocessing: where qd comes from; single runs' filter, its rule, slow rows.

Single runs (docs/design.md, "Single runs"): cutoff = min(10 Hz, 0.2 x the processed rate),
decimation d = max(1, floor(rate / (10 x cutoff))); each may be given instead.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.domain.logs import JointLog
from excit_cli.errors import LogError, SettingsError, UnknownChoiceError
from excit_cli.identification.motion import moving_joints
from excit_cli.options import CUTOFF, DECIMATION

# The rule for single runs: cutoff at most 10 Hz (above the bandwidth of joint control, so
# the motion passes) and at most 0.2 x the processed rate; the processed rate at least 10 x
# the cutoff (a 1 kHz log: 10 Hz, decimated by 10; a 100 Hz log: 10 Hz, not decimated).
MAX_CUTOFF = 10.0  # [Hz]
CUTOFF_FRACTION = 0.2
RATE_PER_CUTOFF = 10.0


def single_run_rule(rate: float, cutoff: float | None, decimation: int | None) -> tuple[float, int]:
    """(cutoff [Hz], decimation) for a log sampled at ``rate`` [Hz]; None picks by the rule."""
    if decimation is None:
        base = min(MAX_CUTOFF, CUTOFF_FRACTION * rate) if cutoff is None else cutoff
        decimation = max(1, math.floor(rate / (RATE_PER_CUTOFF * base) * (1 + 1e-3)))
    if cutoff is None:
        cutoff = min(MAX_CUTOFF, CUTOFF_FRACTION * rate / max(decimation, 1))
    return cutoff, decimation


VELOCITIES = ("logged", "differentiate")


def velocity_source(log: JointLog, velocities: str | None) -> tuple[bool, tuple[str, ...]]:
    """(whether logged qd are used, the warning when logged ones are left out).

    The default (None) differentiates the positions: on a 100 Hz field log with 1e-4 rad
    positions, logged qd as good as 1e-3 rad/s gave the same validation eps_r and noisier
    ones a worse one (docs/files.md, "Field logs and single runs").
    """
    if velocities is not None and velocities not in VELOCITIES:
        raise UnknownChoiceError("velocities", velocities, VELOCITIES)
    if velocities == "logged" and log.qd is None:
        raise LogError(
            log.path,
            "--velocities logged: the log has no qd_<joint> column for every joint; map them "
            "with --columns qd_<joint>=..., or use --velocities differentiate",
        )
    if velocities == "logged":
        return True, ()
    if log.qd is None:
        return False, ()
    default = ", the default" if velocities is None else ""
    return False, (
        f"{log.path}: the logged velocities (qd_<joint>) are not used: the positions are "
        f"differentiated (--velocities differentiate{default}); --velocities logged uses them",
    )


def default_text(rate: float) -> str:
    """'--cutoff C --decimate D', the rule's choice for a log sampled at ``rate`` [Hz]."""
    cutoff, decimation = single_run_rule(rate, None, None)
    return f"--cutoff {cutoff:g} --decimate {decimation}"


def check_single_run_options(
    non_periodic: bool, cutoff: float | None, decimation: int | None
) -> None:
    """Refuse --cutoff / --decimate without --non-periodic (they would be ignored) or outside
    their bounds (:data:`~excit_cli.options.CUTOFF`, :data:`~excit_cli.options.DECIMATION`).

    Raises:
        SettingsError: naming the option given.
    """
    if cutoff is not None:
        CUTOFF.check(cutoff, "--cutoff")
    if decimation is not None:
        DECIMATION.check(decimation, "--decimate")
    given = [
        name for name, v in (("--cutoff", cutoff), ("--decimate", decimation)) if v is not None
    ]
    if given and not non_periodic:
        raise SettingsError(
            f"{' and '.join(given)} {'are' if len(given) > 1 else 'is'} for --non-periodic "
            "logs (a periodic log is differentiated in the frequency domain); add "
            "--non-periodic or leave them out"
        )


SLOW_ROWS = ("keep", "drop")


def check_slow_rows(slow_rows: str | None, non_periodic: bool, unloaded: bool) -> None:
    """Refuse an unknown ``--slow-rows``, one without ``--non-periodic`` (it would be ignored)
    and ``drop`` with ``--unloaded-log``.

    Raises:
        UnknownChoiceError: not keep or drop.
        SettingsError: for a periodic log (no slow rows: its velocities are period-averaged),
            or drop with ``--unloaded-log`` (the two runs' difference pairs rows one for one).
    """
    if slow_rows is None:
        return
    if slow_rows not in SLOW_ROWS:
        raise UnknownChoiceError("--slow-rows setting", slow_rows, SLOW_ROWS)
    if not non_periodic:
        raise SettingsError(
            "--slow-rows is for --non-periodic logs (a periodic log's period-averaged "
            "velocities have no slow rows); add --non-periodic or leave it out"
        )
    if slow_rows == "drop" and unloaded:
        raise SettingsError(
            "--slow-rows drop does not go with --unloaded-log: the difference of the two runs "
            "pairs their rows one for one, so none is left out; leave it out"
        )


def slow_samples(
    q: FloatArray, q_f: FloatArray, qd: FloatArray, cutoff: float
) -> NDArray[np.bool_]:
    """(N,) True where a moving joint is slower than its velocity resolution (drop_slow)."""
    resolution = 2 * np.pi * cutoff * np.sqrt(np.mean((q - q_f) ** 2, axis=0))
    moving = moving_joints(q_f)  # a still joint's speed says nothing of friction signs
    return np.asarray(np.any((np.abs(qd) < resolution) & moving, axis=1))


def zero_phase_filter(
    log: JointLog, cutoff: float, decimation: int, order: int
) -> tuple[FloatArray, int]:
    """(Butterworth second-order sections, edge padding in samples) of a log that fits them."""
    from scipy import signal  # imported here: seconds of start-up, used by this path only

    if not (np.isfinite(cutoff) and cutoff > 0):
        raise SettingsError(f"the cutoff frequency must be positive [Hz], got {cutoff}")
    if cutoff < CUTOFF.low:  # the rule's own, from a large --decimate
        raise LogError(
            log.path,
            f"the cutoff {cutoff:g} Hz is below {CUTOFF.low:g} Hz, where the filter would "
            f"remove the motion (without --cutoff it is 0.2 x the rate after decimation, "
            f"{1 / log.dt:g} Hz / {decimation}); give a smaller --decimate or a --cutoff",
        )
    if decimation < 1:
        raise SettingsError(f"the decimation must be 1 or more, got {decimation}")
    if order < 1:
        raise SettingsError(f"the filter order must be 1 or more, got {order}")
    dt = log.dt
    fs = 1.0 / dt
    nyquist = fs / (2 * decimation)
    if cutoff >= nyquist:
        rate = f"{fs:g} Hz sampling" + (f" decimated by {decimation}" if decimation > 1 else "")
        most = _most_decimation(fs, cutoff)
        fix = f"--decimate {most}" + (" or less" if most > 1 else "") if most >= 1 else ""
        raise LogError(
            log.path,
            f"the cutoff {cutoff:g} Hz is not below the Nyquist frequency {nyquist:g} Hz of the "
            f"log's {rate}; give --cutoff below {nyquist:g} Hz"
            + (f" or {fix}" if fix and decimation > 1 else "")
            + f" (by default this log gets {default_text(fs)})",
        )
    sos = signal.butter(order, cutoff, fs=fs, output="sos")
    # scipy's own default padlen for sosfiltfilt; the signal must be longer than it.
    padlen = 3 * (2 * len(sos) + 1 - min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum()))
    samples = log.t.shape[0]
    if samples <= padlen:
        raise LogError(
            log.path,
            f"the log has {samples} samples but the order-{order} zero-phase filter needs more "
            f"than {padlen}; record a longer log",
        )
    # scipy's short default padding leaves start-up transients of the order of the signal's
    # slope near both ends; about three time constants (3 / cutoff) of odd extension let them
    # die out inside the padding. Short logs get as much as they have.
    pad = min(max(padlen, round(3.0 * fs / cutoff)), samples - 1)
    return sos, pad


def _most_decimation(rate: float, cutoff: float) -> int:
    """The largest decimation d with rate / (2 d) > cutoff (a rate off by round-off counts)."""
    x = rate / (2 * cutoff)
    n = round(x)
    return n - 1 if abs(x - n) <= 1e-9 * x else math.floor(x)
