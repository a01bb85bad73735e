"""A log CSV file read in bounded memory: blocks of lines parsed into preallocated float arrays.

The file is read twice: once to count its line ends (the capacity of the arrays, so they
are allocated once and never grown), then block by block (about :data:`BLOCK_BYTES` of text at
a time); read_log refuses a FIFO or a device before (:mod:`excit_cli.regular`). Each
block's used cells are parsed by numpy's C reader; a block it refuses is parsed again cell by
cell, which names the first bad cell. So the peak memory is the floats kept plus one block of text,
whatever the file's size.

Lines are split as ``str.splitlines`` does, stripped, and skipped when blank or starting with
``#``. The first remaining line is the header (or the first data row of a headerless file); its
fields decide the delimiter (the first of comma, semicolon, tab that it holds; else blanks) and
the number of fields every row must have.
"""

from __future__ import annotations

import codecs
import csv
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.domain.logs import MIN_ROWS
from excit_cli.errors import LogError
from excit_cli.formats.damaged_rows import Skipped

# Text parsed at a time [bytes]: large enough that the per-block cost vanishes, small enough
# to be negligible next to the floats of any log worth identifying.
BLOCK_BYTES = 1 << 18
# A longer line is not one sample of a log (and would have to be held whole to be split).
MAX_LINE_BYTES = 1 << 20
_DELIMITERS = ",;\t"
# Line ends as an editor counts them (str.splitlines also breaks at form feeds, U+2028, ...,
# which would shift every line number after them).
_LINE_END = re.compile(r"\r\n|\r|\n")


@dataclass(frozen=True)
class Layout:
    """Which columns to read, decided from the first line of the file.

    Attributes:
        groups: for each output array, the 0-based file columns it holds, in order.
        labels: a label per used column (groups flattened), for messages.
        has_header: whether the first line is a header (else it is the first data row).
    """

    groups: tuple[tuple[int, ...], ...]
    labels: tuple[str, ...]
    has_header: bool


@dataclass(frozen=True)
class Numbers:
    """The used cells of every data row.

    Attributes:
        arrays: one C-contiguous (rows, len(group)) array per group of the layout.
        linenos: (rows,) the 1-based file line of each row.
        skipped: the damaged rows left out (not in ``arrays``).
        rows: (rows,) the 0-based index of each row among the file's data rows (damaged
            ones counted; header, blank and comment lines not); None: ``linenos - 1``.
    """

    arrays: tuple[FloatArray, ...]
    linenos: NDArray[np.int64]
    skipped: Skipped = field(default_factory=Skipped)
    rows: NDArray[np.int64] | None = None

    def data_rows(self) -> NDArray[np.int64]:
        """(rows,) each row's 0-based data-row index (a bag's: its message's)."""
        return self.linenos - 1 if self.rows is None else self.rows


@dataclass(frozen=True)
class _Format:
    delimiter: str | None
    width: int
    first_line: int
    index: tuple[int, ...]
    labels: tuple[str, ...]
    has_header: bool


def _csv_rows(path: Path, lines: list[str], numbers: list[int], delimiter: str) -> list[list[str]]:
    """csv.reader's rows of the lines; its own errors (a field over its size limit) as ours."""
    reader = csv.reader(lines, delimiter=delimiter)
    try:
        return list(reader)
    except csv.Error as exc:
        line = numbers[min(max(reader.line_num - 1, 0), len(numbers) - 1)]
        raise LogError(
            path, f"line {line} cannot be split into fields ({exc}); write one sample per line"
        ) from exc


def read_numbers(path: Path, layout_of: Callable[[list[str], int], Layout]) -> Numbers:
    """Read the used columns of a log as floats, every cell checked.

    Args:
        path: the CSV file.
        layout_of: (fields of the first line, its 1-based line number) -> the columns to read;
            it raises LogError when the first line does not fit.

    Rows with another number of fields than the first line, or a used cell that is not a
    number, are skipped (``Numbers.skipped``) while they are at most 1 % of the rows
    (:mod:`excit_cli.formats.damaged_rows`).

    Raises:
        LogError: for a missing, unreadable or non-UTF-8 file, an empty one, more damaged rows
            than 1 % of them (or a damaged first line of a headerless file), a cell
            that is NaN or infinite, or fewer than MIN_ROWS data rows.
    """
    if not path.exists():
        raise LogError(path, "no such file; check the path")
    capacity = _count_lines(path) + 1  # a regular file: read_log refused any other
    blocks = _blocks(path)
    fmt: _Format | None = None
    out: list[FloatArray] = []
    linenos = np.empty(capacity, dtype=np.int64)
    data_rows = np.empty(capacity, dtype=np.int64)
    rows = seen = 0
    skipped = Skipped()
    for numbers, lines, quoted in blocks:
        if fmt is None:
            if not lines:
                continue
            fmt, out = _start(path, lines[0], numbers[0], layout_of, capacity)
            if fmt.has_header:
                numbers, lines = numbers[1:], lines[1:]
        if not lines:
            continue
        content = numbers  # every data row of the block, damaged or not
        block, numbers, bad = _parse_block(path, fmt, numbers, lines, quoted)
        skipped = skipped.add(bad)
        end = rows + block.shape[0]
        if end > linenos.shape[0]:
            out = [_grown(a, end) for a in out]
            linenos = _grown(linenos, end)
            data_rows = _grown(data_rows, end)
        column = 0
        for array in out:
            array[rows:end] = block[:, column : column + array.shape[1]]
            column += array.shape[1]
        linenos[rows:end] = numbers
        data_rows[rows:end] = seen + np.searchsorted(content, numbers)
        seen += len(content)
        rows = end
    if fmt is None:
        raise LogError(path, "the file is empty; give a CSV log with a header and data rows")
    skipped.check(path, rows + skipped.count)
    if rows < MIN_ROWS:
        raise LogError(path, f"the file has {rows} data row(s); at least {MIN_ROWS} are needed")
    return Numbers(tuple(a[:rows] for a in out), linenos[:rows], skipped, data_rows[:rows])


def _start(
    path: Path,
    first: str,
    number: int,
    layout_of: Callable[[list[str], int], Layout],
    capacity: int,
) -> tuple[_Format, list[FloatArray]]:
    """The format read off the first line, and the arrays to fill."""
    delimiter = next((d for d in _DELIMITERS if d in first), None)
    if delimiter is None:
        fields = first.split()
    else:
        fields = [f.strip() for row in _csv_rows(path, [first], [number], delimiter) for f in row]
    layout = layout_of(fields, number)
    index = tuple(i for group in layout.groups for i in group)
    fmt = _Format(delimiter, len(fields), number, index, layout.labels, layout.has_header)
    return fmt, [np.empty((capacity, len(group))) for group in layout.groups]


def _grown(array: NDArray[np.generic], rows: int) -> NDArray[Any]:
    """The array with room for at least ``rows`` rows (and half as many again)."""
    bigger = np.empty((rows + rows // 2, *array.shape[1:]), dtype=array.dtype)
    bigger[: array.shape[0]] = array
    return bigger


def _fail_read(path: Path, reason: str, exc: Exception) -> LogError:
    error = LogError(path, f"cannot read the file ({reason}); give a readable UTF-8 CSV file")
    error.__cause__ = exc
    return error


def _count_lines(path: Path) -> int:
    """Line ends (LF, CRLF or CR) in the file: an upper bound on its rows (a CRLF split by a
    block edge counts twice; a log appended to between the two reads makes the arrays grow)."""
    try:
        with path.open("rb") as f:
            blocks = iter(lambda: f.read(BLOCK_BYTES), b"")
            return sum(c.count(b"\n") + c.count(b"\r") - c.count(b"\r\n") for c in blocks)
    except OSError as exc:
        raise _fail_read(path, exc.strerror or str(exc), exc) from exc


def _decode(path: Path, data: bytes, offset: int) -> str:
    """UTF-8 text of a block; an error gives its position in the file (after any BOM)."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        start, end = offset + exc.start, offset + exc.end
        where = (
            f"byte 0x{data[exc.start]:02x} in position {start}"
            if end - start == 1
            else f"bytes in position {start}-{end - 1}"
        )
        reason = f"'utf-8' codec can't decode {where}: {exc.reason}"
        raise _fail_read(path, reason, exc) from exc


def _blocks(path: Path) -> Iterator[tuple[list[int], list[str], bool]]:
    """(line numbers, stripped content lines, whether a quote occurs) of each block of text."""
    try:
        with path.open("rb") as f:
            yield from _split_blocks(path, f)
    except OSError as exc:
        raise _fail_read(path, exc.strerror or str(exc), exc) from exc


def _split_blocks(path: Path, f: BinaryIO) -> Iterator[tuple[list[int], list[str], bool]]:
    read = f.read
    carry, offset, lineno, first = b"", 0, 0, True
    while True:
        chunk = read(BLOCK_BYTES)
        buffer = carry + chunk
        if first and buffer.startswith(codecs.BOM_UTF8):
            buffer = buffer[len(codecs.BOM_UTF8) :]
        first = False
        if not chunk and not buffer:
            return
        # A line ends at \n, or at a lone \r (a \r last in the buffer may precede a \n).
        end = max(buffer.rfind(b"\n"), buffer.rfind(b"\r", 0, len(buffer) - 1))
        cut = end + 1 if chunk else len(buffer)
        if cut == 0:
            if len(buffer) >= MAX_LINE_BYTES:
                raise LogError(
                    path,
                    f"line {lineno + 1} is {MAX_LINE_BYTES} bytes long or longer; a log holds one "
                    "sample per line: is this a CSV log?",
                )
            carry = buffer
            continue
        data, carry = buffer[:cut], buffer[cut:]
        text = _decode(path, data, offset)
        offset += len(data)
        numbers: list[int] = []
        lines: list[str] = []
        for line in _LINE_END.split(text)[: -1 if text.endswith(("\n", "\r")) else None]:
            lineno += 1
            stripped = line.strip()
            if stripped and stripped[0] != "#":
                numbers.append(lineno)
                lines.append(line.strip(" "))  # a tab may delimit an empty first or last field
        yield numbers, lines, '"' in text
        if not chunk:
            return


def _parse_block(
    path: Path, fmt: _Format, numbers: list[int], lines: list[str], quoted: bool
) -> tuple[FloatArray, list[int], list[tuple[int, str]]]:
    """(rows kept, len(fmt.index)) finite floats, their line numbers, and the damaged rows."""
    bad: list[tuple[int, str]] = []
    if fmt.delimiter is not None and not quoted:
        widths = [line.count(fmt.delimiter) + 1 for line in lines]
        if min(widths) != fmt.width or max(widths) != fmt.width:
            kept = [k for k, w in enumerate(widths) if w == fmt.width]
            bad = [
                (n, _wrong_width(fmt, n, w))
                for n, w in zip(numbers, widths, strict=True)
                if w != fmt.width
            ]
            numbers, lines = [numbers[k] for k in kept], [lines[k] for k in kept]
        if not lines:
            return np.empty((0, len(fmt.index))), numbers, bad
        try:
            data = np.loadtxt(
                lines,
                delimiter=fmt.delimiter,
                usecols=fmt.index,
                dtype=np.float64,
                comments=None,
                quotechar=None,
                ndmin=2,
            ).reshape(len(lines), len(fmt.index))
        except ValueError:
            rows = [line.split(fmt.delimiter) for line in lines]
            data, numbers, more = _parse_cells(path, fmt, numbers, rows)
            bad += more
    else:
        data, numbers, bad = _parse_cells(path, fmt, numbers, _split(path, fmt, numbers, lines))
    finite = np.isfinite(data)
    if not finite.all():
        r, c = (int(v) for v in np.argwhere(~finite)[0])
        kind = "NaN" if np.isnan(data[r, c]) else "inf"
        raise LogError(
            path,
            f"line {numbers[r]}, column {fmt.labels[c]}: the cell is {kind}; every used cell "
            "must be a finite number: delete the row (its neighbours are interpolated over) "
            "or fix the logger",
        )
    return data, numbers, bad


def _split(path: Path, fmt: _Format, numbers: list[int], lines: list[str]) -> list[list[str]]:
    if fmt.delimiter is None:
        return [line.split() for line in lines]
    # The empty sentinel line comes back as an empty row unless a quote left open swallowed it.
    rows = _csv_rows(path, [*lines, ""], [*numbers, numbers[-1]], fmt.delimiter)
    if len(rows) != len(lines) + 1 or rows[-1]:
        raise LogError(path, "a quoted field spans several lines; write one sample per line")
    return [[field.strip() for field in row] for row in rows[:-1]]


def _wrong_width(fmt: _Format, line: int, width: int) -> str:
    return f"line {line} has {width} fields, line {fmt.first_line} has {fmt.width}"


def _parse_cells(
    path: Path, fmt: _Format, numbers: list[int], rows: list[list[str]]
) -> tuple[FloatArray, list[int], list[tuple[int, str]]]:
    """The used cells of split rows that have them all as numbers; the others as damaged.

    Raises:
        LogError: the first line of a headerless file is damaged (the mapping is wrong).
    """
    bad: list[tuple[int, str]] = []
    kept: list[list[str]] = []
    lines: list[int] = []
    for row, line in zip(rows, numbers, strict=True):
        if len(row) != fmt.width:
            bad.append((line, _wrong_width(fmt, line, len(row))))
            continue
        cells = [row[i].strip() for i in fmt.index]
        reason = _bad_cell(fmt, line, cells)
        if reason is None:
            kept.append(cells)
            lines.append(line)
        else:
            bad.append((line, reason))
    if bad and bad[0][0] == fmt.first_line:
        hint = " (integer --columns read a file without header line)"
        raise LogError(path, f"{bad[0][1]}; every used cell must be a decimal number{hint}")
    values = [[float(cell) for cell in row] for row in kept]
    return np.array(values, dtype=np.float64).reshape(len(kept), len(fmt.index)), lines, bad


def _bad_cell(fmt: _Format, line: int, cells: list[str]) -> str | None:
    """What is wrong with the first used cell that is not a number (None: all are)."""
    for c, cell in enumerate(cells):
        try:
            float(cell)
        except ValueError:
            what = f"'{cell}' is not a number" if cell else "the cell is empty"
            return f"line {line}, column {fmt.labels[c]}: {what}"
    return None
