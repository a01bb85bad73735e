"""Bad inputs of the YAML reader, the limits' numbers and the numeric options (issue 11):
(id, files to create, argv, expected stderr line), as in tests/bad_inputs.py."""

from __future__ import annotations

from tests.bad_inputs import JOINT6, TABLE_I

SIM = ["simulate", "--coefficients", "{tmp}/c.yaml", "--out", "{out}/s.csv"]
CHECK = ["check", "{tmp}/c.yaml", "--limits", "{tmp}/l.yaml"]
AT = "error: {tmp}/l.yaml: "


def billion_laughs(key: str, levels: int = 9) -> str:
    """Limits whose ``units`` or joint6's ``key`` is a nested-alias bomb, on one line: 9^levels
    strings once expanded, a few hundred bytes on disk."""
    parts = ['&l0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    parts += [f"&l{i} [" + ",".join([f"*l{i - 1}"] * 9) + "]" for i in range(1, levels)]
    bomb = "[" + ", ".join(parts) + "]"
    if key == "units":
        return TABLE_I.replace("units: deg", f"units: {bomb}") + JOINT6
    others = "velocity: 230, acceleration: 780, " if key == "position" else ""
    return TABLE_I + f"  joint6: {{{others}{key}: {bomb}}}\n"


def nested(levels: int) -> str:
    """A limits file whose joint6 velocity is a list nested ``levels`` deep."""
    value = "[" * levels + "1" + "]" * levels
    return TABLE_I + f"  joint6: {{position: [-170, 170], velocity: {value}, acceleration: 1}}\n"


def _joint6(entry: str) -> str:
    return TABLE_I + f"  joint6: {{{entry}}}\n"


MOVING6 = "position: [-170, 170], velocity: 230, acceleration: 780"

YAML_CASES: list[tuple[str, dict[str, str], list[str], str]] = [
    (
        "yaml-schema-99",
        {"l.yaml": "schema: excit.limits/99\n" + TABLE_I + JOINT6},
        CHECK,
        "error: {tmp}/l.yaml: schema: 'excit.limits/99' is not supported; valid: excit.limits/1",
    ),
    (
        "yaml-bomb-position",
        {"l.yaml": billion_laughs("position")},
        CHECK,
        "error: {tmp}/l.yaml: YAML refused at line 8, column 295: more than 100000 nodes once "
        "aliases are expanded (the limit of excit's YAML reader)",
    ),
    (
        "yaml-bomb-units",
        {"l.yaml": billion_laughs("units")},
        CHECK,
        "error: {tmp}/l.yaml: YAML refused at line 1, column 247: more than 100000 nodes once "
        "aliases are expanded (the limit of excit's YAML reader)",
    ),
    (
        "yaml-bomb-fixed",
        {"l.yaml": billion_laughs("fixed")},
        CHECK,
        "error: {tmp}/l.yaml: YAML refused at line 8, column 258: more than 100000 nodes once "
        "aliases are expanded (the limit of excit's YAML reader)",
    ),
    (
        "yaml-aliases-quoted-short",
        {"l.yaml": billion_laughs("position", 5)},
        CHECK,
        "error: {tmp}/l.yaml: joints.joint6.position: expected an interval [min, max], got "
        "[['lol', 'lol', 'lol', 'lol', 'lol', 'lol', ...], [[...],...",
    ),
    (
        "yaml-nested-50000",
        {"l.yaml": nested(50_000)},
        CHECK,
        "error: {tmp}/l.yaml: YAML refused at line 8, column 142: nested deeper than 100 levels "
        "(the limit of excit's YAML reader)",
    ),
    (
        "yaml-recursive-alias",
        {"l.yaml": TABLE_I + "  joint6: &j {fixed: *j}\n"},
        CHECK,
        "error: {tmp}/l.yaml: YAML refused at line 8, column 22: the alias *j refers to a node "
        "that contains it (recursive aliases are not supported)",
    ),
    (
        "yaml-int-5000-digits",
        {"l.yaml": _joint6("fixed: " + "9" * 5000)},
        CHECK,
        "error: {tmp}/l.yaml: YAML refused at line 8, column 19: an integer of 5000 digits is "
        "out of range (numbers excit reads are at most 1.798e+308 in size)",
    ),
    (
        "yaml-int-400-digits",
        {"l.yaml": _joint6(MOVING6.replace("230", "1" + "0" * 400))},
        CHECK,
        "error: {tmp}/l.yaml: YAML refused at line 8, column 45: an integer of 401 digits is "
        "out of range (numbers excit reads are at most 1.798e+308 in size)",
    ),
    (
        "yaml-bound-1e308",
        {"l.yaml": _joint6(MOVING6.replace("780", "1e308"))},
        CHECK,
        "error: {tmp}/l.yaml: joints.joint6.acceleration: 1e+308 deg/s^2 is outside the "
        "accepted range [5.72958e-05, 5.72958e+07] deg/s^2",
    ),
    (
        "yaml-velocity-1e-300",
        {"l.yaml": _joint6(MOVING6.replace("230", "1e-300"))},
        CHECK,
        "error: {tmp}/l.yaml: joints.joint6.velocity: 1e-300 deg/s is outside the accepted "
        "range [5.72958e-05, 5.72958e+07] deg/s",
    ),
    (
        "yaml-acceleration-interval-1e-300",
        {"l.yaml": _joint6(MOVING6.replace("780", "[-1e-300, 1e-300]"))},
        CHECK,
        "error: {tmp}/l.yaml: joints.joint6.acceleration: 1e-300 deg/s^2 is outside the "
        "accepted range [5.72958e-05, 5.72958e+07] deg/s^2",
    ),
    (
        "yaml-position-1e308",
        {"l.yaml": _joint6(MOVING6.replace("170]", "1e308]"))},
        CHECK,
        "error: {tmp}/l.yaml: joints.joint6.position: 1e+308 deg is outside the accepted range "
        "[-5.72958e+07, 5.72958e+07] deg",
    ),
    (
        "yaml-position-too-narrow",
        {"l.yaml": _joint6(MOVING6.replace("[-170, 170]", "[10, 10.00000001]"))},
        CHECK,
        "error: {tmp}/l.yaml: joints.joint6.position: [10, 10.00000001] deg is narrower than "
        "the accepted 5.72958e-05 deg; hold the joint with {fixed: value} instead",
    ),
    (
        "yaml-fixed-1e300",
        {"l.yaml": _joint6("fixed: 1.0e+300")},
        CHECK,
        "error: {tmp}/l.yaml: joints.joint6.fixed: 1e+300 deg is outside the accepted range "
        "[-5.72958e+07, 5.72958e+07] deg",
    ),
    (
        "yaml-merge-duplicate",
        {"l.yaml": TABLE_I + f"  joint6: {{<<: {{{MOVING6}}}, velocity: 1, velocity: 2}}\n"},
        CHECK,
        "error: {tmp}/l.yaml: malformed YAML at line 8, column 88: duplicate key 'velocity'",
    ),
    (
        "yaml-merge-scalar",
        {"l.yaml": TABLE_I + "  joint6: {<<: 5, velocity: 1}\n"},
        CHECK,
        "error: {tmp}/l.yaml: malformed YAML at line 8, column 16: expected a mapping or list "
        "of mappings for merging, but found scalar",
    ),
    (
        "yaml-mapping-as-key",
        {"l.yaml": TABLE_I + "  ? {a: 1}\n  : {fixed: 0}\n"},
        CHECK,
        "error: {tmp}/l.yaml: malformed YAML at line 8, column 5: a mapping key must be a "
        "single value",
    ),
    (
        "yaml-long-value-truncated",
        {"l.yaml": TABLE_I.replace("units: deg", "units: " + "d" * 5000) + JOINT6},
        CHECK,
        "error: {tmp}/l.yaml: units: 'dddddddddddddddddddddd...ddddddddddddddddddddddd' is not "
        "one of deg, rad",
    ),
    (
        "yaml-file-over-8-mib",
        {"l.yaml": TABLE_I + JOINT6 + "#" * (8 * 1024 * 1024) + "\n"},
        CHECK,
        "error: {tmp}/l.yaml: the file is larger than 8388608 bytes (8 MiB), the limit of "
        "excit's YAML reader",
    ),
    (
        "hold-joint-in-file",
        {"l.yaml": TABLE_I + JOINT6},
        [*CHECK, "--hold", "joint6=0"],
        "error: --hold: 'joint6' has an entry in {tmp}/l.yaml; --hold is only for joints the "
        "limits file leaves out (edit its entry to {fixed: value} to hold it)",
    ),
    (
        "hold-nan",
        {"l.yaml": TABLE_I},
        [*CHECK, "--hold", "joint6=nan"],
        "error: --hold: joint6 = nan is not a finite number",
    ),
    (
        "optimize-seed-negative",
        {},
        ["optimize", "--seed", "-1"],
        "error: --seed must be in 0..4294967295 (2^32 - 1), got -1",
    ),
    (
        "optimize-seed-2-32",
        {},
        ["optimize", "--seed", str(2**32)],
        "error: --seed must be in 0..4294967295 (2^32 - 1), got 4294967296",
    ),
    (
        "simulate-seed-negative",
        {},
        [*SIM, "--seed", "-1"],
        "error: --seed must be in 0..4294967295 (2^32 - 1), got -1",
    ),
    (
        "benchmark-methods-empty",
        {},
        ["benchmark", "--methods", "", "--out", "{out}"],
        "error: --methods: expected one or more of ours, cma-es, random, A1, A2, B1, B2, C1, C2, "
        "separated by commas",
    ),
    (
        "benchmark-methods-twice",
        {},
        ["benchmark", "--methods", "ours,ours", "--out", "{out}"],
        "error: --methods: 'ours' is given twice",
    ),
    (
        "benchmark-methods-empty-item",
        {},
        ["benchmark", "--methods", "ours,,A1", "--out", "{out}"],
        "error: --methods: item 2 is empty (a doubled or trailing comma?)",
    ),
    (
        "simulate-torque-noise-nan",
        {},
        [*SIM, "--torque-noise", "nan"],
        "error: --torque-noise must be between 0 and 10, got nan",
    ),
    (
        "simulate-position-noise-nan",
        {},
        [*SIM, "--position-noise", "nan"],
        "error: --position-noise must be between 0 and 1 [rad or m], got nan",
    ),
    (
        "simulate-position-noise-inf",
        {},
        [*SIM, "--position-noise", "inf"],
        "error: --position-noise must be between 0 and 1 [rad or m], got inf",
    ),
    (
        "simulate-position-noise-negative",
        {},
        [*SIM, "--position-noise", "-1e-4"],
        "error: --position-noise must be between 0 and 1 [rad or m], got -0.0001",
    ),
    (
        "simulate-payload-mass-nan",
        {},
        [*SIM, "--payload-mass", "nan"],
        "error: --payload-mass must be between 0.001 and 10000 [kg], got nan",
    ),
    (
        "simulate-payload-com-nan",
        {},
        [*SIM, "--payload-mass", "1", "--payload-com", "nan,0,0"],
        "error: --payload-com: x = nan is not a finite number",
    ),
    (
        "simulate-payload-com-count",
        {},
        [*SIM, "--payload-mass", "1", "--payload-com", "0,0"],
        "error: --payload-com: expected 3 numbers (x, y, z), got 2",
    ),
    (
        "simulate-payload-inertia-nan",
        {},
        [*SIM, "--payload-mass", "1", "--payload-inertia", "1,0,0,1,0,nan"],
        "error: --payload-inertia: izz = nan is not a finite number",
    ),
    (
        "from-pose-nan",
        {},
        ["optimize", "--from-pose", "nan,-90,90,0,0,0"],
        "error: --from-pose: joint1 = nan is not a finite number",
    ),
    (
        "from-pose-empty-item",
        {},
        ["optimize", "--from-pose", "0,-90,90,0,0,0,"],
        "error: --from-pose: item 7 is empty (a doubled or trailing comma?)",
    ),
    (
        "from-pose-word",
        {},
        ["optimize", "--from-pose", "0,-90,up,0,0,0"],
        "error: --from-pose: joint3 = 'up' is not a number",
    ),
]
