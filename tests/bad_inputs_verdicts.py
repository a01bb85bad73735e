"""Bad inputs of issue 26 (items 1, 2 and 8): trajectory tables whose columns disagree,
coefficients whose omega contradicts their period, unbounded work. Same tuple format as
tests/bad_inputs.py."""

from __future__ import annotations

import re
from collections.abc import Callable

BODY = "{root}/configs/co605_body.yaml"
CHECK_CSV = ["check", "{tmp}/t.csv", "--limits", BODY]
CHECK_C = ["check", "{tmp}/c.yaml", "--limits", BODY]
# co605 at rest inside its body limits: joint2 at -1.5 rad, joint3 at 1 rad [SI]
REST = {"q_joint2": -1.5, "q_joint3": 1.0}
NAMES = [f"joint{k}" for k in range(1, 7)]
HEADER = "t," + ",".join(f"{p}_{j}" for j in NAMES for p in ("q", "qd", "qdd"))


def table(*rows: dict[str, float]) -> str:
    """A trajectory CSV of co605 at REST, each row overriding some columns (t included)."""
    lines = [HEADER]
    for row in rows:
        values = {**REST, **row}
        lines.append(",".join(str(values.get(c, 0.0)) for c in HEADER.split(",")))
    return "\n".join(lines) + "\n"


def _omega(value: str) -> Callable[[str], str]:
    """The good coefficients file with its omega line replaced."""
    return lambda good: re.sub(r"(?m)^omega: .*$", f"omega: {value}", good)


VERDICTS_CASES = [
    (
        "check-csv-positions-jump",
        {"t.csv": table({"t": 0}, {"t": 0.008, "q_joint1": 0.5}, {"t": 0.016})},
        CHECK_CSV,
        "error: {tmp}/t.csv: q_joint1 and qd_joint1 disagree between t = 0 and 0.008 s: the "
        "positions move 0.5, the velocities integrate to 0 (tolerance 0.000106, SI); a player "
        "following one column would not follow the other: write positions that are the "
        "integral of the velocities",
    ),
    (
        "check-csv-velocities-without-motion",
        {"t.csv": table({"t": 0}, {"t": 0.01, "qd_joint4": 1.5}, {"t": 0.02, "qd_joint4": 1.5})},
        CHECK_CSV,
        "error: {tmp}/t.csv: q_joint4 and qd_joint4 disagree between t = 0.01 and 0.02 s: the "
        "positions move 0, the velocities integrate to 0.015 (tolerance 0.00375, SI); a player "
        "following one column would not follow the other: write positions that are the "
        "integral of the velocities",
    ),
    (
        "check-csv-time-repeats",
        {"t.csv": table({"t": 0}, {"t": 0.008}, {"t": 0.008})},
        CHECK_CSV,
        "error: {tmp}/t.csv: t must increase from row to row; line 4 does not",
    ),
    (
        "check-csv-time-backwards",
        {"t.csv": table({"t": 0.008}, {"t": 0})},
        CHECK_CSV,
        "error: {tmp}/t.csv: t must increase from row to row; line 3 does not",
    ),
    (
        "check-csv-no-time-column",
        {"t.csv": "\n".join([HEADER.replace("t,", "time,", 1), table({"t": 0}).split("\n")[1]])},
        CHECK_CSV,
        "error: {tmp}/t.csv: missing column(s) t; a trajectory CSV has q_<joint>, qd_<joint>, "
        "qdd_<joint> per joint",
    ),
    (
        "coefficients-omega-faster",
        {"c.yaml": _omega("1.3")},
        CHECK_C,
        "error: {tmp}/c.yaml: omega 1.3 rad/s disagrees with period 6 s (2 pi / period = "
        "1.047197551 rad/s): a player using omega would run 24.1 % faster; make them agree or "
        "leave omega out",
    ),
    (
        "coefficients-omega-slower-by-1e-8",
        {"c.yaml": _omega("1.04719754")},
        CHECK_C,
        "error: {tmp}/c.yaml: omega 1.04719754 rad/s disagrees with period 6 s (2 pi / period = "
        "1.047197551 rad/s): a player using omega would run 1.07e-06 % slower; make them agree "
        "or leave omega out",
    ),
    (
        "coefficients-omega-negative",
        {"c.yaml": _omega("-1.0471975511965976")},
        CHECK_C,
        "error: {tmp}/c.yaml: omega -1.047197551 rad/s disagrees with period 6 s (2 pi / period "
        "= 1.047197551 rad/s): a player using omega would run backwards or not at all; make "
        "them agree or leave omega out",
    ),
    (
        "coefficients-omega-text",
        {"c.yaml": _omega("fast")},
        [
            "export",
            "{tmp}/c.yaml",
            "--format",
            "ros2-yaml",
            "--out",
            "{out}/t.yaml",
            "--robot",
            "co605",
        ],
        "error: {tmp}/c.yaml: omega: expected a number [rad/s], got 'fast'",
    ),
    (
        "coefficients-omega-huge-integer",
        {"c.yaml": _omega("1" * 400)},
        ["simulate", "--coefficients", "{tmp}/c.yaml", "--out", "{out}/s.csv", "--robot", "co605"],
        "error: {tmp}/c.yaml: YAML refused at line 6, column 8: an integer of 400 digits is out "
        "of range (numbers excit reads are at most 1.798e+308 in size)",
    ),
    (
        "processes-5000",
        {},
        ["optimize", "--processes", "5000"],
        "error: --processes 5000 is above the limit of 64 processes",
    ),
    (
        "processes-just-above",
        {},
        ["optimize", "--processes", "65"],
        "error: --processes 65 is above the limit of 64 processes",
    ),
    (
        "benchmark-processes-5000",
        {},
        ["benchmark", "--quick", "--processes", "5000", "--out", "{out}/b"],
        "error: --processes 5000 is above the limit of 64 processes",
    ),
    (
        "evaluations-1e9",
        {},
        ["optimize", "--evaluations", "1000000000"],
        "error: --evaluations 1000000000 means 1000000000 evaluations of 4500 rows of H_b each "
        "(4500000000000 row evaluations); the limit is 2000000000, 444444 evaluations at these "
        "rows",
    ),
    (
        "evaluations-just-above",
        {},
        ["optimize", "--optimizer", "cma-es", "--evaluations", "444445"],
        "error: --evaluations 444445 means 444445 evaluations of 4500 rows of H_b each "
        "(2000002500 row evaluations); the limit is 2000000000, 444444 evaluations at these rows",
    ),
    (
        "iterations-huge",
        {},
        ["optimize", "--iterations", "100000000"],
        "error: --population 15 and --iterations 100000000 means 3000000015 evaluations of 4500 "
        "rows of H_b each (13500000067500 row evaluations); the limit is 2000000000, 444444 "
        "evaluations at these rows",
    ),
    (
        "evaluations-dense-grid",
        {},
        ["optimize", "--sample-period", "0.0008", "--evaluations", "50000"],
        "error: --evaluations 50000 means 50000 evaluations of 45000 rows of H_b each "
        "(2250000000 row evaluations); the limit is 2000000000, 44444 evaluations at these rows",
    ),
]
