"""A window per log: ``LOG@START:END`` in seconds, ``LOG@rows=FIRST:STOP`` in data rows.

Real data sets are often split by their authors as row windows of longer files (fit on rows
0 to 2000, validate on the rest), and one call may read several parts of one file. So any log
of ``excit identify`` and ``excit calibrate`` (identification logs, ``--validate``,
``--unloaded-log``) may carry its own window after an ``@``:

- ``run.csv@10:40`` (or ``@10s:40s``): the samples with 10 <= t <= 40 [s], the log's clock;
- ``run.csv@rows=200:5000``: data rows 200 to 4999, 0-based (the first data row after the
  header is row 0; blank and ``#`` lines are not rows, damaged rows are), the stop excluded
  as in a Python slice, so ``@rows=0:2000`` and ``@rows=2000:`` split a file in two.

Either bound may be left out (``@:40``, ``@rows=2000:``). A path is read as written when that
file exists (a file name may hold an ``@``); else the text after its last ``@`` is the window.
A cell config gives windows too (``log: {windows: {run.csv: "rows=0:2000"}}``); a log's own
window wins over the cell's, which wins over ``--start``/``--end`` (``--unloaded-start``/
``--unloaded-end`` for unloaded logs).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from excit_cli.domain.logs import MIN_ROWS
from excit_cli.errors import LogError, SettingsError

SYNTAX = "START:END in seconds (e.g. 10:40 or 10s:40s) or rows=FIRST:STOP (0-based data rows)"
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_SECONDS = re.compile(rf"({_NUMBER})?s?:({_NUMBER})?s?")
_ROWS = re.compile(r"rows=(\d+)?:(\d+)?")


@dataclass(frozen=True)
class LogWindow:
    """Part of a log: start <= t <= end [s], or data rows first <= r < stop (``rows``).

    Attributes:
        start, end: the bounds [s], or the first and stop rows; None: open.
        rows: True for a row window.
    """

    start: float | None
    end: float | None
    rows: bool = False

    def row_bounds(self) -> tuple[int | None, int | None]:
        """(first, stop) of a row window."""
        first, stop = self.start, self.end
        return (None if first is None else int(first), None if stop is None else int(stop))


def parse_window(text: str, where: str) -> LogWindow:
    """The window of ``text`` (what follows the ``@``).

    Raises:
        SettingsError: the text is not a window, or its start is not before its end.
    """
    text = text.strip()
    rows, seconds = _ROWS.fullmatch(text), _SECONDS.fullmatch(text)
    if rows is None and seconds is None:
        raise SettingsError(f"{where}: '{text}' is not a window; write {SYNTAX}")
    match = rows or seconds
    assert match is not None
    lo, hi = (None if v is None else float(v) for v in match.groups())
    if any(v is not None and not math.isfinite(v) for v in (lo, hi)):
        raise SettingsError(f"{where}: the window '{text}' must be finite; write {SYNTAX}")
    if lo is not None and hi is not None and not lo < hi:
        raise SettingsError(
            f"{where}: the window '{text}' is empty (its start is not before its end)"
        )
    return LogWindow(lo, hi, rows is not None)


def split_log(path: Path) -> tuple[Path, LogWindow | None]:
    """(the file, its own window or None) of a log path as given (``run.csv@10:40``).

    Raises:
        SettingsError: the file before the ``@`` exists but the window does not parse.
    """
    text = str(path)
    if path.exists() or "@" not in text:
        return path, None
    file, _, window = text.rpartition("@")
    if not Path(file).exists() and not (_ROWS.fullmatch(window) or _SECONDS.fullmatch(window)):
        return path, None  # no such file, as written: the reader's message says so
    return Path(file), parse_window(window, f"{file}@{window}")


def log_file(path: Path) -> Path:
    """The file of a log path as given, without its window."""
    return split_log(path)[0]


def row_window(
    path: Path, data_rows: NDArray[np.int64], bounds: tuple[int | None, int | None]
) -> slice:
    """The rows (a slice of ``data_rows``, increasing) with first <= r < stop; MIN_ROWS or more.

    Raises:
        LogError: fewer than MIN_ROWS rows in the window.
    """
    first, stop = bounds
    lo = 0 if first is None else int(np.searchsorted(data_rows, first, side="left"))
    hi = data_rows.shape[0] if stop is None else int(np.searchsorted(data_rows, stop, side="left"))
    kept = max(hi - lo, 0)
    if kept < MIN_ROWS:
        shown = f"rows={'' if first is None else first}:{'' if stop is None else stop}"
        raise LogError(
            path,
            f"the window {shown} keeps {kept} of the {data_rows.shape[0]} rows (the log's data "
            f"rows are 0 to {int(data_rows[-1])}, 0-based); at least {MIN_ROWS} are needed: "
            "widen the window",
        )
    return slice(lo, hi)
