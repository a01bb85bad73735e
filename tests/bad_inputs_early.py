"""Bad inputs refused before the work (same tuple format as tests/bad_inputs.py).

Each was refused only after the expensive part (the simulation, the logs read and processed,
the whole CSV split, the playback sampled), or not at all. The simulate cases ask for a log of
1.8 million rows (about a minute of torques if it were simulated) and the export case for
960 000 rows: refused at once, before any of it. The check cases end in a line csv cannot
split (a traceback before): the header is refused before it is reached.
tests/test_early_refusal.py proves the order without timing, with a fault-free run beside.
"""

from __future__ import annotations

# 300 periods of 6 s at 1 kHz: 1 800 000 rows, under the 2 000 000-row limit.
SIM_LONG = ["simulate", "--coefficients", "{tmp}/c.yaml", "--rate", "1000", "--periods", "300"]
CALIBRATE = ["calibrate", "{tmp}/log.csv", "--unloaded-log", "{tmp}/log.csv"]
CALIBRATE += ["--payload-mass", "2", "--coefficients", "{tmp}/c.yaml"]
IDENTIFY = ["identify", "{tmp}/log.csv", "--coefficients", "{tmp}/c.yaml"]
PAYLOAD = [*IDENTIFY, "--model", "payload"]
FRAMES = (
    "base_link, flange, flange_joint, joint1, joint2, joint3, joint4, joint5, joint6, link1, "
    "link2, link3, link4, link5, link6"
)
# A field above csv's 131072-character limit: splitting the line fails (it was a traceback).
WIDE = "1," + "9" * 200_000 + "\n"
HEADER = "t," + ",".join(f"{p}_joint{j}" for j in range(1, 7) for p in ("q", "qd", "qdd"))

EARLY_CASES = [
    (
        "early-simulate-damage-lines-over-the-rows",
        {},
        [*SIM_LONG, "--out", "{out}/s.csv", "--damage-lines", "1800000"],
        "error: --damage-lines 1800000: the log has only 1800000 rows",
    ),
    (
        "early-simulate-out-under-a-file",
        {},
        [*SIM_LONG, "--out", "{out}/previous-run.txt/s.csv"],
        "error: {out}/previous-run.txt/s.csv: cannot write the log (Not a directory)",
    ),
    (
        "early-simulate-out-deep-under-a-file",
        {},
        [*SIM_LONG, "--out", "{out}/previous-run.txt/a/b/s.csv"],
        "error: {out}/previous-run.txt/a/b/s.csv: cannot write the log (Not a directory)",
    ),
    (
        "early-simulate-payload-frame-unknown",
        {},
        [*SIM_LONG, "--out", "{out}/s.csv", "--payload-mass", "1", "--payload-frame", "tool0"],
        f"error: unknown payload frame 'tool0'; valid: {FRAMES}",
    ),
    (
        "early-simulate-velocity-noise-without-derivatives",
        {},
        [*SIM_LONG, "--out", "{out}/s.csv", "--velocity-noise", "0.01"],
        "error: --velocity-noise is the noise of the logged qd: add --derivatives or leave it out",
    ),
    (
        "early-simulate-payload-com-without-mass",
        {},
        [*SIM_LONG, "--out", "{out}/s.csv", "--payload-com", "0,0,0.05"],
        "error: --payload-com describes a payload: give its --payload-mass too (without it the "
        "log has no payload)",
    ),
    (
        "early-simulate-payload-com-and-inertia-without-mass",
        {},
        [
            *SIM_LONG,
            "--out",
            "{out}/s.csv",
            "--payload-com",
            "0,0,0.05",
            "--payload-inertia",
            "0.01,0,0,0.01,0,0.01",
        ],
        "error: --payload-com and --payload-inertia describe a payload: give its --payload-mass "
        "too (without it the log has no payload)",
    ),
    (
        "early-calibrate-payload-frame-unknown",
        {},
        [*CALIBRATE, "--payload-frame", "tool0", "--out", "{out}"],
        f"error: unknown payload frame 'tool0'; valid: {FRAMES}",
    ),
    (
        "early-calibrate-out-under-a-file",
        {},
        [*CALIBRATE, "--out", "{out}/previous-run.txt/cal"],
        "error: {out}/previous-run.txt/cal: cannot write the output directory (Not a directory)",
    ),
    (
        "early-calibrate-unloaded-log-missing",
        {},
        [
            "calibrate",
            "{tmp}/log.csv",
            "--unloaded-log",
            "{tmp}/unloaded.csv",
            "--payload-mass",
            "2",
            "--coefficients",
            "{tmp}/c.yaml",
            "--out",
            "{out}",
        ],
        "error: {tmp}/unloaded.csv: no such file; check the path",
    ),
    (
        "early-identify-payload-frame-unknown",
        {},
        [*PAYLOAD, "--unloaded-log", "{tmp}/log.csv", "--payload-frame", "tool0"],
        f"error: unknown payload frame 'tool0'; valid: {FRAMES}",
    ),
    (
        "early-identify-unloaded-log-missing",
        {},
        [*PAYLOAD, "--unloaded-log", "{tmp}/unloaded.csv"],
        "error: {tmp}/unloaded.csv: no such file; check the path",
    ),
    (
        "early-identify-second-log-missing",
        {},
        [*IDENTIFY, "{tmp}/second.csv"],
        "error: {tmp}/second.csv: no such file; check the path",
    ),
    (
        "early-identify-validate-log-missing",
        {},
        [*IDENTIFY, "--validate", "{tmp}/other.csv"],
        "error: {tmp}/other.csv: no such file; check the path",
    ),
    (
        "early-identify-body-parameters-missing",
        {},
        [*PAYLOAD, "--body-parameters", "{tmp}/parameters.yaml"],
        "error: {tmp}/parameters.yaml: no such file",
    ),
    (
        "early-identify-body-parameters-not-a-body-file",
        {"parameters.yaml": "schema: excit.parameters/1\nmodel: payload\n"},
        [*PAYLOAD, "--body-parameters", "{tmp}/parameters.yaml"],
        "error: {tmp}/parameters.yaml: not a body parameters file with standard parameters "
        "(identify the body with --estimator lmi first)",
    ),
    (
        "early-identify-start-not-before-end",
        {},
        [*IDENTIFY, "--start", "10", "--end", "5"],
        "error: --start 10 s is not before --end 5 s: the window would be empty",
    ),
    (
        "early-calibrate-unloaded-start-not-before-end",
        {},
        [*CALIBRATE, "--unloaded-start", "3", "--unloaded-end", "3", "--out", "{out}"],
        "error: --unloaded-start 3 s is not before --unloaded-end 3 s: the window would be empty",
    ),
    (
        "early-export-out-under-a-file",
        {},
        [
            "export",
            "{tmp}/c.yaml",
            "--format",
            "ros2-yaml",
            "--output-period",
            "0.0001",
            "--cycles",
            "16",
            "--out",
            "{out}/previous-run.txt/t.yaml",
        ],
        "error: {out}/previous-run.txt: cannot write the output directory (File exists)",
    ),
    (
        "early-check-csv-columns-from-the-header",
        {"t.csv": "t,q_joint1\n0,0\n" + WIDE},
        ["check", "{tmp}/t.csv", "--limits", "{root}/configs/co605_body.yaml"],
        "error: {tmp}/t.csv: missing column(s) qd_joint1, qdd_joint1, q_joint2, qd_joint2, "
        "qdd_joint2, q_joint3 ...; a trajectory CSV has q_<joint>, qd_<joint>, qdd_<joint> per "
        "joint",
    ),
    (
        "early-check-csv-line-too-long",
        {"t.csv": HEADER + "\n" + "0," * 18 + "0\n" + WIDE},
        ["check", "{tmp}/t.csv", "--limits", "{root}/configs/co605_body.yaml"],
        "error: {tmp}/t.csv: line 3 cannot be split into fields (field larger than field limit "
        "(131072)); write one row per line",
    ),
]
