"""Bad inputs of issue 26 (items 9, 12, 13, part of 14): physical magnitudes past their
bounds, numbers past the float range, one run given as both runs, the paired run's window.
Each was a hang, a traceback, a log of NaN torques, ignored or named wrongly; each is now one
line, exit 2 (same tuple format as tests/bad_inputs.py).
"""

from __future__ import annotations

CAL = ["calibrate", "{tmp}/log.csv", "--unloaded-log", "{tmp}/log.csv"]
CAL += ["--coefficients", "{tmp}/c.yaml", "--out", "{out}"]
SIM = ["simulate", "--coefficients", "{tmp}/c.yaml", "--out", "{out}/s.csv"]
SINGLE = ["identify", "{tmp}/log.csv", "--non-periodic"]
IDENTIFY = ["identify", "{tmp}/log.csv", "--coefficients", "{tmp}/c.yaml"]
CHECK = ["check", "{tmp}/c.yaml", "--limits", "{root}/configs/co605_body.yaml"]
BIG = "1" + "0" * 399  # a 400-digit integer: past the float range
PAST = (
    "an integer of 400 digits is out of range (numbers excit reads are at most 1.798e+308 in size)"
)
CUTOFF = "error: --cutoff must be between 0.01 and 100000 [Hz], got "
TWICE = (
    "the unloaded log has the very torques of the loaded log {tmp}/log.csv: it is the same run "
    "given twice; --unloaded-log takes the run of the same trajectory without the payload"
)


def _first(key: str, value: str):
    """The good coefficients file with the first ``key:`` line (joint1's) set to ``value``."""

    def edit(text: str) -> str:
        start = text.index(f"    {key}: ")
        end = text.index("\n", start)
        return text[:start] + f"    {key}: {value}" + text[end:]

    return edit


def _calibration(joint1: str) -> str:
    gains = ", ".join([f"joint1: {joint1}"] + [f"joint{k}: 1.0" for k in range(2, 7)])
    return f"schema: excit.calibration/1\ntorque_scale: {{{gains}}}\n"


BOUNDS_CASES = [
    (
        "bounds-calibrate-payload-mass-huge",
        {},
        [*CAL, "--payload-mass", "1e300"],
        "error: --payload-mass must be between 0.001 and 10000 [kg], got 1e+300",
    ),
    (
        "bounds-calibrate-payload-mass-tiny",
        {},
        [*CAL, "--payload-mass", "1e-300"],
        "error: --payload-mass must be between 0.001 and 10000 [kg], got 1e-300",
    ),
    (
        "bounds-calibrate-payload-com-far",
        {},
        [*CAL, "--payload-mass", "2", "--payload-com", "0,0,1e300"],
        "error: --payload-com: z must be between -10 and 10 [m], got 1e+300",
    ),
    (
        "bounds-calibrate-max-com-distance-huge",
        {},
        [*CAL, "--payload-mass", "2", "--max-com-distance", "1e300"],
        "error: --max-com-distance must be above 0 and at most 10 [m], got 1e+300",
    ),
    (
        "bounds-calibrate-cutoff-tiny",
        {},
        [*CAL, "--payload-mass", "2", "--non-periodic", "--cutoff", "1e-9"],
        CUTOFF + "1e-09",
    ),
    (
        "bounds-simulate-payload-mass-1e200",
        {},
        [*SIM, "--payload-mass", "1e200"],
        "error: --payload-mass must be between 0.001 and 10000 [kg], got 1e+200",
    ),
    (
        "bounds-simulate-payload-inertia-huge",
        {},
        [*SIM, "--payload-mass", "1", "--payload-inertia", "1e300,0,0,1e300,0,1e300"],
        "error: --payload-inertia: ixx must be between -10000 and 10000 [kg m^2], got 1e+300",
    ),
    (
        "bounds-simulate-load-friction-1e300",
        {},
        [*SIM, "--payload-mass", "1", "--load-friction", "1e300"],
        "error: --load-friction must be between 0 and 10, got 1e+300",
    ),
    (
        "bounds-simulate-torque-noise-1e300",
        {},
        [*SIM, "--torque-noise", "1e300"],
        "error: --torque-noise must be between 0 and 10, got 1e+300",
    ),
    (
        "bounds-simulate-velocity-noise-1e300",
        {},
        [*SIM, "--derivatives", "--velocity-noise", "1e300"],
        "error: --velocity-noise must be between 0 and 100 [rad/s or m/s], got 1e+300",
    ),
    (
        "bounds-simulate-gain-tiny",
        {},
        [*SIM, "--gains", "1,1e-300,1,1,1,1"],
        "error: --gains: joint2 must be between 1e-06 and 1e+06, got 1e-300",
    ),
    (
        "bounds-simulate-rate-below-1-hz",
        {},
        [*SIM, "--rate", "0.5"],
        "error: --rate must be between 1 and 100000 [Hz], got 0.5",
    ),
    (
        "bounds-simulate-drives-friction-huge",
        {"d.yaml": "joints:\n  joint1: {viscous: 1e300}\n"},
        [*SIM, "--drives", "{tmp}/d.yaml"],
        "error: {tmp}/d.yaml: joints.joint1.viscous: 1e+300 is beyond 1e+06 in size (SI units), "
        "far past any drive",
    ),
    (
        "bounds-identify-torque-scale-huge",
        {},
        [*IDENTIFY, "--torque-scale", "1e300,1,1,1,1,1"],
        "error: --torque-scale: joint1 must be between 1e-06 and 1e+06, got 1e+300",
    ),
    (
        "bounds-identify-calibration-gain-huge",
        {"cal.yaml": _calibration("1.0e+300")},
        [*IDENTIFY, "--torque-scale", "{tmp}/cal.yaml"],
        "error: {tmp}/cal.yaml: torque_scale of joint1 must be between 1e-06 and 1e+06, got 1e+300",
    ),
    ("bounds-identify-cutoff-zero", {}, [*SINGLE, "--cutoff", "0"], CUTOFF + "0"),
    ("bounds-identify-cutoff-nan", {}, [*SINGLE, "--cutoff", "nan"], CUTOFF + "nan"),
    ("bounds-identify-cutoff-tiny", {}, [*SINGLE, "--cutoff", "1e-9"], CUTOFF + "1e-09"),
    (
        "bounds-identify-decimate-20-digits",
        {},
        [*SINGLE, "--decimate", "12345678901234567890"],
        "error: --decimate must be between 1 and 10000, got 1.23457e+19",
    ),
    (
        "bounds-identify-decimate-leaves-a-cutoff-below-the-bound",
        {},
        [*SINGLE, "--decimate", "10000"],
        "error: {tmp}/log.csv: the cutoff 0.005 Hz is below 0.01 Hz, where the filter would "
        "remove the motion (without --cutoff it is 0.2 x the rate after decimation, 250 Hz / "
        "10000); give a smaller --decimate or a --cutoff",
    ),
    (
        "coefficients-a-1e308",
        {"c.yaml": _first("a", "[1.0e+308, 0.0, 0.0, 0.0]")},
        CHECK,
        "error: {tmp}/c.yaml: joints.joint1: a 1e+308 is beyond +-1e+06 (rad, rad/s, rad/s^2, "
        "or m for a prismatic joint): no joint moves that far or fast",
    ),
    (
        "coefficients-qd0-1e308-simulate",
        {"c.yaml": _first("qd0", "-1.0e+308")},
        SIM,
        "error: {tmp}/c.yaml: joints.joint1: qd0 -1e+308 is beyond +-1e+06 (rad, rad/s, "
        "rad/s^2, or m for a prismatic joint): no joint moves that far or fast",
    ),
    (
        "int400-coefficients-q0",
        {"c.yaml": _first("q0", BIG)},
        CHECK,
        "error: {tmp}/c.yaml: YAML refused at line 12, column 9: " + PAST,
    ),
    (
        "int400-run-record-margin",
        {"c.yaml": lambda text: f"run:\n  margin: {BIG}\n" + text},
        ["check", "{tmp}/c.yaml"],
        "error: {tmp}/c.yaml: YAML refused at line 2, column 11: " + PAST,
    ),
    (
        "int400-cell-torque-scale",
        {"cell.yaml": f"schema: excit.cell/1\nrobot: co605\nlog: {{torque_scale: [{BIG}, 1]}}\n"},
        [*IDENTIFY, "--config", "{tmp}/cell.yaml"],
        "error: {tmp}/cell.yaml: YAML refused at line 3, column 22: " + PAST,
    ),
    (
        "int400-cell-hold",
        {"cell.yaml": f"schema: excit.cell/1\nrobot: co605\nhold: {{joint1: {BIG}}}\n"},
        [*CHECK, "--config", "{tmp}/cell.yaml"],
        "error: {tmp}/cell.yaml: YAML refused at line 3, column 16: " + PAST,
    ),
    (
        "int400-calibration-file",
        {"cal.yaml": _calibration(BIG)},
        [*IDENTIFY, "--torque-scale", "{tmp}/cal.yaml"],
        "error: {tmp}/cal.yaml: YAML refused at line 2, column 24: " + PAST,
    ),
    (
        "same-run-as-both-calibrate",
        {},
        [*CAL, "--payload-mass", "2"],
        "error: {tmp}/log.csv: " + TWICE,
    ),
    (
        "same-run-as-both-identify",
        {},
        [*IDENTIFY, "--model", "payload", "--unloaded-log", "{tmp}/log.csv"],
        "error: {tmp}/log.csv: " + TWICE,
    ),
    (
        "same-run-as-both-through-a-window",
        {},
        [*IDENTIFY, "--model", "payload", "--unloaded-log", "{tmp}/log.csv@0:18"],
        "error: {tmp}/log.csv@0:18: " + TWICE,
    ),
    (
        "torque-scale-a-folder",
        {},
        [*IDENTIFY, "--torque-scale", "{tmp}"],
        "error: --torque-scale: {tmp} is a folder; give its calibration file "
        "({tmp}/calibration.yaml) or the gains k1,k2,...",
    ),
    (
        "paired-start-nan",
        {},
        [*CAL, "--payload-mass", "2", "--start", "nan"],
        "error: --start must be a finite time in seconds, got nan",
    ),
    (
        "paired-unloaded-start-inf",
        {},
        [*CAL, "--payload-mass", "2", "--unloaded-start", "inf"],
        "error: --unloaded-start must be a finite time in seconds, got inf",
    ),
    (
        "paired-unloaded-start-past-the-log-names-its-option",
        {},
        [*CAL, "--payload-mass", "2", "--unloaded-start", "100"],
        "error: {tmp}/log.csv: the window 100 s to 17.996 s keeps 0 of the 4500 rows (the log "
        "spans 0 s to 17.996 s); at least 3 are needed: widen --unloaded-start/--unloaded-end",
    ),
]
