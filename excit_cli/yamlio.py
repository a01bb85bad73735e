"""YAML reading with the errors a user can act on (duplicate keys, syntax, file access).

Every excit YAML file is read by :func:`read_yaml`, which bounds the work a hostile file can
cause before anything formats or walks the data: at most :data:`MAX_BYTES` bytes, nesting at
most :data:`MAX_DEPTH` levels deep and at most :data:`MAX_NODES` nodes once aliases are
expanded (a "billion laughs" bomb is refused while it is read). Numbers follow the YAML 1.2
core schema (``2.3e2`` and ``1e-3`` are numbers, ``0o17`` and ``0x1f`` integers, ``012``
is twelve), not PyYAML's YAML 1.1 rules; an integer past the float range (about 1.8e308)
is refused as it is read. Merge keys (``<<: *base``) are supported: the
mapping's own keys override the merged ones, and a key given twice is still an error.
:func:`quote` is the one way a config error shows a value the user wrote.
"""

from __future__ import annotations

import math
import re
import reprlib
import sys
from pathlib import Path
from typing import Any

import yaml
from yaml.constructor import ConstructorError
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from excit_cli.errors import ConfigError
from excit_cli.regular import require_regular

MAX_BYTES = 8 * 1024 * 1024
MAX_DEPTH = 100
MAX_NODES = 100_000
MAX_INT_DIGITS = 1000  # Python refuses to read integers past 4300 digits; none is a bound
# Every number excit reads ends up a float: an integer past the float range (309 digits) would
# be an OverflowError wherever it is converted, so it is refused here, once, for every file.
MAX_NUMBER = sys.float_info.max

_INT_TAG = "tag:yaml.org,2002:int"
_FLOAT_TAG = "tag:yaml.org,2002:float"
_MERGE_TAG = "tag:yaml.org,2002:merge"
_TIMESTAMP_TAG = "tag:yaml.org,2002:timestamp"
# YAML 1.2 core schema (https://yaml.org/spec/1.2.2/#1032-tag-resolution)
_INT_12 = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT_12 = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxdict, _REPR.maxlist, _REPR.maxtuple = 2, 4, 6, 6
_REPR.maxstring, _REPR.maxlong, _REPR.maxother = 50, 40, 50


def quote(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to at most ``limit`` characters, for error messages.

    Bounded work whatever the value (reprlib stops at a few levels and items), so a message
    never formats a whole hostile document.
    """
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def is_number(value: Any) -> bool:
    """Whether a YAML value is a finite number within float range: not a boolean, and not a
    text such as '0.5' (float() and numpy would read it as a number)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an integer past float's range
        return False


class _BudgetError(yaml.YAMLError):
    """A document past one of the reader's limits (not a syntax error)."""

    def __init__(self, problem: str, node_or_mark: Any) -> None:
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = getattr(node_or_mark, "start_mark", node_or_mark)


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader with duplicate-key checks, YAML 1.2 numbers and the limits above."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._expanded = 0  # nodes of the document once every alias is expanded
        self._sizes: dict[int, int] = {}  # id(node) -> its expanded node count

    def compose_node(self, parent: Node | None, index: Any) -> Node:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            target = self.anchors.get(event.anchor)
            if target is not None and id(target) not in self._sizes:
                raise _BudgetError(
                    f"the alias *{event.anchor} refers to a node that contains it "
                    "(recursive aliases are not supported)",
                    event,
                )
            node = super().compose_node(parent, index)
            assert node is not None  # an alias always names a node
            self._count(self._sizes[id(node)], event)  # at the alias, not its anchor
            return node
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _BudgetError(
                f"nested deeper than {MAX_DEPTH} levels (the limit of excit's YAML reader)",
                self.peek_event(),
            )
        self._count(1, self.peek_event())
        node = super().compose_node(parent, index)
        assert node is not None  # PyYAML returns None only at the end of the stream
        self._depth -= 1
        self._sizes[id(node)] = 1 + sum([self._sizes[id(child)] for child in _children(node)])
        return node

    def _count(self, nodes: int, where: Any) -> None:
        self._expanded += nodes
        if self._expanded > MAX_NODES:
            raise _BudgetError(
                f"more than {MAX_NODES} nodes once aliases are expanded (the limit of excit's "
                "YAML reader)",
                where,
            )


def _children(node: Node) -> list[Node]:
    if isinstance(node, SequenceNode):
        return list(node.value)
    if isinstance(node, MappingNode):
        return [part for pair in node.value for part in pair]
    return []


def _construct_mapping(loader: _StrictLoader, node: MappingNode, deep: bool = False) -> Any:
    """A mapping whose keys are single values, each given once (PyYAML keeps the last)."""
    seen: set[Any] = set()
    for key_node, _ in node.value:
        if not isinstance(key_node, ScalarNode):
            raise ConstructorError(
                None, None, "a mapping key must be a single value", key_node.start_mark
            )
        key = "<<" if key_node.tag == _MERGE_TAG else loader.construct_object(key_node)
        if key in seen:
            raise ConstructorError(None, None, f"duplicate key {quote(key)}", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


def _construct_int(loader: _StrictLoader, node: ScalarNode) -> int:
    text = str(loader.construct_scalar(node))
    digits = text.lstrip("+-")
    out_of_range = _BudgetError(
        f"an integer of {len(digits)} digits is out of range (numbers excit reads are at most "
        f"{MAX_NUMBER:.4g} in size)",
        node,
    )
    if len(digits) > MAX_INT_DIGITS:
        raise out_of_range
    try:
        if digits.startswith(("0o", "0x")):
            sign = -1 if text.startswith("-") else 1  # only an explicit !!int carries one
            value = sign * int(digits[2:], 8 if digits[1] == "o" else 16)
        else:
            value = int(text, 10)
    except ValueError:
        raise ConstructorError(
            None, None, f"{quote(text)} is not an integer", node.start_mark
        ) from None
    if abs(value) > MAX_NUMBER:  # int against float: compared exactly
        raise out_of_range
    return value


def _construct_float(loader: _StrictLoader, node: ScalarNode) -> float:
    text = str(loader.construct_scalar(node))
    special = {".inf": float("inf"), "+.inf": float("inf"), "-.inf": float("-inf")}
    if text.lower() in special or text.lower() == ".nan":
        return special.get(text.lower(), float("nan"))
    try:
        return float(text)
    except ValueError:
        raise ConstructorError(
            None, None, f"{quote(text)} is not a number", node.start_mark
        ) from None


def _refuse_timestamp(loader: _StrictLoader, node: ScalarNode) -> Any:
    raise ConstructorError(
        None, None, "a date or time (!!timestamp) is not a value excit reads", node.start_mark
    )


# YAML 1.1 numbers and timestamps out (YAML 1.2's core schema has no dates: `2024-13-45` is
# text, not a crash in the date constructor), YAML 1.2 core numbers in (ints first: every int
# also matches the float pattern); PyYAML copies the class's resolver table on the first add.
_OURS = (_INT_12, _FLOAT_12)
_StrictLoader.add_implicit_resolver(_INT_TAG, _INT_12, list("-+0123456789"))
_StrictLoader.add_implicit_resolver(_FLOAT_TAG, _FLOAT_12, list("-+0123456789."))
_StrictLoader.yaml_implicit_resolvers = {
    first: [
        r
        for r in resolvers
        if r[0] != _TIMESTAMP_TAG and (r[0] not in (_INT_TAG, _FLOAT_TAG) or r[1] in _OURS)
    ]
    for first, resolvers in _StrictLoader.yaml_implicit_resolvers.items()
}
_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_StrictLoader.add_constructor(_INT_TAG, _construct_int)
_StrictLoader.add_constructor(_FLOAT_TAG, _construct_float)
_StrictLoader.add_constructor(_TIMESTAMP_TAG, _refuse_timestamp)


def parse_yaml(text: str, where: Any) -> Any:
    """Parse YAML text strictly, within the reader's limits.

    Raises:
        ConfigError: malformed text, a duplicate key, or a document past a limit.
    """
    try:
        return yaml.load(text, Loader=_StrictLoader)
    except RecursionError:  # every path that nests is bounded above; this is a last guard
        raise ConfigError(where, "YAML refused: nested too deeply") from None
    except (ValueError, TypeError, OverflowError) as exc:  # a constructor's own error (!!binary)
        raise ConfigError(where, f"malformed YAML: {quote(str(exc))}") from exc
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        kind = "YAML refused" if isinstance(exc, _BudgetError) else "malformed YAML"
        raise ConfigError(where, f"{kind}{at}: {problem}") from exc


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file strictly (see the module docstring for its limits).

    Raises:
        ConfigError: the file is missing, not a regular file (a FIFO), unreadable, too large,
            malformed, has a duplicate key, or is past the nesting or node limit.
    """
    path = Path(path)
    require_regular(path, ConfigError)
    try:
        with path.open("rb") as stream:
            raw = stream.read(MAX_BYTES + 1)
    except FileNotFoundError as exc:
        raise ConfigError(path, "no such file") from exc
    except OSError as exc:
        raise ConfigError(path, f"cannot read the file ({exc})") from exc
    if len(raw) > MAX_BYTES:
        raise ConfigError(
            path,
            f"the file is larger than {MAX_BYTES} bytes (8 MiB), the limit of excit's YAML reader",
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(path, f"cannot read the file ({exc})") from exc
    return parse_yaml(text, path)
