"""--config cell.yaml: a robot cell's settings, written once, under the command line's."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.errors import ConfigError, UnknownChoiceError
from excit_cli.files.cell_config import read_cell_config
from excit_cli.inputs import settle

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]
SMALL = ["--population", "2", "--iterations", "1", "--no-plots"]


def _cell(folder: Path, text: str) -> Path:
    path = folder / "cell.yaml"
    path.write_text("schema: excit.cell/1\n" + text)
    return path


def test_the_shipped_example_reads_with_paths_relative_to_its_folder():
    """configs/cell_example.yaml: every key, paths resolved against configs/, the values typed
    (columns a mapping, gains a tuple: never option text to parse again)."""
    path = ROOT / "configs" / "cell_example.yaml"
    cell = read_cell_config(path)
    assert cell == {
        "robot": "co605",
        "limits": path.parent / "co605_body.yaml",
        "drives": path.parent / "../robots/co605.drives.yaml",
        "payload_frame": "joint6",
        "columns": {"t": "t"},
        "units": "rad",
        "torque_scale": (1.0,) * 6,
    }
    assert all(p.is_file() for p in (cell["limits"], cell["drives"]))


def test_an_unknown_key_is_refused_naming_the_valid_ones(tmp_path):
    """A typo is one line with the closest key and every valid one."""
    path = _cell(tmp_path, "limit: x.yaml\n")
    with pytest.raises(UnknownChoiceError) as caught:
        read_cell_config(path)
    assert caught.value.message == (
        f"{path}: unknown key 'limit' (did you mean 'limits'?); valid: drives, hold, limits, "
        "log, payload_frame, robot, schema, urdf"
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("hold: [0]\n", "hold: expected joint: value pairs, got [0]"),
        ("robot: co605\nurdf: a.urdf\n", "give robot or urdf, not both"),
        ("log: {units: 3}\n", "log.units: expected a name, got 3"),
        (
            "log: {torque_scale: [1, x]}\n",
            "log.torque_scale[1]: expected a number, got 'x'",
        ),
        (
            "log: [1]\n",
            "log: expected a mapping of columns, units, torque_scale, calibration, windows",
        ),
        ("limits: 5\n", "limits: expected a file path, got 5"),
        (
            "log: {torque_scale: [1], calibration: c.yaml}\n",
            "log: give torque_scale or calibration, not both",
        ),
        (
            'log: {windows: {run.csv: "rows=2:x"}}\n',
            "log.windows.run.csv: 'rows=2:x' is not a window; write START:END in seconds (e.g. "
            "10:40 or 10s:40s) or rows=FIRST:STOP (0-based data rows)",
        ),
        (
            "log: {windows: [run.csv]}\n",
            'log.windows: expected log file: window pairs (e.g. {run.csv: "rows=0:2000", '
            'check.csv: "10:40"})',
        ),
    ],
)
def test_a_value_of_the_wrong_kind_is_one_line_naming_the_key(tmp_path, text, message):
    """Each key's kind is checked before anything runs."""
    path = _cell(tmp_path, text)
    with pytest.raises(ConfigError) as caught:
        read_cell_config(path)
    assert caught.value.message == f"{path}: {message}"


def test_a_header_name_holding_an_equals_sign_reaches_the_log_reader_as_it_is(tmp_path):
    """Typed end to end: a header 'time=s' (which --columns text cannot name) is read by its
    name, and the log's joint columns stay where they are (no remapping of q_joint1)."""
    from excit_cli.formats.log_columns import parse_columns, resolve_columns

    cell = read_cell_config(_cell(tmp_path, 'log: {columns: {t: "time=s"}}\n'))
    header = ["time=s", "q_joint1", "tau_joint1"]
    columns = parse_columns(cell["columns"])
    assert columns == {"t": "time=s"}
    indices = resolve_columns(tmp_path / "log.csv", header, 1, ("joint1",), columns)[0]
    assert indices == [0, 1, 2]


def test_a_calibration_file_is_the_cells_torque_scale(tmp_path):
    """log.calibration, relative to the cell file, is what --torque-scale reads."""
    path = _cell(tmp_path, "log: {calibration: cal/calibration.yaml}\n")
    assert read_cell_config(path) == {"torque_scale": tmp_path / "cal/calibration.yaml"}


def test_a_file_without_the_schema_is_not_a_cell_config(tmp_path):
    """The schema line is required: a limits file passed by mistake is refused."""
    path = tmp_path / "cell.yaml"
    path.write_text("schema: excit.limits/1\n")
    with pytest.raises(ConfigError, match=r"not a cell config \(expected schema: excit.cell/1\)"):
        read_cell_config(path)


def test_the_command_line_wins_over_the_cell_and_the_cell_over_the_record(tmp_path):
    """Order: given options, then --config, then the coefficients' run record."""
    path = _cell(tmp_path, "robot: scara4\nlimits: l.yaml\npayload_frame: tool\n")
    options = {"robot": "ur5", "urdf": None, "limits": None, "payload_frame": None, "hold": None}
    got = settle(options, {"robot"}, ("robot", "urdf", "limits", "payload_frame"), path)
    assert got.options == options | {"limits": tmp_path / "l.yaml", "payload_frame": "tool"}
    assert got.notes == f"from {path}: limits {tmp_path / 'l.yaml'}, payload frame tool"


def test_optimize_and_check_take_robot_limits_and_hold_from_the_cell(tmp_path):
    """A panda cell holding both fingers: optimize and check need no other option."""
    limits = (ROOT / "configs" / "panda_body.yaml").read_text()
    limits = "".join(line for line in limits.splitlines(True) if "finger" not in line)
    (tmp_path / "arm.yaml").write_text(limits)
    hold = "hold: {panda_finger_joint1: 0.02, panda_finger_joint2: 0.02}\n"
    cell = _cell(tmp_path, "robot: panda\nlimits: arm.yaml\n" + hold)
    out = tmp_path / "out"
    result = runner.invoke(app, ["optimize", *SMALL, "--config", str(cell), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert result.stderr.startswith(f"settings from {cell}: robot panda, limits ")
    result = runner.invoke(app, ["check", str(out / "coefficients.yaml"), "--config", str(cell)])
    assert result.exit_code == 0, result.output


def test_check_refuses_a_cell_with_an_unknown_key_before_reading_anything(tmp_path):
    """Exit 2, one line on stderr."""
    cell = _cell(tmp_path, "robots: co605\n")
    result = runner.invoke(app, ["check", str(tmp_path / "none.yaml"), "--config", str(cell)])
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        f"error: {cell}: unknown key 'robots' (did you mean 'robot'?); valid: drives, hold, "
        "limits, log, payload_frame, robot, schema, urdf"
    )


def test_limits_and_drives_may_name_shipped_files(tmp_path):
    """A name without a suffix or folder is kept as a name: the shipped file is found."""
    cell = read_cell_config(_cell(tmp_path, "limits: co605_body\ndrives: co605\n"))
    assert cell == {"limits": Path("co605_body"), "drives": Path("co605")}
