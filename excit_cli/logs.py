"""Robot logs: joint positions and torques read from a CSV file, checked, on a uniform grid.

File format (one row per controller sample)::

    t,q_joint1,q_joint2,tau_joint1,tau_joint2[,qd_joint1,...][,qdd_joint1,...][,anything else]
    0.000,0.10,1.20,3.1,-0.4
    ...

Columns are found by name in the header, so their order does not matter and extra columns are
ignored. ``qd_<joint>`` and ``qdd_<joint>`` are used only when present for every joint.
``columns`` maps these canonical names to other header names, or, when every value is a
0-based integer index, reads a file without a header line. Fields are separated by commas (or
semicolons, tabs or blanks, detected from the first line); blank lines and lines starting with
``#`` are skipped. Error messages give 1-based line numbers of the file.

Order of operations: parse and check every used cell, check that time increases, cut the
``start``/``end`` window, put the samples on a uniform grid (resampling when the stamps
jitter), then convert units and apply the drive gains. Everything after this module is SI.
"""

from __future__ import annotations

import csv
import difflib
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from excit_cli.errors import LogError, SettingsError, ShapeError

FloatArray = NDArray[np.float64]

# A sample spacing varying by more than this fraction of the median spacing is controller
# jitter: index-based processing (period averaging, central differences) would then mix up
# phases, so the signals are resampled onto a uniform grid.
RESAMPLE_JITTER = 0.01
# Stamps within this fraction of a step of the ideal grid differ only by the round-off of
# writing them out; they are replaced by the exact grid so that dt is exact downstream.
SNAP_JITTER = 1e-6
MIN_ROWS = 3
UNITS = ("rad", "deg")
_DERIVATIVES = ("qd", "qdd")
_INDEX = re.compile(r"\d+")
# Headers longer than this are abbreviated in error messages to keep them on one line.
_SHOWN_HEADER = 12


@dataclass(frozen=True)
class JointLog:
    """A robot log on a uniform time grid, SI units.

    Attributes:
        path: the file it was read from (only used in messages).
        joint_names: (n,) the joints, in the order of the columns of q and tau.
        t: (N,) sample times [s], uniform (exactly, or to within 1% of dt when the stamps
            jittered slightly and were kept as logged).
        q: (N, n) positions [rad or m].
        tau: (N, n) joint torques or forces [N m or N].
        qd: (N, n) logged velocities [rad/s or m/s], or None when the file has none.
        qdd: (N, n) logged accelerations [rad/s^2 or m/s^2], or None when the file has none.
        resampled: True when the time stamps were irregular and every signal was resampled.
    """

    path: Path
    joint_names: tuple[str, ...]
    t: FloatArray
    q: FloatArray
    tau: FloatArray
    qd: FloatArray | None = None
    qdd: FloatArray | None = None
    resampled: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))
        object.__setattr__(self, "joint_names", tuple(str(n) for n in self.joint_names))
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.shape[0] < 2:
            raise ShapeError("JointLog.t", "(N,) with N >= 2", t.shape)
        object.__setattr__(self, "t", t)
        expected = (t.shape[0], len(self.joint_names))
        for name in ("q", "tau", *_DERIVATIVES):
            value = getattr(self, name)
            if value is None and name in _DERIVATIVES:
                continue
            value = np.asarray(value, dtype=float)
            if value.shape != expected:
                raise ShapeError(f"JointLog.{name}", "(N, n_joints)", value.shape)
            object.__setattr__(self, name, value)

    @property
    def dt(self) -> float:
        """Sample period [s]: the mean spacing, which equals the grid step on a uniform grid."""
        return float((self.t[-1] - self.t[0]) / (self.t.shape[0] - 1))

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)


def parse_columns(text: str) -> dict[str, str]:
    """Parse the command-line column mapping "t=time,q_joint1=pos1,tau_joint1=cur1".

    Returns:
        canonical name -> file column (a header name, or a 0-based index as a string).

    Raises:
        SettingsError: for an empty text, an item that is not NAME=COLUMN, or a name given twice.
    """
    example = "write NAME=COLUMN pairs separated by commas, e.g. t=time,q_joint1=pos1"
    if not text.strip():
        raise SettingsError(f"--columns: the mapping is empty; {example}")
    mapping: dict[str, str] = {}
    for item in text.split(","):
        key, sep, value = (part.strip() for part in item.partition("="))
        if not item.strip():
            raise SettingsError(f"--columns: empty item in '{text}' (doubled or trailing comma)")
        if not sep or not key or not value or "=" in value:
            raise SettingsError(f"--columns: '{item.strip()}' is not NAME=COLUMN; {example}")
        if key in mapping:
            raise SettingsError(f"--columns: '{key}' is mapped twice")
        mapping[key] = value
    return mapping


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
) -> JointLog:
    """Read, check and convert a robot log.

    Args:
        path: the CSV file.
        joint_names: the joints to read, in the order wanted for q and tau.
        prismatic: (n,) True for prismatic joints (never converted from degrees); default none.
        units: "rad" or "deg", the unit of revolute positions (and qd/qdd) in the file.
        columns: canonical name ("t", "q_<joint>", "tau_<joint>", "qd_<joint>", "qdd_<joint>")
            -> header name; or, when every value is an integer string, -> 0-based column index
            of a file without a header line.
        torque_scale: (n,) positive drive gains k, tau = k * logged value (e.g. from currents).
        start, end: keep only samples with start <= t <= end [s] (to within 1e-6 of a step),
            before any resampling, so a resampled grid starts at the first stamp kept.

    Raises:
        LogError: for anything that makes the file or these settings unusable.
    """
    path = Path(path)
    names = tuple(joint_names)
    revolute, scale = _check_settings(path, names, prismatic, units, torque_scale, start, end)
    table = _read_table(path)
    index, labels, optional, has_header = _resolve_columns(path, table, names, columns)
    data = _numbers(path, table, index, labels, has_header)
    _check_time(path, data[:, 0], table.body(has_header).linenos)

    t = data[:, 0]
    # Inclusive up to round-off: --end 0.009 keeps a stamp computed as 9 * 0.001.
    slack = SNAP_JITTER * float(np.median(np.diff(t)))
    keep = np.ones(t.shape[0], dtype=bool)
    if start is not None:
        keep &= t >= start - slack
    if end is not None:
        keep &= t <= end + slack
    if keep.sum() < MIN_ROWS:
        lo = t[0] if start is None else start
        hi = t[-1] if end is None else end
        raise LogError(
            path,
            f"the window {lo:g} s to {hi:g} s keeps {int(keep.sum())} of the {t.shape[0]} rows "
            f"(the log spans {t[0]:g} s to {t[-1]:g} s); at least {MIN_ROWS} are needed: "
            "widen --start/--end",
        )
    data = data[keep]

    n = len(names)
    blocks = {"q": data[:, 1 : 1 + n], "tau": data[:, 1 + n : 1 + 2 * n]}
    for k, name in enumerate(optional):
        blocks[name] = data[:, 1 + (2 + k) * n : 1 + (3 + k) * n]
    t, blocks, resampled = _uniform(path, data[:, 0], blocks)

    if units == "deg":
        for name in ("q", *optional):
            blocks[name][:, revolute] = np.deg2rad(blocks[name][:, revolute])
    blocks["tau"] = blocks["tau"] * scale
    return JointLog(
        path,
        names,
        t,
        blocks["q"],
        blocks["tau"],
        blocks.get("qd"),
        blocks.get("qdd"),
        resampled,
    )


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


@dataclass(frozen=True)
class _Table:
    """The file's fields as text: an optional header and the data rows with their line numbers."""

    rows: list[list[str]]
    linenos: list[int]

    @property
    def first(self) -> list[str]:
        return self.rows[0]

    def body(self, has_header: bool) -> _Table:
        """The data rows: all rows, or all but the header."""
        skip = 1 if has_header else 0
        return _Table(self.rows[skip:], self.linenos[skip:])


def _read_table(path: Path) -> _Table:
    if not path.exists():
        raise LogError(path, "no such file; check the path")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise LogError(
            path, f"cannot read the file ({reason}); give a readable UTF-8 CSV file"
        ) from exc
    lines: list[str] = []
    linenos: list[int] = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            lines.append(stripped)
            linenos.append(number)
    if not lines:
        raise LogError(path, "the file is empty; give a CSV log with a header and data rows")
    delimiter = next((d for d in ",;\t" if d in lines[0]), None)
    if delimiter is None:
        rows = [line.split() for line in lines]
    else:
        rows = [[field.strip() for field in row] for row in csv.reader(lines, delimiter=delimiter)]
    if len(rows) != len(lines):
        raise LogError(path, "a quoted field spans several lines; write one sample per line")
    return _Table(rows, linenos)


def _canonical(names: tuple[str, ...], prefix: str) -> list[str]:
    return [f"{prefix}_{name}" for name in names]


def _resolve_columns(
    path: Path, table: _Table, names: tuple[str, ...], columns: Mapping[str, str] | None
) -> tuple[list[int], list[str], tuple[str, ...], bool]:
    """Column indices of t, q, tau (and qd, qdd when complete), in that order.

    Returns:
        indices, a label per index for messages, the derivative blocks found ("qd", "qdd"),
        and whether the first row is a header.
    """
    mapping = dict(columns or {})
    required = ["t", *_canonical(names, "q"), *_canonical(names, "tau")]
    optional = {d: _canonical(names, d) for d in _DERIVATIVES}
    valid = set(required).union(*optional.values())
    for key in mapping:
        if key not in valid:
            close = difflib.get_close_matches(key, sorted(valid), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise LogError(
                path,
                f"--columns maps unknown name '{key}'{hint}; valid names are t, q_<joint>, "
                f"tau_<joint>, qd_<joint>, qdd_<joint> for joints {', '.join(names)}",
            )
    is_index = [bool(_INDEX.fullmatch(v.strip())) for v in mapping.values()]
    if any(is_index) and not all(is_index):
        raise LogError(
            path,
            "--columns mixes header names and 0-based column indices; use names for a file "
            "with a header line, indices for a file without one",
        )
    if mapping and all(is_index):
        return _resolve_indices(path, table, mapping, required, optional)

    header = table.first
    position: dict[str, int] = {}
    for i, field in enumerate(header):
        position.setdefault(field, i)

    def file_name(canonical: str) -> str:
        return mapping.get(canonical, canonical).strip()

    missing = [c for c in required if file_name(c) not in position]
    if missing:
        shown = [c if file_name(c) == c else f"'{file_name(c)}' (for {c})" for c in missing]
        listed = ", ".join(header[:_SHOWN_HEADER]) + (
            ", ..." if len(header) > _SHOWN_HEADER else ""
        )
        if _all_numbers(header):
            hint = (
                "the file seems to have no header line: map 0-based column indices with "
                "--columns t=0,q_<joint>=1,..."
            )
        else:
            hint = "name them so, or map other names with --columns (e.g. t=time,q_joint1=pos1)"
        raise LogError(
            path, f"missing column(s) {', '.join(shown)}; the header has {listed}; {hint}"
        )
    found = tuple(d for d in _DERIVATIVES if all(file_name(c) in position for c in optional[d]))
    wanted = required + [c for d in found for c in optional[d]]
    for c in wanted:
        count = header.count(file_name(c))
        if count > 1:
            raise LogError(
                path,
                f"column '{file_name(c)}' appears {count} times in the header; rename the "
                "duplicates or map another column with --columns",
            )
    labels = [f"'{file_name(c)}'" for c in wanted]
    return [position[file_name(c)] for c in wanted], labels, found, True


def _resolve_indices(
    path: Path,
    table: _Table,
    mapping: dict[str, str],
    required: list[str],
    optional: dict[str, list[str]],
) -> tuple[list[int], list[str], tuple[str, ...], bool]:
    """Column indices of a headerless file, from a mapping of canonical names to indices."""
    missing = [c for c in required if c not in mapping]
    if missing:
        raise LogError(
            path,
            "a mapping to 0-based column indices (a file without header) must give every "
            f"required column; missing: {', '.join(missing)}",
        )
    found = tuple(d for d in _DERIVATIVES if all(c in mapping for c in optional[d]))
    wanted = required + [c for d in found for c in optional[d]]
    width = len(table.first)
    for c in wanted:
        i = int(mapping[c])
        if i >= width:
            raise LogError(
                path,
                f"--columns maps {c} to column {i} but line {table.linenos[0]} has {width} "
                f"columns (0-based indices 0..{width - 1})",
            )
    labels = [f"{int(mapping[c])} ({c})" for c in wanted]
    return [int(mapping[c]) for c in wanted], labels, found, False


def _all_numbers(fields: list[str]) -> bool:
    try:
        [float(f) for f in fields]
    except ValueError:
        return False
    return True


def _numbers(
    path: Path, table: _Table, index: list[int], labels: list[str], has_header: bool
) -> FloatArray:
    """(rows, len(index)) floats of the used columns, every cell checked."""
    width, first_line = len(table.first), table.linenos[0]
    table = table.body(has_header)
    if len(table.rows) < MIN_ROWS:
        raise LogError(
            path,
            f"the file has {len(table.rows)} data row(s); at least {MIN_ROWS} are needed",
        )
    for row, line in zip(table.rows, table.linenos, strict=True):
        if len(row) != width:
            raise LogError(
                path,
                f"line {line} has {len(row)} fields, line {first_line} has {width}; "
                "every row needs the same number of fields",
            )
    cells = [[row[i] for i in index] for row in table.rows]
    try:
        data = np.array(cells, dtype=float)
    except ValueError:
        data = None
    if data is None:
        for r, row in enumerate(cells):
            for c, cell in enumerate(row):
                try:
                    float(cell)
                except ValueError:
                    line = table.linenos[r]
                    what = f"'{cell}' is not a number" if cell else "the cell is empty"
                    hint = (
                        " (integer --columns read a file without header line)"
                        if not has_header and r == 0
                        else ""
                    )
                    raise LogError(
                        path,
                        f"line {line}, column {labels[c]}: {what}; every used cell must be a "
                        f"decimal number{hint}",
                    ) from None
        raise LogError(path, "a used cell is not a number")  # numpy stricter than float()
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        r, c = (int(v) for v in bad[0])
        kind = "NaN" if np.isnan(data[r, c]) else "inf"
        raise LogError(
            path,
            f"column {labels[c]} has {kind} at line {table.linenos[r]}; repair or remove the "
            "row, or cut it off with --start/--end",
        )
    return data


def _check_time(path: Path, t: FloatArray, linenos: list[int]) -> None:
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size == 0:
        return
    k = int(bad[0])
    before, after = linenos[k], linenos[k + 1]
    if steps[k] == 0:
        raise LogError(
            path,
            f"time stamp {t[k + 1]:g} s at line {after} repeats line {before}; time stamps must "
            "be strictly increasing: remove the duplicated row",
        )
    raise LogError(
        path,
        f"time goes back at line {after} ({t[k + 1]:g} s after {t[k]:g} s at line {before}); "
        "time stamps must be strictly increasing: sort the rows or cut with --start/--end",
    )


def _uniform(
    path: Path, t: FloatArray, blocks: dict[str, FloatArray]
) -> tuple[FloatArray, dict[str, FloatArray], bool]:
    """The signals on a uniform grid with the median spacing, and whether they were resampled.

    Positions and logged derivatives are smooth, so a cubic spline keeps them to O(dt^4);
    torques carry sensor noise that a spline would ring on, so they are interpolated linearly.
    """
    steps = np.diff(t)
    h = float(np.median(steps))
    if np.max(np.abs(steps - h)) > RESAMPLE_JITTER * h:
        # 1e-9 steps of slack so that a last stamp at the grid up to round-off is kept.
        count = math.floor((t[-1] - t[0]) / h + 1e-9) + 1
        if count < MIN_ROWS:
            raise LogError(
                path, f"only {count} samples remain after resampling; at least {MIN_ROWS} needed"
            )
        grid = t[0] + h * np.arange(count)
        out = {}
        for name, values in blocks.items():
            if name == "tau":
                out[name] = np.column_stack([np.interp(grid, t, col) for col in values.T])
            else:
                out[name] = CubicSpline(t, values, axis=0)(grid)
        return grid, out, True
    ideal = t[0] + h * np.arange(t.shape[0])
    if np.max(np.abs(t - ideal)) < SNAP_JITTER * h:
        t = ideal
    return t, {name: values.copy() for name, values in blocks.items()}, False
