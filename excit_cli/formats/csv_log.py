"""excit's log CSV: columns found by name in the header (or by index), read in bounded memory.

The format is documented in :mod:`excit_cli.formats.log_reader` (docs/files.md "Log
files"): ``t``, ``q_<joint>``, ``tau_<joint>`` and, when present for every joint,
``qd_<joint>`` and ``qdd_<joint>``; ``--columns`` maps these names to others. The file is
parsed by :mod:`excit_cli.formats.log_file`, its columns resolved by
:mod:`excit_cli.formats.log_columns`. Any file may be one, so :meth:`CsvLog.sniff` is
low for every path: a format that recognises the file wins, and a file no reader recognises is
read as CSV, whose reader then says what is wrong with it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from excit_cli.formats.log_columns import resolve_columns
from excit_cli.formats.log_file import Layout, read_numbers
from excit_cli.formats.log_samples import LogQuery, LogSamples

# Below any reader that recognises its format (1.0), above none (0.0).
ANY_FILE = 0.1


def read_csv(path: Path, query: LogQuery, columns: Mapping[str, str] | None) -> LogSamples:
    """The samples of a log CSV read with the ``columns`` mapping (None: the canonical names).

    Joints of ``query.held`` whose columns the file lacks are left out (``LogSamples.absent``).
    """
    names = query.joint_names
    found: list[tuple[str, ...]] = []  # [the optional groups, the absent joints]
    labels: list[str] = []

    def layout_of(header: list[str], first_line: int) -> Layout:
        index, shown, optional, has_header, missing = resolve_columns(
            path, header, first_line, names, columns, query.held
        )
        n = len(names) - len(missing)
        found.extend((optional, missing))
        labels.extend(shown)
        groups = [index[:1]] + [
            index[1 + k * n : 1 + (k + 1) * n] for k in range(2 + len(optional))
        ]
        return Layout(tuple(tuple(g) for g in groups), tuple(shown), has_header)

    numbers = read_numbers(path, layout_of)
    optional, absent = found
    arrays = dict(zip(("t", "q", "tau", *optional), numbers.arrays, strict=True))
    return LogSamples(
        tuple(name for name in names if name not in absent),
        arrays["t"][:, 0],
        arrays["q"],
        arrays["tau"],
        arrays.get("qd"),
        arrays.get("qdd"),
        tuple(labels),
        numbers.linenos,
        numbers.rows,
        numbers.skipped,
        absent,
    )


class CsvLog:
    """The reader of excit's log CSV (:mod:`excit_cli.formats.csv_log`)."""

    name = "csv"
    description = "excit's log CSV (t, q_<joint>, tau_<joint>, ...; --columns maps others)"

    def sniff(self, path: Path) -> float:
        """:data:`ANY_FILE`: any file may be a CSV log."""
        return ANY_FILE

    def read(self, path: Path, query: LogQuery) -> LogSamples:
        """The samples of the CSV, its columns mapped by ``query.columns``."""
        return read_csv(path, query, query.columns)


READER = CsvLog()
