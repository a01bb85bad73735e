"""Damaged rows of a log: which to skip, and when a file has too many to be read.

A row with another number of fields than the first line, a used cell that is not a number,
or a time stamp that does not increase is skipped with a warning while such rows are at most
:data:`MAX_DAMAGED` of the data rows; more, and the file is refused: it is not one logger's
output with a few glitches. Messages name the first :data:`LISTED_LINES` lines.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.errors import LogError

MAX_DAMAGED = 0.01
# Line numbers of skipped rows kept for the report.
LISTED_LINES = 20


@dataclass(frozen=True)
class Skipped:
    """Damaged rows left out of a log.

    Attributes:
        count: how many rows were skipped.
        lines: the 1-based file lines of the first :data:`LISTED_LINES` of them.
        first: what is wrong with the first one, e.g. 'line 9 has 4 fields, line 1 has 5'.
    """

    count: int = 0
    lines: tuple[int, ...] = ()
    first: str = ""

    def add(self, lines: list[tuple[int, str]], extra: int = 0) -> Skipped:
        """These and the (line, reason) pairs, in file order, and ``extra`` unlisted rows."""
        if not lines:
            return self
        merged = tuple(sorted({*self.lines, *(n for n, _ in lines)}))[:LISTED_LINES]
        first = self.first or min(lines)[1]
        if self.lines and min(lines)[0] < self.lines[0]:
            first = min(lines)[1]
        return Skipped(self.count + len(lines) + extra, merged, first)

    def listed(self) -> str:
        """'line 9' or 'lines 9, 14, ...' (the first ones)."""
        shown = ", ".join(str(n) for n in self.lines)
        more = ", ..." if self.count > len(self.lines) else ""
        return f"line{'s' if self.count > 1 else ''} {shown}{more}"

    def check(self, path: Path, total: int) -> None:
        """Refuse the file when more than :data:`MAX_DAMAGED` of its ``total`` rows are damaged.

        Raises:
            LogError: naming the first damaged lines.
        """
        if self.count > MAX_DAMAGED * total:
            raise LogError(
                path,
                f"{self.first}; {self.count} of {total} data rows are damaged ({self.listed()}), "
                f"more than the {100 * MAX_DAMAGED:g} % that is skipped with a warning: repair "
                "the file or the logger",
            )

    def warning(self, path: Path, total: int) -> str:
        """The one-line warning of skipped rows ('' when none)."""
        if not self.count:
            return ""
        return (
            f"{path}: skipped {self.count} damaged row(s) of {total} ({self.listed()}); the "
            f"first: {self.first}"
        )


def increasing_rows(
    path: Path, t: FloatArray, linenos: NDArray[np.int64], skipped: Skipped
) -> tuple[NDArray[np.bool_] | slice, Skipped]:
    """The rows whose stamps increase, a few glitched ones left out, and all skipped rows.

    A stamp above both neighbours while they increase (one that jumped ahead) is left out
    first; then every row whose stamp is not above all kept stamps before it.

    Raises:
        LogError: more than MAX_DAMAGED of the rows skipped in all (log_file's rows too).
    """
    steps = np.diff(t)
    if np.all(steps > 0):
        return slice(None), skipped
    keep = np.ones(t.shape[0], dtype=bool)
    ahead = np.zeros_like(keep)
    ahead[1:-1] = (steps[:-1] > 0) & (steps[1:] < 0) & (t[2:] > t[:-2])
    keep &= ~ahead
    kept = np.flatnonzero(keep)
    behind = np.zeros_like(keep)
    behind[kept[1:]] = t[kept[1:]] <= np.maximum.accumulate(t[kept])[:-1]
    keep &= ~behind
    bad: list[tuple[int, str]] = []
    for k in np.flatnonzero(~keep)[:LISTED_LINES]:
        bad.append((int(linenos[k]), _time_reason(t, linenos, int(k), keep, bool(ahead[k]))))
    total = t.shape[0] + skipped.count
    skipped = skipped.add(bad, extra=int((~keep).sum()) - len(bad))
    skipped.check(path, total)
    return keep, skipped


def _time_reason(
    t: FloatArray, linenos: NDArray[np.int64], k: int, keep: NDArray[np.bool_], ahead: bool
) -> str:
    """Why row k's stamp is left out: it jumped ahead, repeats, or goes back."""
    if ahead:
        return (
            f"time stamp {t[k]:g} s at line {linenos[k]} is ahead of the next one "
            f"({t[k + 1]:g} s at line {linenos[k + 1]})"
        )
    before = int(np.flatnonzero(keep[:k])[-1])
    if t[k] == t[before]:
        return f"time stamp {t[k]:g} s at line {linenos[k]} repeats line {linenos[before]}"
    return (
        f"time goes back at line {linenos[k]} ({t[k]:g} s after {t[before]:g} s at line "
        f"{linenos[before]})"
    )
