"""Ambiguous values, names that would be read as several and sizes past a format's limit (issue
26, items 6, 10 and 14): same tuple format as tests/bad_inputs.py.

A cell config's or run record's value that would be pasted into option text with its separators
(``hold: {"joint1=82,joint2": 0}`` as two holds, a column ``"t,q_joint1=q_joint2"`` as a
remapping), a number written as text, a fixed joint with coefficients, a URDF joint name with a
separator or a line break, a topic no ROS 2 topic can have, a bag message past SQLite's blob.
"""

from __future__ import annotations

import re
from pathlib import Path

from excit_cli.dynamics.regressor import DriveModel, standard_names
from tests.bad_inputs import IDENTIFY_BASE

ROOT = Path(__file__).resolve().parents[1]
CO605_TEXT = (ROOT / "robots" / "co605.urdf").read_text()
BODY = "{root}/configs/co605_body.yaml"
CHECK_CELL = ["check", "{tmp}/c.yaml", "--config", "{tmp}/cell.yaml"]
SEPARATORS = "(',' and '=' separate the option's items)"
CONTROL = "(it holds a line break or another control character)"
EXPORT_BAG = ["export", "{tmp}/c.yaml", "--robot", "co605", "--format", "ros2-bag"]
TOPIC_RULES = (
    "is not a ROS 2 topic name (tokens of letters, digits and '_' separated by '/', none "
    "starting with a digit, no '/' at the end), e.g. /joint_states"
)


STANDARD = list(standard_names(6, DriveModel()))
# a body parameters file whose values are texts: np.asarray would have read them as numbers
TEXT_PARAMETERS = (
    f"schema: excit.parameters/1\nmodel: body\nstandard_order: {STANDARD}\n"
    f"standard: {['0.5'] * len(STANDARD)}\n"
)


def _cell(text: str) -> dict[str, str]:
    return {"cell.yaml": "schema: excit.cell/1\nrobot: co605\n" + text}


def _joint1(new: str):
    """The good coefficients file with joint1's first line ``a: [...]`` preceded by ``new``."""
    return lambda good: good.replace("  joint1:\n    a:", f"  joint1:\n{new}    a:", 1)


def _line(key: str, value: str):
    """The good coefficients file with joint1's (or the top level's) ``key`` set to ``value``."""
    return lambda good: re.sub(rf"(?m)^(\s*){key}: .*$", rf"\g<1>{key}: {value}", good, count=1)


IO_CASES = [
    (
        "cell-hold-key-with-separators",
        _cell('hold: {"joint1=82,joint2": 0}\n'),
        CHECK_CELL,
        f"error: {{tmp}}/cell.yaml: hold: 'joint1=82,joint2' is not a joint name {SEPARATORS}",
    ),
    (
        "cell-hold-value-as-text",
        _cell('hold: {joint6: "82"}\n'),
        CHECK_CELL,
        "error: {tmp}/cell.yaml: hold.joint6: expected a number, got '82'",
    ),
    (
        "cell-column-remapping-a-joint",
        _cell('log: {columns: {t: "t,q_joint1=q_joint2"}}\n'),
        [*IDENTIFY_BASE, "--config", "{tmp}/cell.yaml"],
        "error: {tmp}/cell.yaml: log.columns.t: 't,q_joint1=q_joint2' is not a header name (a "
        "CSV header is split at ',')",
    ),
    # typed end to end: a text that the option's parser would read as something else is refused
    (
        "cell-column-index-as-text",
        _cell('log: {columns: {t: "0"}}\n'),
        [*IDENTIFY_BASE, "--config", "{tmp}/cell.yaml"],
        "error: {tmp}/cell.yaml: log.columns.t: '0' is text of digits, which reads as a column "
        "index as well as a header name: write 0 (a number) for the index",
    ),
    (
        "cell-column-negative-index",
        _cell("log: {columns: {t: -1}}\n"),
        [*IDENTIFY_BASE, "--config", "{tmp}/cell.yaml"],
        "error: {tmp}/cell.yaml: log.columns.t: a column index counts from 0, got -1",
    ),
    (
        "cell-gains-as-one-text",
        _cell('log: {torque_scale: "1,1,1,1,1,1"}\n'),
        [*IDENTIFY_BASE, "--config", "{tmp}/cell.yaml"],
        "error: {tmp}/cell.yaml: log.torque_scale: expected a list of numbers, got '1,1,1,1,1,1'",
    ),
    (
        "cell-hold-as-option-text",
        _cell('hold: "joint6=0.5"\n'),
        CHECK_CELL,
        "error: {tmp}/cell.yaml: hold: expected joint: value pairs, got 'joint6=0.5'",
    ),
    (
        "cell-hold-value-a-boolean",
        _cell("hold: {joint6: true}\n"),
        CHECK_CELL,
        "error: {tmp}/cell.yaml: hold.joint6: expected a number, got True",
    ),
    (
        "cell-column-key-with-separators",
        _cell('log: {columns: {"t=time,q_joint1": pos1}}\n'),
        [*IDENTIFY_BASE, "--config", "{tmp}/cell.yaml"],
        "error: {tmp}/cell.yaml: log.columns: 't=time,q_joint1' is not a column name such as t "
        f"or q_joint1 {SEPARATORS}",
    ),
    (
        "cell-column-with-a-line-break",
        _cell('log: {columns: {t: "ti\\nme"}}\n'),
        [*IDENTIFY_BASE, "--config", "{tmp}/cell.yaml"],
        f"error: {{tmp}}/cell.yaml: log.columns.t: 'ti\\nme' is not a header name {CONTROL}",
    ),
    (
        "cell-gain-as-text",
        _cell('log: {torque_scale: [1, "2", 1, 1, 1, 1]}\n'),
        [*IDENTIFY_BASE, "--config", "{tmp}/cell.yaml"],
        "error: {tmp}/cell.yaml: log.torque_scale[1]: expected a number, got '2'",
    ),
    (
        "coefficients-fixed-and-a",
        {"c.yaml": _joint1("    fixed: 0.1\n")},
        ["check", "{tmp}/c.yaml", "--limits", BODY],
        "error: {tmp}/c.yaml: joints.joint1: a fixed joint takes no other keys (got a, b, q0, "
        "qd0, qdd0)",
    ),
    (
        "coefficients-unknown-joint-key",
        {"c.yaml": _joint1("    c: [1, 2, 3, 4]\n")},
        ["check", "{tmp}/c.yaml", "--limits", BODY],
        "error: {tmp}/c.yaml: joints.joint1: expected a, b (4 values each), q0, qd0, qdd0 or "
        "fixed (ValueError: unknown key 'c')",
    ),
    (
        "coefficients-q0-as-text",
        {"c.yaml": _line("q0", "'0.5'")},
        ["check", "{tmp}/c.yaml", "--limits", BODY],
        "error: {tmp}/c.yaml: joints.joint1: expected a, b (4 values each), q0, qd0, qdd0 or "
        "fixed (TypeError: q0 holds '0.5', not a number)",
    ),
    (
        "coefficients-a-item-as-text",
        {"c.yaml": _line("a", "[0.5, '0.1', 0.1, 0.1]")},
        ["check", "{tmp}/c.yaml", "--limits", BODY],
        "error: {tmp}/c.yaml: joints.joint1: expected a, b (4 values each), q0, qd0, qdd0 or "
        "fixed (TypeError: a holds '0.1', not a number)",
    ),
    (
        "coefficients-period-as-text",
        {"c.yaml": _line("period", "'6.0'")},
        ["check", "{tmp}/c.yaml", "--limits", BODY],
        "error: {tmp}/c.yaml: period: expected a number [s], got '6.0'",
    ),
    (
        "coefficients-omega-as-text",
        {"c.yaml": _line("omega", "'1.0471975511965976'")},
        ["check", "{tmp}/c.yaml", "--limits", BODY],
        "error: {tmp}/c.yaml: omega: expected a number [rad/s], got '1.0471975511965976'",
    ),
    (
        "run-record-hold-key-with-separators",
        {
            "c.yaml": lambda good: (
                good + "run: {urdf: {path: r.urdf, sha256: '0'}, hold: {'joint1=82,joint2': 0}}\n"
            )
        },
        ["check", "{tmp}/c.yaml"],
        f"error: {{tmp}}/c.yaml: run.hold: 'joint1=82,joint2' is not a joint name {SEPARATORS}",
    ),
    (
        "body-parameters-as-text",
        {"p.yaml": TEXT_PARAMETERS},
        [*IDENTIFY_BASE, "--model", "payload", "--body-parameters", "{tmp}/p.yaml"],
        f"error: {{tmp}}/p.yaml: standard: expected {len(STANDARD)} finite numbers, got ['0.5', "
        "'0.5', '0.5', '0.5', '0.5', '0.5', ...]",
    ),
    (
        "limits-another-kind-of-file-is-not-quoted",
        {"l.yaml": "root: 'x:0:0:root:/root:/bin/bash'\n"},
        ["check", "{tmp}/c.yaml", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: not a limits file (expected keys schema, units, joints)",
    ),
    (
        "urdf-joint-name-with-a-line-break",
        {"r.urdf": CO605_TEXT.replace('name="joint1"', 'name="joint&#10;1"', 1)},
        ["optimize", "--urdf", "{tmp}/r.urdf", "--limits", BODY],
        f"error: {{tmp}}/r.urdf: joint 'joint\\n1': a name excit cannot use {CONTROL}",
    ),
    (
        "urdf-joint-name-with-a-comma",
        {"r.urdf": CO605_TEXT.replace('name="joint1"', 'name="joint,1"', 1)},
        ["optimize", "--urdf", "{tmp}/r.urdf", "--limits", BODY],
        f"error: {{tmp}}/r.urdf: joint 'joint,1': a name excit cannot use {SEPARATORS}",
    ),
    (
        "identify-topic-empty",
        {},
        [*IDENTIFY_BASE, "--topic", ""],
        f"error: --topic '' {TOPIC_RULES}",
    ),
    (
        "identify-unknown-log-format",
        {},
        [*IDENTIFY_BASE, "--log-format", "matlab"],
        "error: unknown log format 'matlab'; valid: csv, flobaroid, ros2-bag, rtde",
    ),
    (
        "export-topic-with-a-space",
        {},
        [*EXPORT_BAG, "--topic", "/a b", "--out", "{out}/bag"],
        f"error: --topic '/a b' {TOPIC_RULES}",
    ),
    (
        "export-topic-trailing-slash",
        {},
        [*EXPORT_BAG, "--topic", "/arm/", "--out", "{out}/bag"],
        f"error: --topic '/arm/' {TOPIC_RULES}",
    ),
    (
        "export-bag-message-past-sqlite-blob",
        {},
        [*EXPORT_BAG, "--output-period", "0.001", "--cycles", "1084", "--out", "{out}/bag"],
        "error: --format ros2-bag: 6504001 points make a JointTrajectory message of about "
        "1.14 GB; the limit is 1 GB (SQLite's largest blob), 5681817 points of 6 joints: use a "
        "longer --output-period or fewer --cycles",
    ),
]
