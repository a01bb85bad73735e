"""The YAML reader: its limits (nodes once aliases are expanded, depth, size), YAML 1.2
numbers, merge keys, and the bounded quoting of values in messages."""

from __future__ import annotations

import math
import resource
import subprocess
import sys

import pytest

from excit_cli import yamlio
from excit_cli.errors import ConfigError
from excit_cli.inputs import resolve_inputs
from excit_cli.yamlio import MAX_BYTES, MAX_DEPTH, MAX_NODES, parse_yaml, quote, read_yaml
from tests.bad_inputs import JOINT6, TABLE_I
from tests.bad_inputs_yaml import billion_laughs, nested


def _refused(text: str) -> str:
    with pytest.raises(ConfigError) as info:
        parse_yaml(text, "f")
    return str(info.value)


def _alias_chain(levels: int, width: int = 9) -> str:
    lines = ["a0: &a0 [" + ",".join(["x"] * width) + "]"]
    lines += [f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


def test_numbers_follow_the_yaml_1_2_core_schema():
    """2.3e2 and 1e-3 are floats, 0o17 / 0x1f / 012 integers; 1:30 and 1_000 stay strings."""
    data = parse_yaml(
        "a: 2.3e2\nb: 1e-3\nc: 0o17\nd: 0x1f\ne: 012\nf: 1:30\ng: 1_000\nh: -.inf\ni: 1.0e-05",
        "f",
    )
    assert data == {
        "a": 230.0,
        "b": 0.001,
        "c": 15,
        "d": 31,
        "e": 12,
        "f": "1:30",
        "g": "1_000",
        "h": -math.inf,
        "i": 1e-05,
    }
    assert math.isnan(parse_yaml("x: .nan", "f")["x"])


def test_an_integer_past_1000_digits_is_refused_while_reading():
    """Python cannot read an integer of 5000 digits; the reader says it is out of range."""
    assert _refused("x: " + "7" * 1001) == (
        "f: YAML refused at line 1, column 4: an integer of 1001 digits is out of range (numbers "
        "excit reads are at most 1.798e+308 in size)"
    )


def test_aliases_within_the_node_budget_are_read():
    """Five levels of 9 aliases (66430 nodes once expanded) is under the budget."""
    data = parse_yaml(_alias_chain(5), "f")
    assert len(data["a4"]) == 9 and data["a4"][0][0][0][0] == ["x"] * 9


def test_aliases_past_the_node_budget_are_refused_at_the_alias_that_crosses_it():
    """Six levels (9^6 = 531441 strings): the first *a4 in a5 takes the count past MAX_NODES."""
    assert _refused(_alias_chain(6)) == (
        "f: YAML refused at line 6, column 10: more than 100000 nodes once aliases are "
        "expanded (the limit of excit's YAML reader)"
    )
    assert MAX_NODES == 100_000


def test_a_plain_document_past_the_node_budget_is_refused_too(monkeypatch):
    """A long list without any alias counts its nodes the same way (budget lowered to 1000
    to keep the test fast)."""
    monkeypatch.setattr(yamlio, "MAX_NODES", 1000)
    assert _refused("[" + "0," * 1000 + "0]") == (
        "f: YAML refused at line 1, column 2000: more than 1000 nodes once aliases are "
        "expanded (the limit of excit's YAML reader)"
    )


def test_nesting_is_limited_to_max_depth_levels():
    """100 levels are read, 101 are refused with one line."""
    assert parse_yaml("[" * MAX_DEPTH + "]" * MAX_DEPTH, "f") is not None
    assert _refused("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1)) == (
        "f: YAML refused at line 1, column 101: nested deeper than 100 levels (the limit of "
        "excit's YAML reader)"
    )


def test_block_style_nesting_is_limited_too():
    """Indented mappings 5000 levels deep end in the same one-line refusal."""
    text = "".join(f"{' ' * k}k{k}:\n" for k in range(5000)) + " " * 5000 + "1\n"
    assert "nested deeper than 100 levels" in _refused(text)


def test_a_recursive_alias_is_refused():
    """&a [*a] would make a list that contains itself."""
    assert _refused("a: &a [1, *a]") == (
        "f: YAML refused at line 1, column 11: the alias *a refers to a node that contains it "
        "(recursive aliases are not supported)"
    )


def test_merge_keys_merge_and_the_mappings_own_keys_win():
    """<<: *base copies base's keys; a key the mapping gives itself overrides the merged one."""
    data = parse_yaml("base: &b {x: 1, y: 2}\nm: {<<: *b, y: 3}\nn: {<<: [*b, {z: 4}]}", "f")
    assert data["m"] == {"x": 1, "y": 3} and data["n"] == {"x": 1, "y": 2, "z": 4}


def test_duplicate_keys_are_refused_beside_a_merge_key_and_as_two_merge_keys():
    """The duplicate-key check still sees the mapping's own keys, and '<<' given twice."""
    assert _refused("b: &b {x: 1}\nm: {<<: *b, y: 1, y: 2}") == (
        "f: malformed YAML at line 2, column 19: duplicate key 'y'"
    )
    assert _refused("m: {<<: {x: 1}, <<: {y: 2}}") == (
        "f: malformed YAML at line 1, column 17: duplicate key '<<'"
    )


def test_a_list_as_a_mapping_key_is_refused_not_a_type_error():
    """? [1] : 2 is valid YAML but no excit file has such keys."""
    assert _refused("? [1]\n: 2") == (
        "f: malformed YAML at line 1, column 3: a mapping key must be a single value"
    )


def test_a_date_is_text_and_a_tagged_timestamp_is_refused_in_one_line():
    """YAML 1.2 has no dates: 2024-13-45 is text, !!timestamp is refused, never a traceback."""
    assert parse_yaml("stamp: 2024-13-45", "f") == {"stamp": "2024-13-45"}
    assert _refused("stamp: !!timestamp 2024-13-45") == (
        "f: malformed YAML at line 1, column 8: a date or time (!!timestamp) is not a value "
        "excit reads"
    )


def test_a_tagged_hexadecimal_integer_keeps_its_sign():
    """!!int -0x1f is -31 (the 1.2 resolver reads plain 0x1f; an explicit tag may sign it)."""
    assert parse_yaml("a: !!int -0x1f\nb: !!int 0o17", "f") == {"a": -31, "b": 15}


def test_a_file_past_max_bytes_is_refused_before_parsing(tmp_path):
    """8 MiB + 1 byte is refused; the reader never reads more than that."""
    path = tmp_path / "big.yaml"
    path.write_text("#" * MAX_BYTES + "\n")
    with pytest.raises(ConfigError) as info:
        read_yaml(path)
    assert str(info.value) == (
        f"{path}: the file is larger than 8388608 bytes (8 MiB), the limit of excit's YAML reader"
    )


def test_quote_is_short_whatever_the_value():
    """A long string, a long list, a 400-digit integer, a deep structure: 60 characters."""
    shared = ["lol"] * 9
    for _ in range(30):  # 9^30 strings if walked in full
        shared = [shared] * 9
    for value in ("d" * 5000, list(range(10_000)), 10**400, shared):
        assert len(quote(value)) <= 60
    assert quote("deg") == "'deg'" and quote(1e-300) == "1e-300"
    assert quote("d" * 100) == "'" + "d" * 22 + "..." + "d" * 23 + "'"


def test_limits_accept_exponent_numbers_and_merge_keys(tmp_path):
    """velocity: 2.3e2 and a joint merged from a shared entry read as the plain file does."""
    path = tmp_path / "l.yaml"
    text = TABLE_I.replace("velocity: 230", "velocity: 2.3e2") + "  joint6: {<<: *wrist}\n"
    text = text.replace("joint4: {", "joint4: &wrist {")
    path.write_text(text)
    plain = tmp_path / "plain.yaml"
    plain.write_text(TABLE_I + JOINT6)
    _, merged = resolve_inputs("co605", None, path)
    _, reference = resolve_inputs("co605", None, plain)
    assert (merged.qd_max == reference.qd_max).all() and (merged.q_min == reference.q_min).all()


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))


@pytest.mark.parametrize(
    "text",
    [billion_laughs("position"), billion_laughs("units"), billion_laughs("fixed"), nested(50_000)],
    ids=["bomb-position", "bomb-units", "bomb-fixed", "nested-50000"],
)
def test_hostile_yaml_ends_in_one_line_within_bounded_time_and_memory(tmp_path, text):
    """As a process under a 1 GiB address-space limit: exit 2, one line, no traceback; the
    timeout only guards against a hang (the run takes about a second)."""
    limits = tmp_path / "l.yaml"
    limits.write_text(text)
    done = subprocess.run(
        [sys.executable, "-m", "excit_cli", "check", str(limits), "--limits", str(limits)],
        capture_output=True,
        text=True,
        timeout=20,
        preexec_fn=_limit_memory,
    )
    assert done.returncode == 2, done.stderr
    line = done.stderr.strip()
    assert "\n" not in line and line.startswith(f"error: {limits}: YAML refused at line ")
