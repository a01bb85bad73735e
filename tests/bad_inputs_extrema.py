"""Bad inputs around the harmonic count and the period (issue 11): each refused in one line.

Same (id, files, argv, expected stderr line) format as tests/bad_inputs.py.
"""

from __future__ import annotations

BODY = "{root}/configs/co605_body.yaml"
CAP = "(the top harmonic L / T_f would pass typical joint-control bandwidths)"
CHECK_C = ["check", "{tmp}/c.yaml", "--limits", BODY]


def _key(key: str, value: str):
    """The good coefficients file with one top-level key set to ``value``."""

    def edit(text: str) -> str:
        lines = [f"{key}: {value}" if ln.startswith(f"{key}: ") else ln for ln in text.split("\n")]
        return "\n".join(lines)

    return edit


EXTREMA_CASES = [
    (
        "optimize-harmonics-above-cap",
        {},
        ["optimize", "--harmonics", "101"],
        f"error: the number of harmonics must be at most 100, got 101 {CAP}",
    ),
    (
        "optimize-samples-not-above-2L",
        {},
        ["optimize", "--harmonics", "8", "--sample-period", "0.5"],
        "error: the 12 samples per period (T_f / sample period) must exceed twice the 8 "
        "harmonics (16), or H_b aliases them; shorten --sample-period",
    ),
    (
        "optimize-period-tiny",
        {},
        ["optimize", "--period", "1e-300"],
        "error: the period must be between 0.01 s and 3600 s, got 1e-300 s",
    ),
    (
        "optimize-period-huge",
        {},
        ["optimize", "--period", "1e6"],
        "error: the period must be between 0.01 s and 3600 s, got 1e+06 s",
    ),
    (
        "identify-harmonics-above-cap",
        {},
        ["identify", "{tmp}/log.csv", "--period", "6", "--harmonics", "101"],
        f"error: the number of harmonics must be at most 100, got 101 {CAP}",
    ),
    (
        "identify-period-tiny",
        {},
        ["identify", "{tmp}/log.csv", "--period", "1e-300"],
        "error: the period must be between 0.01 s and 3600 s, got 1e-300 s",
    ),
    (
        "coefficients-harmonics-billion",
        {"c.yaml": _key("harmonics", "1000000000")},
        CHECK_C,
        f"error: {{tmp}}/c.yaml: the number of harmonics must be at most 100, got 1000000000 {CAP}",
    ),
    (
        "coefficients-harmonics-billion-identify",
        {"c.yaml": _key("harmonics", "1000000000")},
        ["identify", "{tmp}/log.csv", "--coefficients", "{tmp}/c.yaml"],
        f"error: {{tmp}}/c.yaml: the number of harmonics must be at most 100, got 1000000000 {CAP}",
    ),
    (
        "coefficients-harmonics-400-digits",
        {"c.yaml": _key("harmonics", "1" + "0" * 399)},
        CHECK_C,
        "error: {tmp}/c.yaml: YAML refused at line 7, column 12: an integer of 400 digits is out "
        "of range (numbers excit reads are at most 1.798e+308 in size)",
    ),
    (
        "coefficients-harmonics-not-whole",
        {"c.yaml": _key("harmonics", "4.7")},
        CHECK_C,
        "error: {tmp}/c.yaml: harmonics: expected a whole number, got 4.7",
    ),
    (
        "coefficients-harmonics-zero",
        {"c.yaml": _key("harmonics", "0")},
        CHECK_C,
        "error: {tmp}/c.yaml: the number of harmonics must be at least 1, got 0",
    ),
    (
        "coefficients-period-tiny",
        {"c.yaml": _key("period", "1.0e-300")},
        CHECK_C,
        "error: {tmp}/c.yaml: the period must be between 0.01 s and 3600 s, got 1e-300 s",
    ),
    (
        "coefficients-period-negative",
        {"c.yaml": _key("period", "-6.0")},
        CHECK_C,
        "error: {tmp}/c.yaml: the period must be a positive number of seconds, got -6.0",
    ),
    (
        "coefficients-harmonics-more-than-values",
        {"c.yaml": _key("harmonics", "5")},
        CHECK_C,
        "error: {tmp}/c.yaml: joints.joint1: expected a, b (5 values each), q0, qd0, qdd0 or "
        "fixed (ValueError: a has shape (4,))",
    ),
]
