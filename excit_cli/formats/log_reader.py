"""Robot logs: joint positions and torques read, checked, and put on a uniform grid.

A log's samples are read by the reader of its format (:mod:`excit_cli.formats.logs`: a ROS 2
bag, a UR RTDE CSV, excit's log CSV, ...); everything below is the same for every format.
excit's own log CSV format (one row per controller sample)::

    t,q_joint1,q_joint2,tau_joint1,tau_joint2[,qd_joint1,...][,qdd_joint1,...][,anything else]
    0.000,0.10,1.20,3.1,-0.4
    ...

Columns are found by name in the header, so their order does not matter and extra columns are
ignored. ``qd_<joint>`` and ``qdd_<joint>`` are used only when present for every joint.
``columns`` maps these canonical names to other header names, or, when every value is a
0-based integer index, reads a file without a header line. Fields are separated by commas (or
semicolons, tabs or blanks, detected from the first line); blank lines and lines starting with
``#`` are skipped. Error messages give 1-based line numbers of the file.

Order of operations: read the samples (a CSV's used cells parsed and checked in blocks, see
:mod:`excit_cli.formats.log_file`), check that time increases, cut the
``start``/``end`` window, refuse
gaps in the stamps and magnitudes beyond the sanity bounds, put the samples on a uniform grid
(resampling when the stamps jitter, within a budget of samples), then convert units and apply
the drive gains. Everything after this module is SI. The column mapping is
:mod:`excit_cli.formats.log_columns`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.choices import DEFAULT_TOPIC
from excit_cli.domain.logs import MIN_ROWS, JointLog
from excit_cli.errors import LogError
from excit_cli.formats.damaged_rows import increasing_rows
from excit_cli.formats.log_columns import parse_columns
from excit_cli.formats.log_samples import LogQuery
from excit_cli.formats.log_window import row_window
from excit_cli.formats.logs import read_any
from excit_cli.identification.log_clock import SNAP_JITTER, uniform
from excit_cli.regular import require_regular

__all__ = ["parse_columns", "read_log"]


# A step longer than this many median steps is a gap (the log is not one recording), not
# jitter or a few dropped samples that interpolation can bridge.
GAP_STEPS = 10.0
# Sanity bounds on the magnitudes read, SI units: far beyond any robot joint, but small enough
# that squares and products in the regressor and the solver stay finite and meaningful.
MAX_TORQUE = 1e6  # [N m or N]
MAX_POSITION = 1e6  # [rad or m]
UNITS = ("rad", "deg")


def read_log(
    path: str | Path,
    joint_names: Sequence[str],
    *,
    prismatic: Sequence[bool] | None = None,
    units: str = "rad",
    columns: Mapping[str, str] | None = None,
    torque_scale: Sequence[float] | None = None,
    start: float | None = None,
    end: float | None = None,
    topic: str = DEFAULT_TOPIC,
    rows: tuple[int | None, int | None] | None = None,
    held: Mapping[str, float] | None = None,
    named: str = "--start/--end",
    log_format: str | None = None,
) -> JointLog:
    """Read, check and convert a robot log.

    Args:
        path: the log: a CSV file or any format of :data:`excit_cli.formats.logs.LOG_READERS`.
        joint_names: the joints to read, in the order wanted for q and tau.
        prismatic: (n,) True for prismatic joints (never converted from degrees); default none.
        units: "rad" or "deg", the unit of revolute positions (and qd/qdd) in the file.
        columns: canonical name ("t", "q_<joint>", "tau_<joint>", "qd_<joint>", "qdd_<joint>")
            -> header name; or, when every value is an integer string, -> 0-based column index
            of a file without a header line.
        torque_scale: (n,) positive drive gains k, tau = k * logged value (e.g. from currents).
        start, end: keep only samples with start <= t <= end [s] (to within 1e-6 of a step),
            before any resampling (a resampled grid is the kept stamps' nominal instants).
        topic: the JointState topic when ``path`` is a ROS 2 bag
            (:mod:`excit_cli.formats.ros2_bag_log`).
        rows: (first, stop): keep only the data rows first <= r < stop (0-based, the first
            data row after the header is 0, damaged rows counted; None: open), instead of
            ``start``/``end``.
        held: joints held still -> their position [rad or m]: a CSV log may lack both their
            columns; q is then that position, qd = qdd = tau = 0 (a held joint's torque is
            no row of a fit), and ``JointLog.unlogged`` names them.
        named: what gave the window, in messages.
        log_format: the name of the reader to use (:data:`excit_cli.formats.logs.LOG_READERS`);
            None: the one that recognises the file.

    Raises:
        LogError: for anything that makes the file or these settings unusable.
    """
    path = Path(path)
    require_regular(path, LogError)  # a bag folder passes: its files are checked as it opens
    names = tuple(joint_names)
    revolute, scale = _check_settings(path, names, prismatic, units, torque_scale, start, end)
    query = LogQuery(names, columns, topic, torque_scale is not None, tuple(held or ()))
    samples = read_any(path, query, log_format)
    absent = samples.absent
    present = np.array([name not in absent for name in names])
    n = int(present.sum())
    t, linenos = samples.t, samples.linenos
    increasing, skipped = increasing_rows(path, t, linenos, samples.skipped)
    t, linenos = t[increasing], linenos[increasing]
    if rows is None:
        window = _window(path, t, start, end, named)
    else:
        window = row_window(path, samples.data_rows()[increasing], rows)
    t, linenos = t[window], linenos[window]
    blocks = {name: values[increasing][window] for name, values in samples.groups()[1:]}
    _check_gaps(path, t, linenos)
    revolute, scale = revolute[present], scale[present]
    to_si = np.where(revolute, math.pi / 180, 1.0) if units == "deg" else np.ones(n)
    labels = list(samples.labels)
    q_labels, tau_labels = labels[1 : 1 + n], labels[1 + n : 1 + 2 * n]
    _check_magnitude(path, blocks["q"], to_si, q_labels, linenos, "positions")
    scaled = torque_scale is not None
    _check_magnitude(path, blocks["tau"], scale, tau_labels, linenos, "torques", scaled)
    t, blocks, resampled = uniform(path, t, blocks)
    _to_si(blocks, revolute if units == "deg" else None, scale)
    if absent:
        blocks = _with_held(blocks, present, [(held or {})[name] for name in absent])
    note = skipped.warning(path, samples.linenos.shape[0] + samples.skipped.count)
    optional_blocks = (blocks.get("qd"), blocks.get("qdd"))
    return JointLog(
        path, names, t, blocks["q"], blocks["tau"], *optional_blocks, resampled,
        skipped.count, skipped.lines, (note,) if note else (), tuple(absent),
    )  # fmt: skip


def _with_held(
    blocks: dict[str, FloatArray], present: NDArray[np.bool_], values: list[float]
) -> dict[str, FloatArray]:
    """The blocks with a column for every joint: the absent held ones at their position."""
    out = {}
    for name, block in blocks.items():
        full = np.zeros((block.shape[0], present.shape[0]))
        full[:, present] = block
        if name == "q":
            full[:, ~present] = values
        out[name] = full
    return out


def _to_si(
    blocks: dict[str, FloatArray], degrees: NDArray[np.bool_] | None, scale: FloatArray
) -> None:
    """Revolute positions (and logged qd, qdd) from degrees where ``degrees``, torques scaled."""
    if degrees is not None:
        for name in blocks.keys() - {"tau"}:
            blocks[name][:, degrees] = np.deg2rad(blocks[name][:, degrees])
    blocks["tau"] = blocks["tau"] * scale


def _window(path: Path, t: FloatArray, start: float | None, end: float | None, named: str) -> slice:
    """The rows with start <= t <= end, at least MIN_ROWS of them."""
    # Inclusive up to round-off: --end 0.009 keeps a stamp computed as 9 * 0.001. The stamps
    # increase, so the window is a slice (views, no copy).
    slack = SNAP_JITTER * float(np.median(np.diff(t)))
    first = 0 if start is None else int(np.searchsorted(t, start - slack, side="left"))
    last = t.shape[0] if end is None else int(np.searchsorted(t, end + slack, side="right"))
    kept = max(last - first, 0)
    if kept < MIN_ROWS:
        lo = t[0] if start is None else start
        hi = t[-1] if end is None else end
        raise LogError(
            path,
            f"the window {lo:g} s to {hi:g} s keeps {kept} of the {t.shape[0]} rows "
            f"(the log spans {t[0]:g} s to {t[-1]:g} s); at least {MIN_ROWS} are needed: "
            f"widen {named}",
        )
    return slice(first, last)


def _check_settings(
    path: Path,
    names: tuple[str, ...],
    prismatic: Sequence[bool] | None,
    units: str,
    torque_scale: Sequence[float] | None,
    start: float | None,
    end: float | None,
) -> tuple[NDArray[np.bool_], FloatArray]:
    """The revolute mask and the drive gains, after checking every setting of read_log."""
    n = len(names)
    if n == 0:
        raise LogError(path, "no joints to read; give at least one joint name")
    if len(set(names)) != n:
        twice = sorted({name for name in names if names.count(name) > 1})
        raise LogError(path, f"joint name(s) given twice: {', '.join(twice)}")
    if units not in UNITS:
        raise LogError(path, f"unknown units '{units}'; use --units rad or --units deg")
    if prismatic is None:
        revolute = np.ones(n, dtype=bool)
    else:
        if len(prismatic) != n:
            raise LogError(
                path, f"prismatic flags for {len(prismatic)} joint(s) but {n} joint(s) are read"
            )
        revolute = ~np.asarray(prismatic, dtype=bool)
    if torque_scale is None:
        scale = np.ones(n)
    else:
        scale = np.asarray(torque_scale, dtype=float).ravel()
        if scale.shape[0] != n:
            raise LogError(
                path,
                f"--torque-scale has {scale.shape[0]} value(s) but {n} joint(s) are read "
                f"({', '.join(names)}); give one drive gain per joint",
            )
        if not np.all(np.isfinite(scale) & (scale > 0)):
            bad = ", ".join(f"{v:g}" for v in scale[~(np.isfinite(scale) & (scale > 0))])
            raise LogError(
                path,
                f"--torque-scale must be positive and finite, got {bad}; flip signs in "
                "the log or the robot model instead",
            )
    for name, value in (("start", start), ("end", end)):
        if value is not None and not math.isfinite(value):
            raise LogError(path, f"--{name} must be a finite time in seconds, got {value}")
    return revolute, scale


def _check_gaps(path: Path, t: FloatArray, linenos: NDArray[np.int64]) -> None:
    """Refuse a jump in the stamps, before resampling could bridge it with made-up samples."""
    steps = np.diff(t)
    h = float(np.median(steps))
    gaps = np.flatnonzero(steps > GAP_STEPS * h)
    if gaps.size:
        k = int(gaps[0])
        raise LogError(
            path,
            f"the time stamps jump by {steps[k]:g} s after t = {t[k]:g} s at line "
            f"{linenos[k]} ({steps[k] / h:.3g} times the median step {h:g} s)"
            + (f", and {gaps.size - 1} more time(s) later" if gaps.size > 1 else "")
            + "; a log must be one continuous recording: cut it with --start/--end",
        )


# kind -> (bound, revolute unit, prismatic unit, the option that scales it)
_BOUNDS = {
    "positions": (MAX_POSITION, "rad", "m", "--units"),
    "torques": (MAX_TORQUE, "N m", "N", "--torque-scale"),
}


def _check_magnitude(
    path: Path,
    values: FloatArray,
    to_si: FloatArray,
    labels: list[str],
    linenos: NDArray[np.int64],
    kind: str,
    scaled: bool = False,
) -> None:
    """Refuse a column whose SI value (``values * to_si``) exceeds its sanity bound anywhere.

    Args:
        kind: "positions" or "torques".
        scaled: whether to_si holds gains from --torque-scale (said in the message).
    """
    bound, unit, other, option = _BOUNDS[kind]
    peak = np.max(np.abs(values), axis=0) * to_si
    over = np.flatnonzero(peak > bound)
    if over.size == 0:
        return
    c = int(over[0])
    r = int(np.flatnonzero(np.abs(values[:, c]) * to_si[c] > bound)[0])
    raise LogError(
        path,
        f"column {labels[c]} reaches {values[r, c] * to_si[c]:g} {unit}"
        + (" (times --torque-scale)" if scaled else "")
        + f" at line {linenos[r]}; {kind} must stay within {bound:g} {unit} (or {other}): "
        f"check the column's unit and {option}",
    )
