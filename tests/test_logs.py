"""Reading robot logs: columns, units, drive gains, time windows, jitter and every bad file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from excit_cli.domain.logs import JointLog
from excit_cli.errors import LogError, SettingsError, ShapeError
from excit_cli.formats.log_reader import parse_columns, read_log

JOINTS = ("j1", "j2")
HEADER = "t,q_j1,q_j2,tau_j1,tau_j2"


def _write(tmp_path: Path, text: str, name: str = "log.csv") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _table(header: str, columns: list[np.ndarray]) -> str:
    """CSV text with a header line (unless empty) and full-precision numbers."""
    rows = np.column_stack(columns)
    body = "\n".join(",".join(f"{v:.17g}" for v in row) for row in rows)
    return f"{header}\n{body}\n" if header else f"{body}\n"


def _good(rows: int = 20) -> str:
    """A valid two-joint log at 1 kHz with distinct values per column."""
    k = np.arange(rows, dtype=float)
    return _table(HEADER, [k * 1e-3, 0.1 * k, 0.2 * k, 1.0 + k, 2.0 + k])


def test_named_columns_are_read_in_any_order_and_extra_columns_are_ignored(tmp_path):
    """Columns are found by header name; order does not matter and extras are skipped."""
    k = np.arange(5, dtype=float)
    text = _table(
        "tau_j2,note,q_j2,t,q_j1,tau_j1", [2 + k, 7 * k, 0.2 * k, k * 1e-3, 0.1 * k, 1 + k]
    )
    log = read_log(_write(tmp_path, text), JOINTS)
    np.testing.assert_array_equal(log.t, k * 1e-3)
    np.testing.assert_array_equal(log.q, np.column_stack([0.1 * k, 0.2 * k]))
    np.testing.assert_array_equal(log.tau, np.column_stack([1 + k, 2 + k]))
    assert log.qd is None and log.qdd is None and not log.resampled
    assert log.joint_names == JOINTS and log.n_joints == 2
    assert log.dt == pytest.approx(1e-3, rel=1e-12)


def test_a_non_numeric_extra_column_does_not_matter(tmp_path):
    """Only the used cells are parsed, so a text column elsewhere is harmless."""
    text = "t,q_j1,tau_j1,comment\n0,1,2,ok\n0.001,1,2,start\n0.002,1,2,\n"
    log = read_log(_write(tmp_path, text), ["j1"])
    np.testing.assert_array_equal(log.q[:, 0], [1, 1, 1])


def test_logged_derivatives_are_used_only_when_present_for_every_joint(tmp_path):
    """qd is read when every joint has it; a qdd column for one joint only is ignored."""
    k = np.arange(4, dtype=float)
    header = f"{HEADER},qd_j1,qd_j2,qdd_j1"
    text = _table(header, [k * 1e-3, k, k, k, k, 10 + k, 20 + k, 30 + k])
    log = read_log(_write(tmp_path, text), JOINTS)
    assert log.qd is not None
    np.testing.assert_array_equal(log.qd, np.column_stack([10 + k, 20 + k]))
    assert log.qdd is None


def test_column_mapping_renames_header_columns(tmp_path):
    """--columns maps canonical names to the file's own header names; the rest keep theirs."""
    k = np.arange(4, dtype=float)
    text = _table("time,pos1,q_j2,cur1,tau_j2", [k * 1e-3, 0.1 * k, 0.2 * k, 1 + k, 2 + k])
    mapping = parse_columns("t=time,q_j1=pos1,tau_j1=cur1")
    log = read_log(_write(tmp_path, text), JOINTS, columns=mapping)
    np.testing.assert_array_equal(log.q, np.column_stack([0.1 * k, 0.2 * k]))
    np.testing.assert_array_equal(log.tau[:, 0], 1 + k)


def test_integer_column_mapping_reads_a_headerless_file(tmp_path):
    """With every mapped value an integer, the file has no header and columns are 0-based."""
    k = np.arange(6, dtype=float)
    text = _table("", [0.5 * k, 9 * k, k * 2e-3, 1 + k, 0.3 * k, 4 + k])
    mapping = {"t": "2", "q_j1": "4", "q_j2": "0", "tau_j1": "3", "tau_j2": "5", "qd_j1": "1"}
    log = read_log(_write(tmp_path, text), JOINTS, columns=mapping)
    np.testing.assert_array_equal(log.t, k * 2e-3)
    np.testing.assert_array_equal(log.q, np.column_stack([0.3 * k, 0.5 * k]))
    np.testing.assert_array_equal(log.tau, np.column_stack([1 + k, 4 + k]))
    assert log.qd is None  # qd_j2 is not mapped


def test_semicolons_blanks_blank_lines_and_comments_are_accepted(tmp_path):
    """Semicolon or blank separated fields work; blank lines and # comments are skipped."""
    semicolons = "# exported by the controller\nt;q_j1;tau_j1\n0;1;2\n\n0.001;1.5;2\n0.002;2;2\n"
    blanks = "t q_j1 tau_j1\n0   1 2\n0.001 1.5 2\n0.002\t2 2\n"
    for i, text in enumerate((semicolons, blanks)):
        log = read_log(_write(tmp_path, text, f"log{i}.csv"), ["j1"])
        np.testing.assert_array_equal(log.q[:, 0], [1, 1.5, 2])


def test_parse_columns_reads_the_command_line_syntax():
    """'a=b,c=d' becomes a dict; blanks around names are dropped."""
    assert parse_columns("t=time, q_joint1 = pos1,tau_joint1=cur1") == {
        "t": "time",
        "q_joint1": "pos1",
        "tau_joint1": "cur1",
    }
    assert parse_columns("t=0,q_j1=1") == {"t": "0", "q_j1": "1"}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "",
            "--columns: the mapping is empty; write NAME=COLUMN pairs separated by commas, "
            "e.g. t=time,q_joint1=pos1",
        ),
        ("t=time,,q_j1=p", "--columns: empty item in 't=time,,q_j1=p' (doubled or trailing comma)"),
        ("t=time,", "--columns: empty item in 't=time,' (doubled or trailing comma)"),
        (
            "t=time,q_j1",
            "--columns: 'q_j1' is not NAME=COLUMN; write NAME=COLUMN pairs separated by commas, "
            "e.g. t=time,q_joint1=pos1",
        ),
        (
            "t==time",
            "--columns: 't==time' is not NAME=COLUMN; write NAME=COLUMN pairs separated by "
            "commas, e.g. t=time,q_joint1=pos1",
        ),
        (
            "=time",
            "--columns: '=time' is not NAME=COLUMN; write NAME=COLUMN pairs separated by commas, "
            "e.g. t=time,q_joint1=pos1",
        ),
        ("t=a,t=b", "--columns: 't' is mapped twice"),
    ],
)
def test_parse_columns_rejects_malformed_text(text, message):
    """Each malformed mapping is refused with a message showing the syntax."""
    with pytest.raises(SettingsError) as error:
        parse_columns(text)
    assert str(error.value) == message


def test_degrees_convert_revolute_joints_and_leave_prismatic_in_metres(tmp_path):
    """--units deg turns revolute q, qd, qdd into rad; the prismatic joint stays in m."""
    k = np.arange(3, dtype=float)
    header = f"{HEADER},qd_j1,qd_j2,qdd_j1,qdd_j2"
    columns = [k * 1e-3, 90 + k, 0.25 + k, 5 + k, 6 + k, 180 + k, 0.5 + k, 360 + k, 0.75 + k]
    path = _write(tmp_path, _table(header, columns))
    log = read_log(path, JOINTS, prismatic=[False, True], units="deg")
    assert log.qd is not None and log.qdd is not None
    np.testing.assert_allclose(log.q[:, 0], np.deg2rad(90 + k), rtol=1e-15)
    np.testing.assert_allclose(log.qd[:, 0], np.deg2rad(180 + k), rtol=1e-15)
    np.testing.assert_allclose(log.qdd[:, 0], np.deg2rad(360 + k), rtol=1e-15)
    np.testing.assert_array_equal(log.q[:, 1], 0.25 + k)
    np.testing.assert_array_equal(log.qd[:, 1], 0.5 + k)
    np.testing.assert_array_equal(log.qdd[:, 1], 0.75 + k)
    np.testing.assert_array_equal(log.tau, np.column_stack([5 + k, 6 + k]))


def test_torque_scale_multiplies_each_joint_by_its_drive_gain(tmp_path):
    """tau = k * logged value, joint by joint (e.g. motor currents times torque constants)."""
    path = _write(tmp_path, _good())
    plain = read_log(path, JOINTS)
    scaled = read_log(path, JOINTS, torque_scale=[2.5, 0.125])
    np.testing.assert_array_equal(scaled.tau, plain.tau * [2.5, 0.125])
    np.testing.assert_array_equal(scaled.q, plain.q)


def test_start_and_end_cut_an_inclusive_window(tmp_path):
    """Samples with start <= t <= end are kept, both bounds included."""
    path = _write(tmp_path, _good(20))
    log = read_log(path, JOINTS, start=0.005, end=0.009)
    np.testing.assert_allclose(log.t, np.arange(5, 10) * 1e-3, rtol=0, atol=1e-18)
    np.testing.assert_allclose(log.q[:, 0], 0.1 * np.arange(5, 10), rtol=1e-15)
    assert read_log(path, JOINTS, start=0.0155).t.shape == (4,)
    assert read_log(path, JOINTS, end=0.0025).t.shape == (3,)


def _smooth(t: np.ndarray) -> np.ndarray:
    return np.sin(2 * np.pi * 0.5 * t) + 0.3 * np.cos(2 * np.pi * 1.3 * t + 0.2)


def test_jittered_time_stamps_are_resampled_and_a_smooth_signal_survives(tmp_path):
    """±20 % stamp jitter triggers resampling onto the line through the stamps (their nominal
    instants, the step to 1e-4 of it); q survives to 1e-6."""
    rng = np.random.default_rng(7)
    dt = 1e-3
    stamps = 0.25 + np.arange(2001) * dt + rng.uniform(-0.2, 0.2, 2001) * dt
    q = _smooth(stamps)
    text = _table("t,q_j1,tau_j1,qd_j1", [stamps, q, 3 * q, 2 * q])
    log = read_log(_write(tmp_path, text), ["j1"])
    assert log.resampled
    assert log.t.shape == stamps.shape
    np.testing.assert_allclose(log.t, 0.25 + dt * np.arange(2001), rtol=0, atol=0.01 * dt)
    assert log.dt == pytest.approx(dt, rel=1e-4)
    np.testing.assert_allclose(log.q[:, 0], _smooth(log.t), rtol=0, atol=1e-6)
    assert log.qd is not None
    np.testing.assert_allclose(log.qd[:, 0], 2 * _smooth(log.t), rtol=0, atol=2e-6)
    # Torques are interpolated linearly: error up to h^2 / 8 * max|tau''| ~ 1.5e-5 here.
    np.testing.assert_allclose(log.tau[:, 0], 3 * _smooth(log.t), rtol=0, atol=2e-5)


def test_written_out_round_off_is_snapped_to_an_exact_grid(tmp_path):
    """Stamps printed to 12 decimals (1/3 ms steps) become exactly t0 + k * dt, not resampled."""
    k = np.arange(50)
    stamps = [f"{1.0 + i / 3000:.12f}" for i in k]
    text = "t,q_j1,tau_j1\n" + "".join(f"{s},{i},{-i}\n" for s, i in zip(stamps, k, strict=True))
    log = read_log(_write(tmp_path, text), ["j1"])
    assert not log.resampled
    np.testing.assert_array_equal(log.t, log.t[0] + (log.t[1] - log.t[0]) * k)
    assert log.dt == pytest.approx(1 / 3000, rel=1e-8)
    np.testing.assert_array_equal(log.q[:, 0], k)


def test_jitter_below_one_percent_keeps_the_samples_as_logged(tmp_path):
    """±0.4 % jitter is neither resampled nor snapped: stamps and values are kept as is."""
    rng = np.random.default_rng(3)
    stamps = np.arange(100) * 1e-3 + rng.uniform(-0.004, 0.004, 100) * 1e-3
    text = _table("t,q_j1,tau_j1", [stamps, _smooth(stamps), stamps])
    log = read_log(_write(tmp_path, text), ["j1"])
    assert not log.resampled
    np.testing.assert_array_equal(log.t, stamps)
    np.testing.assert_array_equal(log.q[:, 0], _smooth(stamps))


def test_joint_log_rejects_arrays_of_the_wrong_shape():
    """JointLog checks that every signal has one row per sample and one column per joint."""
    t = np.arange(4) * 1e-3
    with pytest.raises(ShapeError) as error:
        JointLog(Path("x.csv"), JOINTS, t, np.zeros((4, 2)), np.zeros((3, 2)))
    assert str(error.value) == "JointLog.tau: expected shape (N, n_joints), got (3, 2)"


NUMBERS = "0,1,2,3,4\n0.001,1,2,3,4\n0.002,1,2,3,4\n"
HEADERLESS_MAP = {"t": "0", "q_j1": "1", "q_j2": "2", "tau_j1": "3", "tau_j2": "4"}


@pytest.mark.parametrize(
    ("text", "options", "message"),
    [
        ("", {}, "the file is empty; give a CSV log with a header and data rows"),
        (
            "# only a comment\n\n",
            {},
            "the file is empty; give a CSV log with a header and data rows",
        ),
        (
            "t,q_j1,tau_j1,tau_j2,extra\n0,1,2,3,4\n",
            {},
            "missing column(s) q_j2; the header has t, q_j1, tau_j1, tau_j2, extra; name them "
            "so, or map other names with --columns (e.g. t=time,q_joint1=pos1)",
        ),
        (
            HEADER + "\n0,1,2,3,4\n",
            {"columns": {"q_j2": "pos2", "tau_j2": "tau_j2"}},
            "missing column(s) 'pos2' (for q_j2); the header has t, q_j1, q_j2, tau_j1, tau_j2; "
            "name them so, or map other names with --columns (e.g. t=time,q_joint1=pos1)",
        ),
        (
            NUMBERS,
            {},
            "missing column(s) t, q_j1, q_j2, tau_j1, tau_j2; the header has 0, 1, 2, 3, 4; the "
            "file seems to have no header line: map 0-based column indices with --columns "
            "t=0,q_<joint>=1,...",
        ),
        (
            "t,q_j1,q_j1,q_j2,tau_j1,tau_j2\n0,1,1,2,3,4\n",
            {},
            "column 'q_j1' appears 2 times in the header; rename the duplicates or map another "
            "column with --columns",
        ),
        (
            HEADER + "\n0,1,2,3,4\n0.001,1,2,3,4\n",
            {},
            "the file has 2 data row(s); at least 3 are needed",
        ),
        (
            HEADER + "\n0,1,2,3,4\n0.001,1,2,3\n0.002,1,2,3,4\n",
            {},
            "line 3 has 4 fields, line 1 has 5; 1 of 3 data rows are damaged (line 3), "
            "more than the 1 % that is skipped with a warning: repair the file or the logger",
        ),
        (
            HEADER + "\n0,1,2,3,4\n0.001,1,2,3,4\n\n0.002,abc,2,3,4\n",
            {},
            "line 5, column 'q_j1': 'abc' is not a number; 1 of 3 data rows are damaged (line 5), "
            "more than the 1 % that is skipped with a warning: repair the file or the logger",
        ),
        (
            HEADER + "\n0,1,2,3,4\n0.001,1,2,3,\n0.002,1,2,3,4\n",
            {},
            "line 3, column 'tau_j2': the cell is empty; 1 of 3 data rows are damaged (line 3), "
            "more than the 1 % that is skipped with a warning: repair the file or the logger",
        ),
        (
            HEADER + "\n0,1,2,3,4\n0.001,1,2,nan,4\n0.002,1,inf,3,4\n",
            {},
            "line 3, column 'tau_j1': the cell is NaN; every used cell must be a finite number: "
            "delete the row (its neighbours are interpolated over) or fix the logger",
        ),
        (
            HEADER + "\n0,1,2,3,4\n0.001,1,2,3,4\n0.002,1,-inf,3,4\n",
            {},
            "line 4, column 'q_j2': the cell is inf; every used cell must be a finite number: "
            "delete the row (its neighbours are interpolated over) or fix the logger",
        ),
        (
            HEADER + "\n0,1,2,3,4\n0.001,1,2,3,4\n0.001,1,2,3,4\n",
            {},
            "time stamp 0.001 s at line 4 repeats line 3; 1 of 3 data rows are damaged (line 4), "
            "more than the 1 % that is skipped with a warning: repair the file or the logger",
        ),
        (
            HEADER + "\n0,1,2,3,4\n0.002,1,2,3,4\n0.001,1,2,3,4\n",
            {},
            "time stamp 0.002 s at line 3 is ahead of the next one (0.001 s at line 4); "
            "1 of 3 data rows are damaged (line 3), "
            "more than the 1 % that is skipped with a warning: repair the file or the logger",
        ),
        (
            _good(20),
            {"start": 0.0105, "end": 0.0115},
            "the window 0.0105 s to 0.0115 s keeps 1 of the 20 rows (the log spans 0 s to "
            "0.019 s); at least 3 are needed: widen --start/--end",
        ),
        (
            _good(20),
            {"start": 0.018},
            "the window 0.018 s to 0.019 s keeps 2 of the 20 rows (the log spans 0 s to 0.019 s);"
            " at least 3 are needed: widen --start/--end",
        ),
        (
            _good(),
            {"torque_scale": [2.0]},
            "--torque-scale has 1 value(s) but 2 joint(s) are read (j1, j2); give one drive "
            "gain per joint",
        ),
        (
            _good(),
            {"torque_scale": [1.0, -2.0]},
            "--torque-scale must be positive and finite, got -2; flip signs in the log or the "
            "robot model instead",
        ),
        (_good(), {"units": "grad"}, "unknown units 'grad'; use --units rad or --units deg"),
        (
            _good(),
            {"prismatic": [True]},
            "prismatic flags for 1 joint(s) but 2 joint(s) are read",
        ),
        (_good(), {"start": float("nan")}, "--start must be a finite time in seconds, got nan"),
        (
            _good(),
            {"columns": {"q_j3": "pos3"}},
            "--columns maps unknown name 'q_j3' (did you mean 'q_j2'?); valid names are t, "
            "q_<joint>, tau_<joint>, qd_<joint>, qdd_<joint> for joints j1, j2",
        ),
        (
            _good(),
            {"columns": {"t": "0", "q_j1": "pos"}},
            "--columns mixes header names and 0-based column indices; use names for a file with "
            "a header line, indices for a file without one",
        ),
        (
            NUMBERS,
            {"columns": {"t": "0", "q_j1": "1", "tau_j1": "3"}},
            "a mapping to 0-based column indices (a file without header) must give every "
            "required column; missing: q_j2, tau_j2",
        ),
        (
            NUMBERS,
            {"columns": {**HEADERLESS_MAP, "tau_j2": "9"}},
            "--columns maps tau_j2 to column 9 but line 1 has 5 columns (0-based indices 0..4)",
        ),
        (
            HEADER + "\n" + NUMBERS,
            {"columns": HEADERLESS_MAP},
            "line 1, column 0 (t): 't' is not a number; every used cell must be a decimal "
            "number (integer --columns read a file without header line)",
        ),
    ],
)
def test_bad_logs_are_refused_with_a_one_line_message_naming_the_file(
    tmp_path, text: str, options: dict[str, Any], message: str
):
    """Every unusable file or setting raises LogError('<path>: <what is wrong; the fix>')."""
    path = _write(tmp_path, text)
    with pytest.raises(LogError) as error:
        read_log(path, JOINTS, **options)
    assert str(error.value) == f"{path}: {message}"
    assert "\n" not in str(error.value) and error.value.exit_code == 2


def test_missing_unreadable_and_non_utf8_files_are_refused(tmp_path):
    """A missing path, a directory and a binary file each get their own message."""
    missing = tmp_path / "nope.csv"
    binary = tmp_path / "log.bin"
    binary.write_bytes(b"\xff\xfe\x00t,q")
    cases = [
        (missing, f"{missing}: no such file; check the path"),
        (
            tmp_path,
            f"{tmp_path}: cannot read the file (Is a directory); give a readable UTF-8 CSV file",
        ),
        (
            binary,
            f"{binary}: cannot read the file ('utf-8' codec can't decode byte 0xff in position "
            "0: invalid start byte); give a readable UTF-8 CSV file",
        ),
    ]
    for path, message in cases:
        with pytest.raises(LogError) as error:
            read_log(path, JOINTS)
        assert str(error.value) == message


def test_joint_names_must_be_given_once_each(tmp_path):
    """An empty or repeated joint list is refused before the file is read."""
    path = tmp_path / "log.csv"
    for names, message in (
        ((), "no joints to read; give at least one joint name"),
        (("j1", "j2", "j1"), "joint name(s) given twice: j1"),
    ):
        with pytest.raises(LogError) as error:
            read_log(path, names)
        assert str(error.value) == f"{path}: {message}"
