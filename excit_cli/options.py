"""Numbers given on the command line: one policy for every option that takes them.

Comma-separated lists (``--from-pose``, ``--payload-com``, ``--payload-inertia``,
``--torque-scale``, ``--hold`` and its values, ``--methods``) refuse empty items (a doubled
or trailing comma is a typo, not a missing value) and values that are not finite numbers;
every message names the option and the item. Seeds are checked here too, and the names a
file puts into option text (:func:`option_name`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from excit_cli.errors import SettingsError
from excit_cli.files.yamlio import quote

MAX_SEED = 2**32 - 1


def option_name(value: object) -> str:
    """Why ``value`` cannot be a name inside an option's text ('' if it can).

    A cell config's ``hold`` and ``columns`` and a run record's ``hold`` become ``--hold`` and
    ``--columns`` texts, ``name=value`` items separated by commas: a name holding ',' or '='
    would be read as several items (``joint1=82,joint2`` as two holds). A line break or
    another control character would split a message or a CSV header; spaces at either end
    would be stripped.
    """
    if not isinstance(value, str) or not value.strip():
        return "expected a non-empty text"
    if any(c in ",=" for c in value):
        return "',' and '=' separate the option's items"
    if not value.isprintable():
        return "it holds a line break or another control character"
    if value != value.strip():
        return "it starts or ends with a space"
    return ""


def parse_number(text: str, option: str, label: str) -> float:
    """One finite number of an option; ``label`` names the item in messages (a joint, 'x').

    Raises:
        SettingsError: empty, not a number, or not finite (nan, inf).
    """
    item = text.strip()
    if not item:
        raise SettingsError(f"{option}: {label} is empty")
    try:
        value = float(item)
    except ValueError:
        raise SettingsError(f"{option}: {label} = {quote(item)} is not a number") from None
    if not math.isfinite(value):
        raise SettingsError(f"{option}: {label} = {item} is not a finite number")
    return value


def empty_item(option: str, label: str) -> SettingsError:
    """The one refusal of an empty item in a comma-separated option."""
    return SettingsError(f"{option}: {label} is empty (a doubled or trailing comma?)")


def _label(k: int, names: Sequence[str] | None) -> str:
    return names[k] if names is not None and k < len(names) else f"item {k + 1}"


def split_items(text: str, option: str, names: Sequence[str] | None = None) -> list[str]:
    """``a,b,...`` to its items, stripped; ``names`` say what each item is, for the messages.

    Raises:
        SettingsError: an empty item (the first one, by its name or position).
    """
    items = [item.strip() for item in text.split(",")]
    for k, item in enumerate(items):
        if not item:
            raise empty_item(option, _label(k, names))
    return items


def parse_numbers(
    text: str, option: str, count: int | None = None, names: Sequence[str] | None = None
) -> list[float]:
    """``v1,v2,...`` to finite numbers.

    Args:
        count: how many numbers are expected (None: any number, at least one).
        names: what each item is (joints, 'x', 'y', 'z'), for the messages.

    Raises:
        SettingsError: a wrong count, an empty item, or an item that is not a finite number.
    """
    items = split_items(text, option, names)
    if count is not None and len(items) != count:
        listed = f" ({', '.join(names)})" if names else ""
        raise SettingsError(f"{option}: expected {count} numbers{listed}, got {len(items)}")
    return [parse_number(item, option, _label(k, names)) for k, item in enumerate(items)]


def check_seed(seed: int, option: str = "--seed") -> int:
    """A seed numpy takes, in the documented range 0..2^32 - 1.

    Raises:
        SettingsError: outside the range.
    """
    if not 0 <= seed <= MAX_SEED:
        raise SettingsError(f"{option} must be in 0..{MAX_SEED} (2^32 - 1), got {seed}")
    return seed
