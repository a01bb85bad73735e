"""Bad inputs for the three commands: (id, files to create, argv, expected stderr line).

Paths in argv and file contents may use {tmp} (a scratch folder), {root} (the repository) and
{out} (the output directory the test watches).
"""

from __future__ import annotations

from pathlib import Path

CO605 = "{root}/robots/co605.urdf"
BODY = "{root}/configs/co605_body.yaml"
TABLE_I = """units: deg
joints:
  joint1: {position: [-160, 160], velocity: 110, acceleration: 380}
  joint2: {position: [-160, -30], velocity: 110, acceleration: 380}
  joint3: {position: [-20, 220], velocity: 230, acceleration: 780}
  joint4: {position: [-170, 170], velocity: 230, acceleration: 780}
  joint5: {position: [-115, 115], velocity: 230, acceleration: 780}
"""
JOINT6 = "  joint6: {position: [-170, 170], velocity: 230, acceleration: 780}\n"
PANDA = (Path(__file__).resolve().parents[1] / "configs" / "panda_body.yaml").read_text()


def _limits(extra: str = JOINT6, head: str = TABLE_I) -> str:
    return head + extra


OPTIMIZE = [
    (
        "urdf-without-limits",
        {},
        ["optimize", "--urdf", CO605],
        "error: --urdf needs --limits: a URDF has no acceleration limits, so excit cannot choose "
        "safe bounds for you (see configs/ for examples)",
    ),
    (
        "unknown-robot",
        {},
        ["optimize", "--robot", "co6o5"],
        "error: unknown robot 'co6o5' (did you mean 'co605'?); valid: co605, panda, scara4, ur5",
    ),
    (
        "unknown-criterion",
        {},
        ["optimize", "--criterion", "foo"],
        "error: unknown criterion 'foo'; valid: cond, hadamard, logdet",
    ),
    (
        "population-1",
        {},
        ["optimize", "--population", "1"],
        "error: the population must be at least 2, got 1",
    ),
    (
        "iterations-negative",
        {},
        ["optimize", "--iterations", "-1"],
        "error: the iterations must be 0 or more, got -1",
    ),
    (
        "unknown-optimizer",
        {},
        ["optimize", "--optimizer", "cmaes"],
        "error: unknown optimizer 'cmaes' (did you mean 'cma-es'?); valid: cma-es, random, tlbo",
    ),
    (
        "random-iterations",
        {},
        ["optimize", "--optimizer", "random", "--iterations", "3"],
        "error: --iterations is TLBO's; give random search its budget with --evaluations",
    ),
    (
        "evaluations-below-population",
        {},
        ["optimize", "--evaluations", "10"],
        "error: --evaluations 10 must be at least the TLBO population 15 (the first class)",
    ),
    (
        "cma-es-population-1",
        {},
        ["optimize", "--optimizer", "cma-es", "--population", "1"],
        "error: the CMA-ES population must be at least 2, got 1",
    ),
    (
        "harmonics-0",
        {},
        ["optimize", "--harmonics", "0"],
        "error: the number of harmonics must be at least 2 (the offsets cancel a first harmonic "
        "alone), got 0",
    ),
    (
        "period-0",
        {},
        ["optimize", "--period", "0"],
        "error: the period must be a positive number of seconds, got 0.0",
    ),
    (
        "sample-period-not-dividing",
        {},
        ["optimize", "--sample-period", "0.007"],
        "error: the sample period 0.007 s does not divide the period 6 s (857.143 steps); choose a "
        "sample period that fits a whole number of times",
    ),
    (
        "margin-1.5",
        {},
        ["optimize", "--margin", "1.5"],
        "error: the safety margin must be a fraction in [0, 1), got 1.5",
    ),
    (
        "model-unknown",
        {},
        ["optimize", "--model", "arm"],
        "error: unknown model 'arm'; valid: body, payload",
    ),
    ("cycles-0", {}, ["optimize", "--cycles", "0"], "error: --cycles must be at least 1, got 0"),
    (
        "output-period-not-dividing",
        {},
        ["optimize", "--output-period", "0.007"],
        "error: the output period 0.007 s does not divide the period 6 s (857.143 steps); "
        "choose an output period that fits a whole number of times",
    ),
    (
        "time-budget-0",
        {},
        ["optimize", "--time-budget", "0"],
        "error: the time budget must be a positive number of seconds, got 0.0",
    ),
    (
        "processes-0",
        {},
        ["optimize", "--processes", "0"],
        "error: --processes must be at least 1, got 0",
    ),
    (
        "payload-frame-unknown",
        {},
        ["optimize", "--model", "payload", "--payload-frame", "tool"],
        "error: unknown payload frame 'tool'; valid: base_link, flange, flange_joint, joint1, "
        "joint2, joint3, joint4, joint5, joint6, link1, link2, link3, link4, link5, link6",
    ),
    (
        "from-pose-count",
        {},
        ["optimize", "--from-pose", "1,2,3"],
        "error: --from-pose: expected 6 numbers (joint1, joint2, joint3, joint4, joint5, joint6), "
        "got 3",
    ),
    (
        "from-pose-outside",
        {},
        ["optimize", "--from-pose", "0,-10,0,0,0,0"],
        "error: --from-pose: joint2 = -10 deg is outside its position interval [-160, -30] deg",
    ),
    (
        "dry-run-scale-below-1",
        {},
        ["optimize", "--dry-run-scale", "0.5"],
        "error: --dry-run-scale must be at least 1 (slower), got 0.5",
    ),
    (
        "hold-malformed",
        {},
        ["optimize", "--hold", "joint6"],
        "error: --hold: expected joint=value pairs separated by commas, got 'joint6'",
    ),
    (
        "hold-doubled-comma",
        {},
        ["optimize", "--hold", "joint6=0,,joint5=1"],
        "error: --hold: item 2 is empty (a doubled or trailing comma?)",
    ),
    (
        "limits-missing-file",
        {},
        ["optimize", "--limits", "{tmp}/nope.yaml"],
        "error: {tmp}/nope.yaml: no such file",
    ),
    (
        "limits-malformed-yaml",
        {"l.yaml": "units: deg\njoints: {joint1: [1, 2\n"},
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: malformed YAML at line 3, column 1: expected ',' or ']', but got "
        "'<stream end>'",
    ),
    (
        "limits-unknown-top-key",
        {"l.yaml": "unit: deg\n" + _limits()[len("units: deg\n") :]},
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: unknown top-level key 'unit' (did you mean 'units'?)",
    ),
    (
        "limits-unknown-joint",
        {"l.yaml": _limits(JOINT6 + "  joint7: {fixed: 0}\n")},
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: joint 'joint7' is not in the URDF (did you mean 'joint6'?); its "
        "joints are: joint1, joint2, joint3, joint4, joint5, joint6"
        " (robot: co605 (the default); give --robot or --urdf)",
    ),
    (
        "limits-missing-joint",
        {"l.yaml": _limits("")},
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: no bounds for joint(s) joint6; give each a position/velocity/"
        "acceleration entry or hold it still with {fixed: value} (or --hold joint=value)"
        " (robot: co605 (the default); give --robot or --urdf)",
    ),
    (
        "limits-duplicate-joint",
        {"l.yaml": _limits(JOINT6 + JOINT6)},
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: malformed YAML at line 9, column 3: duplicate key 'joint6'",
    ),
    (
        "limits-units",
        {"l.yaml": _limits().replace("units: deg", "units: degree")},
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: units: 'degree' is not one of deg, rad",
    ),
    (
        "limits-non-numeric",
        {
            "l.yaml": _limits(
                "  joint6: {position: [-170, 170], velocity: fast, acceleration: 780}\n"
            )
        },
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: joints.joint6.velocity: expected a number, got 'fast'",
    ),
    (
        "limits-min-above-max",
        {
            "l.yaml": _limits(
                "  joint6: {position: [170, -170], velocity: 230, acceleration: 780}\n"
            )
        },
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: joints.joint6.position: min 170 must be below max -170",
    ),
    (
        "limits-negative-acceleration",
        {"l.yaml": _limits("  joint6: {position: [-170, 170], velocity: 230, acceleration: -1}\n")},
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: joints.joint6.acceleration: the bound must be positive, got -1",
    ),
    (
        "limits-fixed-outside-urdf",
        {"l.yaml": _limits("  joint6: {fixed: 200}\n")},
        ["optimize", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: joints.joint6.fixed: 200 deg is outside the URDF limits [-175, 175] "
        "deg (robot: co605 (the default); give --robot or --urdf)",
    ),
    (
        "max-cond-inf",
        {},
        ["optimize", "--max-cond", "inf"],
        "error: --max-cond must be a finite number >= 1, got inf",
    ),
    (
        "output-period-0",
        {},
        ["optimize", "--output-period", "0"],
        "error: the output period must be a positive number of seconds, got 0.0",
    ),
    (
        "mimic-master-moves",
        {
            "l.yaml": PANDA.replace(
                "panda_finger_joint1: {fixed: 0.02}",
                "panda_finger_joint1: {position: [0, 0.04], velocity: 0.1, acceleration: 0.5}",
            )
        },
        ["optimize", "--robot", "panda", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: joints.panda_finger_joint1: 'panda_finger_joint2' mimics it in "
        "the URDF, so it cannot move while its mimic is held; hold both with {fixed: value}",
    ),
    (
        "mimic-values-disagree",
        {
            "l.yaml": PANDA.replace(
                "panda_finger_joint2: {fixed: 0.02}", "panda_finger_joint2: {fixed: 0.03}"
            )
        },
        ["optimize", "--robot", "panda", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: joints.panda_finger_joint2.fixed: the URDF makes it mimic "
        "panda_finger_joint1 (1 x panda_finger_joint1 + 0), so it must be held at 0.02 m",
    ),
    (
        "urdf-missing",
        {},
        ["optimize", "--urdf", "{tmp}/robot.urdf", "--limits", BODY],
        "error: {tmp}/robot.urdf: no such URDF file",
    ),
    (
        "urdf-malformed",
        {"r.urdf": "<robot name='x'><link name='a'></robot>"},
        ["optimize", "--urdf", "{tmp}/r.urdf", "--limits", BODY],
        "error: {tmp}/r.urdf: pinocchio cannot build a model (The file {tmp}/r.urdf does not "
        "contain a valid URDF model.) (urdfdom: Error=XML_ERROR_MISMATCHED_ELEMENT ErrorID=14 "
        "(0xe) Line number=1: XMLElement name=link)",
    ),
    (
        "urdf-floating",
        {
            "r.urdf": "<robot name='x'><link name='a'/><link name='b'><inertial>"
            "<mass value='1'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' "
            "iyz='0' izz='1'/></inertial></link><joint name='j' "
            "type='floating'><parent link='a'/><child link='b'/></joint>"
            "</robot>"
        },
        ["optimize", "--urdf", "{tmp}/r.urdf", "--limits", BODY],
        "error: {tmp}/r.urdf: joint 'j' is floating; excit supports fixed-base robots with "
        "revolute, continuous and prismatic joints",
    ),
    (
        "output-dir-unwritable",
        {"file.txt": "x"},
        ["optimize", "--out", "{tmp}/file.txt/out"],
        "error: {tmp}/file.txt/out: cannot write the output directory (Not a directory)",
    ),
]


def _drop_column(text: str, name: str) -> str:
    rows = [r.split(",") for r in text.splitlines()]
    k = rows[0].index(name)
    return "\n".join(",".join(r[:k] + r[k + 1 :]) for r in rows) + "\n"


def _set_cell(text: str, row: int, col: int, value: str) -> str:
    rows = [r.split(",") for r in text.splitlines()]
    rows[row][col] = value
    return "\n".join(",".join(r) for r in rows) + "\n"


def _set_rows(text: str, rows: range, col: int, value: str) -> str:
    for row in rows:
        text = _set_cell(text, row, col, value)
    return text


def _head(text: str, rows: int) -> str:
    return "\n".join(text.splitlines()[: rows + 1]) + "\n"


def _freeze(text: str, col: int) -> str:
    rows = [r.split(",") for r in text.splitlines()]
    for r in rows[2:]:
        r[col] = rows[1][col]
    return "\n".join(",".join(r) for r in rows) + "\n"


IDENTIFY_BASE = ["identify", "{tmp}/log.csv", "--coefficients", "{tmp}/c.yaml"]
# (id, {name: function of the good log text or plain text}, argv, message)
IDENTIFY = [
    (
        "log-missing",
        {},
        ["identify", "{tmp}/none.csv", "--coefficients", "{tmp}/c.yaml"],
        "error: {tmp}/none.csv: no such file; check the path",
    ),
    (
        "log-missing-column",
        {"log.csv": lambda t: _drop_column(t, "tau_joint3")},
        IDENTIFY_BASE,
        "error: {tmp}/log.csv: missing column(s) tau_joint3; the header has t, q_joint1, q_joint2, "
        "q_joint3, q_joint4, q_joint5, q_joint6, tau_joint1, tau_joint2, tau_joint4, tau_joint5, "
        "tau_joint6; name them so, or map other names with --columns (e.g. t=time,q_joint1=pos1)",
    ),
    (
        "log-nan",
        {"log.csv": lambda t: _set_cell(t, 20, 3, "nan")},
        IDENTIFY_BASE,
        "error: {tmp}/log.csv: line 21, column 'q_joint3': the cell is NaN; every used cell must "
        "be a finite number: delete the row (its neighbours are interpolated over) or fix the "
        "logger",
    ),
    (
        # One row going back is skipped with a warning (issue 13); 91 of 4500 are refused.
        "log-time-backwards-in-many-rows",
        {"log.csv": lambda t: _set_rows(t, range(10, 101), 0, "0.001")},
        IDENTIFY_BASE,
        "error: {tmp}/log.csv: time goes back at line 11 (0.001 s after 0.032 s at line 10); 91 "
        "of 4500 data rows are damaged (lines 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, "
        "23, 24, 25, 26, 27, 28, 29, 30, ...), more than the 1 % that is skipped with a "
        "warning: repair the file or the logger",
    ),
    (
        "log-too-short",
        {"log.csv": lambda t: _head(t, 1800)},
        IDENTIFY_BASE,
        "error: {tmp}/log.csv: fewer than two whole periods of 6 s remain after dropping 1 "
        "settling period(s) (the log holds 1.2 periods); record a longer log, or identify it as "
        "one pass with --non-periodic",
    ),
    (
        "log-wrong-period",
        {},
        ["identify", "{tmp}/log.csv", "--period", "4.5"],
        "error: {tmp}/log.csv: the positions do not repeat every 4.5 s (joint1 differs by 75 % of "
        "its range from period to period); is the period (--period or the coefficients file) the "
        "one this log was recorded with?",
    ),
    (
        "log-joint-frozen",
        {"log.csv": lambda t: _freeze(t, 1)},
        IDENTIFY_BASE,
        "error: {tmp}/log.csv: joint1 should move (the coefficients give it a trajectory) but "
        "stays within 0 rad in the log; is this the log of that trajectory?",
    ),
    (
        "no-period-source",
        {},
        ["identify", "{tmp}/log.csv"],
        "error: give one of --coefficients, --period or --non-periodic (--non-periodic may go "
        "with --coefficients: its robot, model and holds are used, its period is not)",
    ),
    (
        "unknown-estimator",
        {},
        [*IDENTIFY_BASE, "--estimator", "ml"],
        "error: unknown estimator 'ml'; valid: lmi, ols, wls",
    ),
    (
        "torque-scale-count",
        {},
        [*IDENTIFY_BASE, "--torque-scale", "1,2"],
        "error: {tmp}/log.csv: --torque-scale has 2 value(s) but 6 joint(s) are read (joint1, "
        "joint2, joint3, joint4, joint5, joint6); give one drive gain per joint",
    ),
    (
        "units-unknown",
        {},
        [*IDENTIFY_BASE, "--units", "grad"],
        "error: {tmp}/log.csv: unknown units 'grad'; use --units rad or --units deg",
    ),
    (
        "coefficients-nan",
        {"c.yaml": lambda t: t.replace("\n    q0: ", "\n    q0: .nan #", 1)},
        IDENTIFY_BASE,
        "error: {tmp}/c.yaml: joints.joint1: expected a, b (4 values each), q0, qd0, qdd0 or "
        "fixed (ValueError: every value must be a finite number)",
    ),
    (
        "coefficients-not-a-file",
        {"c.yaml": "hello: 1\n"},
        IDENTIFY_BASE,
        "error: {tmp}/c.yaml: not a coefficients file (expected schema: excit.coefficients/1)",
    ),
]

CHECK = [
    (
        "check-missing-file",
        {},
        ["check", "{tmp}/t.csv", "--limits", BODY],
        "error: {tmp}/t.csv: cannot read the file (No such file or directory)",
    ),
    (
        "check-missing-columns",
        {"t.csv": "t,q_joint1\n0,0\n"},
        ["check", "{tmp}/t.csv", "--limits", BODY],
        "error: {tmp}/t.csv: missing column(s) qd_joint1, qdd_joint1, q_joint2, qd_joint2, "
        "qdd_joint2, q_joint3 ...; a trajectory CSV has q_<joint>, qd_<joint>, qdd_<joint> per "
        "joint",
    ),
    (
        "check-limits-bad",
        {"l.yaml": "units: deg\n"},
        ["check", "{tmp}/c.yaml", "--limits", "{tmp}/l.yaml"],
        "error: {tmp}/l.yaml: joints: expected a mapping from joint name to its bounds",
    ),
    (
        "simulate-negative-mass",
        {},
        [
            "simulate",
            "--coefficients",
            "{tmp}/c.yaml",
            "--out",
            "{out}/s.csv",
            "--payload-mass",
            "-1",
        ],
        "error: --payload-mass must be between 0.001 and 10000 [kg], got -1",
    ),
    (
        "simulate-rate-not-dividing",
        {},
        ["simulate", "--coefficients", "{tmp}/c.yaml", "--out", "{out}/s.csv", "--rate", "7.3"],
        "error: the controller sample period 0.136986 s does not divide the period 6 s (43.8 "
        "steps); choose a controller sample period that fits a whole number of times",
    ),
]
