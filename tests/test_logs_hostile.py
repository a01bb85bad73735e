"""Hostile logs (issue 11): read in bounded memory, block boundaries invisible, gaps, budgets,
magnitudes and solver failures refused in one line."""

from __future__ import annotations

import os
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from excit_cli.errors import ExcitError, LogError
from excit_cli.formats.log_file import BLOCK_BYTES
from excit_cli.formats.log_reader import read_log
from excit_cli.identification.lmi import consistent_least_squares

JOINTS = ("j1", "j2")
HEADER = "t,q_j1,q_j2,tau_j1,tau_j2"


def _rows(count: int, step: float = 1e-3) -> np.ndarray:
    """(count, 5) smooth two-joint samples at a uniform step, distinct in every column."""
    t = np.arange(count) * step
    return np.column_stack([t, np.sin(t), np.cos(2 * t), 3 + np.sin(3 * t), -2 + t])


def _text(rows: np.ndarray, header: str = HEADER, newline: str = "\n") -> str:
    body = newline.join(",".join(f"{v:.17g}" for v in row) for row in rows)
    return header + newline + body + newline


def _write(tmp_path: Path, text: str, name: str = "log.csv") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode())
    return path


def _refused(path: Path, **options: object) -> str:
    with pytest.raises(LogError) as error:
        read_log(path, JOINTS, **options)  # type: ignore[arg-type]
    message = str(error.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    return message[len(f"{path}: ") :]


@pytest.fixture(scope="module")
def long_rows() -> np.ndarray:
    """Enough rows for the text to span several reading blocks."""
    rows = _rows(12000)
    assert len(_text(rows)) > 3 * BLOCK_BYTES
    return rows


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_a_log_spanning_several_blocks_reads_exactly_as_written(tmp_path, long_rows, newline):
    """Every value round-trips whatever the line ends; block edges split nothing."""
    text = "\ufeff# exported\n" + _text(long_rows, newline=newline)
    log = read_log(_write(tmp_path, text), JOINTS)
    np.testing.assert_allclose(log.t, long_rows[:, 0], rtol=0, atol=1e-11)  # snapped to a grid
    np.testing.assert_array_equal(log.q, long_rows[:, 1:3])
    np.testing.assert_array_equal(log.tau, long_rows[:, 3:5])
    assert log.q.flags.c_contiguous and log.tau.flags.c_contiguous


def test_a_bad_cell_far_into_the_file_is_named_by_its_own_line(tmp_path, long_rows):
    """Line numbers count across blocks (header on line 1, row k on line k + 2)."""
    lines = _text(long_rows).splitlines()
    good = lines[9001]
    lines[9001] = good.replace(good.split(",")[2], "nan", 1)
    path = _write(tmp_path, "\n".join(lines) + "\n")
    assert _refused(path) == (
        "line 9002, column 'q_j2': the cell is NaN; every used cell must be a finite number: "
        "delete the row (its neighbours are interpolated over) or fix the logger"
    )
    lines[9001], lines[11000] = good, "0.5,1,2"
    path = _write(tmp_path, "\n".join(lines) + "\n")
    log = read_log(path, JOINTS)  # one damaged row of many: skipped, with its line number
    assert (log.skipped_count, log.skipped_lines) == (1, (11001,))
    assert log.warnings == (
        f"{path}: skipped 1 damaged row(s) of {len(long_rows)} (line 11001); the first: line "
        "11001 has 3 fields, line 1 has 5",
    )


def test_line_numbers_count_only_line_ends_not_form_feeds(tmp_path):
    """A form feed inside a row does not start a line: the bad row keeps the editor's number."""
    lines = _text(_rows(40)).splitlines()
    lines[2] += "\x0c"
    lines[5] = lines[5].replace(lines[5].split(",")[2], "nan", 1)
    path = _write(tmp_path, "\n".join(lines) + "\n")
    assert _refused(path) == (
        "line 6, column 'q_j2': the cell is NaN; every used cell must be a finite number: "
        "delete the row (its neighbours are interpolated over) or fix the logger"
    )


def test_a_tab_separated_log_may_end_its_rows_with_an_empty_unused_field(tmp_path):
    """t<TAB>q..<TAB>note with the note left empty reads like the same file without it."""
    rows = _rows(40)
    plain = _write(tmp_path, _text(rows, HEADER.replace(",", "\t")).replace(",", "\t"), "a.tsv")
    body = "\n".join("\t".join(f"{v:.17g}" for v in row) + "\t" for row in rows)
    noted = _write(tmp_path, HEADER.replace(",", "\t") + "\tnote\n" + body + "\n", "b.tsv")
    np.testing.assert_array_equal(read_log(noted, JOINTS).tau, read_log(plain, JOINTS).tau)


def test_a_quote_left_open_is_refused_even_on_the_last_line_of_a_block(tmp_path, long_rows):
    """A quoted field would swallow the next line: refused wherever the block ends."""
    lines = _text(long_rows).splitlines()
    lines[-1] = lines[-1] + ',"'
    lines[0] = HEADER + ",note"
    lines[1:-1] = [line + ",x" for line in lines[1:-1]]
    assert _refused(_write(tmp_path, "\n".join(lines) + "\n")) == (
        "a quoted field spans several lines; write one sample per line"
    )


def test_a_bad_byte_far_into_the_file_is_placed_by_its_file_position(tmp_path, long_rows):
    """The position in a decoding error counts from the start of the file, past any BOM."""
    data = b"\xef\xbb\xbf" + _text(long_rows).encode()
    where = len(data) - 10
    path = tmp_path / "log.csv"
    path.write_bytes(data[:where] + b"\xff" + data[where + 1 :])
    assert _refused(path) == (
        f"cannot read the file ('utf-8' codec can't decode byte 0xff in position {where - 3}: "
        "invalid start byte); give a readable UTF-8 CSV file"
    )


def test_reading_a_log_keeps_the_peak_memory_below_the_file_size(tmp_path):
    """A 4 MB log is read with a traced peak under 1.5x its size (the floats are 0.4x)."""
    names = tuple(f"j{k}" for k in range(6))
    rng = np.random.default_rng(0)
    count = 16000
    t = np.arange(count) * 1e-3
    values = np.column_stack([t, rng.standard_normal((count, 12))])
    header = ",".join(["t", *(f"q_{n}" for n in names), *(f"tau_{n}" for n in names)])
    path = _write(tmp_path, _text(values, header))
    size = path.stat().st_size
    assert size > 4e6
    tracemalloc.start()
    try:
        log = read_log(path, names)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    np.testing.assert_array_equal(log.tau, values[:, 7:])
    assert peak < 1.5 * size, f"peak {peak} bytes for a {size}-byte log"


def test_a_gap_in_the_stamps_is_reported_as_a_gap_and_cut_off_with_start_end(tmp_path):
    """A jump of 1e5 s is a gap (refused before resampling); the window before it reads."""
    rows = _rows(200)
    rows[150:, 0] += 1e5
    path = _write(tmp_path, _text(rows))
    assert _refused(path) == (
        "the time stamps jump by 100000 s after t = 0.149 s at line 151 (1e+08 times the median "
        "step 0.001 s); a log must be one continuous recording: cut it with --start/--end"
    )
    log = read_log(path, JOINTS, end=0.149)
    assert log.t.shape == (150,) and not log.resampled


def test_several_gaps_are_counted(tmp_path):
    """The first gap is placed; the others are counted."""
    rows = _rows(100)
    for k in (30, 60, 90):
        rows[k:, 0] += 0.5
    assert _refused(_write(tmp_path, _text(rows))) == (
        "the time stamps jump by 0.501 s after t = 0.029 s at line 31 (501 times the median "
        "step 0.001 s), and 2 more time(s) later; a log must be one continuous recording: cut "
        "it with --start/--end"
    )


def test_dropped_samples_below_a_gap_are_still_resampled(tmp_path):
    """Nine samples missing in a row (a step of 10 dt) are bridged, not a gap."""
    rows = np.delete(_rows(300), np.s_[100:109], axis=0)
    log = read_log(_write(tmp_path, _text(rows)), JOINTS)
    assert log.resampled and log.t.shape == (300,)


def test_resampling_beyond_its_budget_is_refused_with_the_sizes(tmp_path):
    """Steps of 1, 1 and 9 ms: no gap, but the grid would be 3.7x the rows."""
    rows = _rows(300)
    k = np.arange(300)
    rows[:, 0] = 1e-3 * (k + 8 * (k // 3))
    assert _refused(_write(tmp_path, _text(rows))) == (
        "resampling the irregular time stamps onto a uniform grid of the fitted step 0.001 s "
        "would make 1092 samples from 300 rows (the budget is 2 x the rows, 600); check the "
        "logger's clock, or cut a regular stretch with --start/--end"
    )


@pytest.mark.parametrize(
    ("column", "value", "options", "message"),
    [
        (
            3,
            2e6,
            {},
            "column 'tau_j1' reaches 2e+06 N m at line 12; torques must stay within 1e+06 N m "
            "(or N): check the column's unit and --torque-scale",
        ),
        (
            4,
            -2e5,
            {"torque_scale": [1.0, 10.0]},
            "column 'tau_j2' reaches -2e+06 N m (times --torque-scale) at line 12; torques must "
            "stay within 1e+06 N m (or N): check the column's unit and --torque-scale",
        ),
        (
            1,
            1e8,
            {"units": "deg"},
            "column 'q_j1' reaches 1.74533e+06 rad at line 12; positions must stay within "
            "1e+06 rad (or m): check the column's unit and --units",
        ),
    ],
)
def test_magnitudes_beyond_the_sanity_bounds_are_refused(tmp_path, column, value, options, message):
    """Torques above 1e6 N m after the drive gains, positions above 1e6 rad after --units."""
    rows = _rows(50)
    rows[10, column] = value
    assert _refused(_write(tmp_path, _text(rows)), **options) == message


def test_torques_at_the_bound_are_read(tmp_path):
    """The bound itself is accepted."""
    rows = _rows(50)
    rows[10, 3] = -1e6
    assert read_log(_write(tmp_path, _text(rows)), JOINTS).tau[10, 0] == -1e6


def test_a_panic_of_the_rust_solver_becomes_one_line_in_our_words():
    """Data scaled by 1e200 (on which Clarabel panicked) is refused in one line before it."""
    rng = np.random.default_rng(0)
    a, y = rng.standard_normal((40, 10)), rng.standard_normal(40)
    with pytest.raises(ExcitError) as error:
        consistent_least_squares(a, 1e200 * y, [0], [])
    assert str(error.value) == (
        "the torques ask for parameters of 3.9e+199 (SI), beyond any robot's (at most 1e+12); "
        "check the log's magnitudes (--units, --torque-scale)"
    )


def test_the_panic_text_of_the_solver_never_reaches_stderr():
    """The Rust panic hook writes to file descriptor 2; only our line is printed."""
    script = (
        "import numpy as np\n"
        "from excit_cli.identification.lmi import consistent_least_squares\n"
        "from excit_cli.errors import ExcitError\n"
        "rng = np.random.default_rng(0)\n"
        "a, y = rng.standard_normal((40, 10)), rng.standard_normal(40)\n"
        "print(consistent_least_squares(a, y, [0], []).status)\n"
        "try:\n"
        "    consistent_least_squares(a, 1e200 * y, [0], [])\n"
        "except ExcitError as exc:\n"
        "    sys.stderr.write(f'error: {exc}\\n')\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", "import sys\n" + script],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "optimal\n"
    assert proc.stderr.splitlines() == [
        "error: the torques ask for parameters of 3.9e+199 (SI), beyond any robot's (at most "
        "1e+12); check the log's magnitudes (--units, --torque-scale)"
    ]


def test_a_log_from_a_pipe_is_refused_before_it_is_opened(tmp_path):
    """A FIFO cannot be read twice (line count, then rows; the command hashes it too), and
    opening it waits for a writer: refused at once, no writer needed."""
    fifo = tmp_path / "log.fifo"
    os.mkfifo(fifo)
    assert _refused(fifo) == (
        "is a FIFO (named pipe), not a regular file; excit reads its inputs from regular files "
        "only (reading this could wait forever)"
    )
