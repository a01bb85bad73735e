"""Bad inputs of issue 26 (items 4 and 5): another robot's calibration file, a held joint logged
away from its hold. Same tuple format as tests/bad_inputs.py. (Item 3, logs swapped, needs
paired runs: tests/test_calibrate.py.)"""

from __future__ import annotations

import hashlib

from tests.conftest import ROOT

IDENTIFY_P = ["identify", "{tmp}/log.csv", "--period", "6"]
PAIRED_P = [*IDENTIFY_P, "--model", "payload", "--unloaded-log", "{tmp}/log.csv"]
CALIBRATE_P = ["calibrate", "{tmp}/log.csv", "--unloaded-log", "{tmp}/log.csv"]
CALIBRATE_P += ["--payload-mass", "1", "--period", "6"]
CO605 = [f"joint{k}" for k in range(1, 7)]
HOLD_RAD = "rad; m if prismatic"
PAIR_UNIT = "fraction of each joint's range"
CO605_SHA = hashlib.sha256((ROOT / "robots" / "co605.urdf").read_bytes()).hexdigest()


def calibration(name: str, joints: list[str], sha: str = CO605_SHA) -> str:
    """A calibration.yaml of schema 2 recording robot ``name`` with ``joints`` (gains 1)."""
    gains = ", ".join(f"{j}: 1.0" for j in joints)
    listed = ", ".join(joints)
    return (
        "schema: excit.calibration/2\n"
        f"robot: {{name: {name}, urdf_sha256: '{sha}', joints: [{listed}]}}\n"
        f"torque_scale: {{{gains}}}\n"
    )


MODEL_P = [*IDENTIFY_P, "--model", "payload"]
LESS = (
    "the log has less torque than the body model alone: torques logged with the opposite sign "
    "or scaled too small (--torque-scale), a run without the payload, or a body model heavier "
    "than the robot (the URDF, --body-parameters)"
)
MORE = (
    "more than the robot's own 20.6 kg (its URDF's links; no arm carries its own mass): torques "
    "scaled too large (a log in mN m or mA read as N m: --torque-scale), or a body model lighter "
    "than the robot (the URDF, --body-parameters)"
)
UNCONSTRAINED = "least squares without the consistency constraint"


def _negated_torques(log: str) -> str:
    """The log with every torque column negated (a drive convention of the opposite sign)."""
    lines = log.splitlines()
    header = lines[0].split(",")
    taus = [k for k, name in enumerate(header) if name.startswith("tau_")]
    rows = []
    for line in lines[1:]:
        cells = line.split(",")
        for k in taus:
            cells[k] = repr(-float(cells[k]))
        rows.append(",".join(cells))
    return "\n".join([lines[0], *rows]) + "\n"


def _rows(pick):
    """An edit of a log keeping its header and the data rows ``pick`` selects (a slice)."""

    def edit(log: str) -> str:
        lines = log.splitlines(keepends=True)
        return lines[0] + "".join(lines[1:][pick])

    return edit


PAIRED_C = ["identify", "{tmp}/log.csv", "--coefficients", "{tmp}/c.yaml", "--model", "payload"]
PAIRS = "the runs are paired sample for sample, so log both at the same rate"


def _scale(gain: str) -> list[str]:
    return ["--torque-scale", ",".join([gain] * 6)]


RECORDS_CASES = [
    (
        "calibration-of-another-robot",
        {"cal.yaml": calibration("scara4", ["joint1", "joint2", "joint3", "joint4"])},
        [*IDENTIFY_P, "--torque-scale", "{tmp}/cal.yaml"],
        "error: {tmp}/cal.yaml: a calibration of robot scara4, not of co605 (co605.urdf): drive "
        "gains belong to the robot they were calibrated on",
    ),
    (
        "calibration-of-other-joints",
        {"cal.yaml": calibration("co605", [*CO605[:5], "joint7"])},
        [*IDENTIFY_P, "--torque-scale", "{tmp}/cal.yaml"],
        "error: {tmp}/cal.yaml: calibrated on robot co605 with other joints (co605 has joint6, "
        "the file not; the file has joint7, co605 not): drive gains belong to the joints they "
        "were calibrated on",
    ),
    (
        "calibration-record-not-a-mapping",
        {"cal.yaml": "schema: excit.calibration/2\nrobot: co605\ntorque_scale: {joint1: 1}\n"},
        [*IDENTIFY_P, "--torque-scale", "{tmp}/cal.yaml"],
        "error: {tmp}/cal.yaml: robot must be {name, urdf_sha256, joints: [names]} (the robot "
        "excit calibrate calibrated)",
    ),
    (
        "calibration-of-another-robot-in-calibrate",
        {"cal.yaml": calibration("scara4", ["joint1", "joint2", "joint3", "joint4"])},
        [*CALIBRATE_P, "--torque-scale", "{tmp}/cal.yaml", "--out", "{out}"],
        "error: {tmp}/cal.yaml: a calibration of robot scara4, not of co605 (co605.urdf): drive "
        "gains belong to the robot they were calibrated on",
    ),
    (
        "hold-of-a-joint-the-log-moves",
        {},
        [*IDENTIFY_P, "--hold", "joint6=0.5"],
        "error: {tmp}/log.csv: joint6 is held at 28.6 deg by --hold but logged up to 169 deg from "
        "there, beyond the 0.573 deg --hold-tolerance allows: was the log recorded at that hold? "
        "a payload fitted at the declared pose would be wrong",
    ),
    (
        # the log read in degrees: --hold and --hold-tolerance are in degrees too
        "hold-in-degrees-of-a-joint-the-log-moves",
        {},
        [*IDENTIFY_P, "--units", "deg", "--hold", "joint6=10", "--hold-tolerance", "0.5"],
        "error: {tmp}/log.csv: joint6 is held at 10 deg by --hold but logged up to 12.5 deg from "
        "there, beyond the 0.5 deg --hold-tolerance allows: was the log recorded at that hold? a "
        "payload fitted at the declared pose would be wrong",
    ),
    (
        "hold-tolerance-zero",
        {},
        [*IDENTIFY_P, "--hold-tolerance", "0"],
        f"error: --hold-tolerance must be above 0 and at most 0.1 [{HOLD_RAD}], got 0",
    ),
    (
        "hold-tolerance-nan",
        {},
        [*IDENTIFY_P, "--hold-tolerance", "nan"],
        f"error: --hold-tolerance must be above 0 and at most 0.1 [{HOLD_RAD}], got nan",
    ),
    (
        # 1e300 passed every held joint at any pose: the check was off
        "hold-tolerance-that-switches-the-check-off",
        {},
        [*IDENTIFY_P, "--hold-tolerance", "1e300"],
        f"error: --hold-tolerance must be above 0 and at most 0.1 [{HOLD_RAD}], got 1e+300",
    ),
    (
        "hold-tolerance-in-degrees-past-its-bound",
        {},
        [*IDENTIFY_P, "--units", "deg", "--hold-tolerance", "6"],
        "error: --hold-tolerance must be above 0 and at most 5.73 [deg; m if prismatic], got 6",
    ),
    (
        # 1e300 paired any two runs, of any two trajectories
        "pair-tolerance-that-switches-pairing-off",
        {},
        [*PAIRED_P, "--pair-tolerance", "1e300"],
        f"error: --pair-tolerance must be above 0 and at most 0.1 [{PAIR_UNIT}], got 1e+300",
    ),
    (
        "pair-tolerance-in-calibrate",
        {},
        [*CALIBRATE_P, "--pair-tolerance", "0.5", "--out", "{out}"],
        f"error: --pair-tolerance must be above 0 and at most 0.1 [{PAIR_UNIT}], got 0.5",
    ),
    (
        "pair-tolerance-negative",
        {},
        [*PAIRED_P, "--pair-tolerance", "-0.01"],
        f"error: --pair-tolerance must be above 0 and at most 0.1 [{PAIR_UNIT}], got -0.01",
    ),
    (
        # 1e300 overflowed the solver's scaling after the work (a warning, then no solution)
        "prior-weight-that-leaves-the-fit-to-the-urdf",
        {},
        [*IDENTIFY_P, "--prior-weight", "1e300"],
        "error: --prior-weight must be between 0 and 1000, got 1e+300",
    ),
    # paired runs: the figures of what differs, not the loaded log's "fewer than two periods"
    (
        "unloaded-run-at-half-the-rate",
        {"half.csv": ("log.csv", _rows(slice(None, None, 2)))},
        [*PAIRED_C, "--unloaded-log", "{tmp}/half.csv"],
        "error: {tmp}/half.csv: the unloaded run is logged every 8 ms (125 Hz), the loaded run "
        f"{{tmp}}/log.csv every 4 ms (250 Hz): {PAIRS}",
    ),
    (
        "unloaded-run-at-twice-the-rate-of-the-loaded",
        {"half.csv": ("log.csv", _rows(slice(None, None, 2)))},
        [*PAIRED_C[:1], "{tmp}/half.csv", *PAIRED_C[2:], "--unloaded-log", "{tmp}/log.csv"],
        "error: {tmp}/log.csv: the unloaded run is logged every 4 ms (250 Hz), the loaded run "
        f"{{tmp}}/half.csv every 8 ms (125 Hz): {PAIRS}",
    ),
    (
        "unloaded-run-shorter-than-the-loaded",
        {"short.csv": ("log.csv", _rows(slice(0, 3750)))},  # 2.5 of the 3 periods
        [*PAIRED_C, "--unloaded-log", "{tmp}/short.csv"],
        "error: {tmp}/short.csv: once paired (lag 0 s), the runs overlap on 0.004 to 14.996 s "
        "of {tmp}/log.csv (2.5 periods of 6 s; the loaded run holds 3): fewer than two whole "
        "periods remain after dropping 1 settling period(s); give the unloaded run of the "
        "whole trajectory (or --settle-periods 0)",
    ),
    (
        "unloaded-run-of-one-and-a-half-periods",
        {"short.csv": ("log.csv", _rows(slice(0, 2250)))},
        [*PAIRED_C, "--unloaded-log", "{tmp}/short.csv"],
        "error: {tmp}/short.csv: once paired (lag 0 s), the runs overlap on 0 to 8.992 s of "
        "{tmp}/log.csv (1.5 periods of 6 s; the loaded run holds 3): fewer than two whole "
        "periods remain after dropping 1 settling period(s); give the unloaded run of the "
        "whole trajectory",
    ),
    # the payload fit on the body model (no --unloaded-log): a mass no payload has
    (
        "model-payload-of-negated-torques",
        {"log.csv": _negated_torques},
        MODEL_P,
        f"error: the payload fit on the body model gives a negative mass (-13.68 kg, std 0.66 kg, "
        f"{UNCONSTRAINED}): {LESS}",
    ),
    (
        "model-payload-of-torques-scaled-too-small",
        {},
        [*MODEL_P, *_scale("0.5")],
        f"error: the payload fit on the body model gives a negative mass (-3.57 kg, std 0.22 kg, "
        f"{UNCONSTRAINED}): {LESS}",
    ),
    (
        "model-payload-of-torques-in-milli-newton-metres",
        {},
        [*MODEL_P, *_scale("1000")],
        f"error: the payload fit on the body model gives a mass of 6730 kg, std 3.6e+02 kg, "
        f"{UNCONSTRAINED}, {MORE}",
    ),
]
