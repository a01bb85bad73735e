"""A robot cell's settings, written once: ``--config cell.yaml`` (``schema: excit.cell/1``).

A production line runs the same robot, limits, drives and logger for every trajectory; the
cell file holds them, and every command that takes a robot reads it (command-line options
override it). Paths in the file are relative to the file (``limits`` and ``drives`` may also name a
shipped file, ``co605_body``). See docs/manual.md ("Cell config") and
``configs/cell_example.yaml``::

    schema: excit.cell/1
    urdf: z1.urdf               # or robot: co605
    limits: z1_limits.yaml
    drives: z1.drives.yaml
    hold: {jointGripper: 0}     # limits file units
    payload_frame: gripperMover
    log: {columns: {t: time}, units: deg, torque_scale: [1, 1, 1, 1, 1, 1], calibration: c.yaml,
          windows: {run.csv: "rows=0:2000", check.csv: "10:40"}}  # per log file

``log.windows`` gives a log file (relative to the cell file) its window, as after the ``@`` of
``run.csv@rows=0:2000`` (:mod:`excit_cli.formats.log_window`); it is read by
:func:`cell_windows`, not turned into an option.

The values are passed on typed, never as option text to parse again: ``hold`` as a mapping
joint -> number, ``log.columns`` as a mapping name -> header name (or index), ``torque_scale``
as a tuple of numbers, ``calibration`` as a path; the commands take them as they take the
options' parsed values, with the same checks (bounds, joints, columns) after. Each value is
checked by type first: a number is a YAML number (not the text ``"82"``), a list is a YAML list
(not the text ``"1,1,1"``), a column index is a YAML integer (the text ``"3"`` would be read as
an index as well as a header name: refused), and a name holds no character a CSV header or a
message would split at (:func:`option_name`: joint names hold no ',' or '=', so neither does a
``hold`` key or a column's name; a header name may hold '=', not ',').
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from excit_cli.choices import CELL_LOG_OPTIONS
from excit_cli.errors import ConfigError, SettingsError, UnknownChoiceError
from excit_cli.formats.log_window import LogWindow, parse_window
from excit_cli.options import option_name, printable_name
from excit_cli.yamlio import is_number, quote, read_yaml

CELL_SCHEMA = "excit.cell/1"
TOP_KEYS = ("schema", "robot", "urdf", "limits", "drives", "hold", "payload_frame", "log")
LOG_KEYS = (*CELL_LOG_OPTIONS, "windows")
_PATHS = ("urdf", "limits", "drives", "calibration")
_NAMES = ("robot", "payload_frame", "units")


def read_cell_config(path: Path) -> dict[str, Any]:
    """The settings of a cell file, keyed by option name (``payload_frame``, ``torque_scale``).

    Paths come back relative to the current folder (resolved against the file's folder);
    ``hold`` as joint -> value, ``columns`` as name -> column (an index as its digits),
    ``torque_scale`` as a tuple of gains or (from ``calibration``) the calibration file's Path.

    Raises:
        ConfigError: not a cell file, a value of the wrong kind, robot and urdf both given.
        UnknownChoiceError: an unknown key (the message lists the valid ones).
    """
    data = read_yaml(path)
    if not isinstance(data, dict) or data.get("schema") != CELL_SCHEMA:
        raise ConfigError(path, f"not a cell config (expected schema: {CELL_SCHEMA})")
    _known(path, data, TOP_KEYS, "")
    log = data.get("log", {})
    if not isinstance(log, dict):
        raise ConfigError(path, "log: expected a mapping of " + ", ".join(LOG_KEYS))
    _known(path, log, LOG_KEYS, "log.")
    if "robot" in data and "urdf" in data:
        raise ConfigError(path, "give robot or urdf, not both")
    if "torque_scale" in log and "calibration" in log:
        raise ConfigError(path, "log: give torque_scale or calibration, not both")
    entries = {k: v for k, v in data.items() if k not in ("schema", "log")} | log
    windows = entries.pop("windows", None)
    if windows is not None:
        _windows(path, windows)  # checked with the rest; read by cell_windows
    values = {key: _value(path, key, value) for key, value in entries.items()}
    if "calibration" in values:  # --torque-scale takes a calibration.yaml of excit calibrate
        values["torque_scale"] = values.pop("calibration")
    return values


def _known(path: Path, data: dict[Any, Any], valid: tuple[str, ...], prefix: str) -> None:
    for key in data:
        if key not in valid:
            raise UnknownChoiceError(
                "key", f"{prefix}{key}", [prefix + v for v in valid], str(path)
            )


def _value(path: Path, key: str, value: Any) -> Any:
    where = key if key not in LOG_KEYS else f"log.{key}"
    if key in _PATHS:
        if not isinstance(value, str) or not value:
            raise ConfigError(path, f"{where}: expected a file path, got {quote(value)}")
        if key in ("limits", "drives") and "/" not in value and not Path(value).suffix:
            return Path(value)  # a shipped file's name: co605_body, co605
        return path.parent / value
    if key in _NAMES:
        if not isinstance(value, str) or not value:
            raise ConfigError(path, f"{where}: expected a name, got {quote(value)}")
        return value
    if key == "hold":
        if not isinstance(value, dict) or not value:
            raise ConfigError(path, f"hold: expected joint: value pairs, got {quote(value)}")
        for joint, held in value.items():
            _name(path, "hold", joint, "a joint name")
            if not is_number(held):
                raise ConfigError(path, f"hold.{joint}: expected a number, got {quote(held)}")
        return {joint: float(held) for joint, held in value.items()}
    if key == "torque_scale":
        if not isinstance(value, list) or not value:
            raise ConfigError(path, f"{where}: expected a list of numbers, got {quote(value)}")
        for k, gain in enumerate(value):
            if not is_number(gain):
                raise ConfigError(path, f"{where}[{k}]: expected a number, got {quote(gain)}")
        return tuple(float(gain) for gain in value)
    # columns: a mapping excit name -> header name or 0-based index
    if not isinstance(value, dict) or not value:
        raise ConfigError(path, f"{where}: expected name: column pairs, got {quote(value)}")
    for name, column in value.items():
        _name(path, where, name, "a column name such as t or q_joint1")
        _column(path, f"{where}.{name}", column)
    return {name: str(column) for name, column in value.items()}


def _column(path: Path, where: str, column: Any) -> None:
    """A header name, or a 0-based index as a YAML integer (its text would be either)."""
    if isinstance(column, int) and not isinstance(column, bool):
        if column < 0:
            raise ConfigError(path, f"{where}: a column index counts from 0, got {column}")
        return
    if not isinstance(column, str):
        raise ConfigError(path, f"{where}: expected a header name or index, got {quote(column)}")
    # typed, '=' is a header's like any letter; ',' is no CSV header's (its cells split there)
    problem = "a CSV header is split at ','" if "," in column else printable_name(column)
    if problem:
        raise ConfigError(path, f"{where}: {quote(column)} is not a header name ({problem})")
    if column.isdigit():
        raise ConfigError(
            path,
            f"{where}: {quote(column)} is text of digits, which reads as a column index as well "
            f"as a header name: write {column} (a number) for the index",
        )


def _name(path: Path, where: str, value: Any, what: str) -> None:
    problem = option_name(value)
    if problem:
        raise ConfigError(path, f"{where}: {quote(value)} is not {what} ({problem})")


def cell_windows(path: Path) -> dict[Path, LogWindow]:
    """The cell's log windows (``log.windows``), by resolved log file path.

    Raises:
        ConfigError: not a mapping of file paths to window texts, or a window that does not
            parse.
    """
    data = read_yaml(path)
    log = data.get("log", {}) if isinstance(data, dict) else {}
    windows = log.get("windows") if isinstance(log, dict) else None
    return {} if windows is None else _windows(path, windows)


def _windows(path: Path, value: Any) -> dict[Path, LogWindow]:
    example = 'e.g. {run.csv: "rows=0:2000", check.csv: "10:40"}'
    if not isinstance(value, dict) or not all(
        isinstance(k, str) and k and isinstance(v, str) for k, v in value.items()
    ):
        raise ConfigError(path, f"log.windows: expected log file: window pairs ({example})")
    out = {}
    for file, text in value.items():
        try:
            window = parse_window(text, f"log.windows.{file}")
        except SettingsError as exc:
            raise ConfigError(path, exc.message) from None
        out[(path.parent / file).resolve()] = window
    return out
