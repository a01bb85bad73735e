"""Log columns: the --columns mapping, and where t, q, tau (qd, qdd) sit in a log's first line.

A header maps canonical names (``t``, ``q_<joint>``, ``tau_<joint>``, ``qd_<joint>``,
``qdd_<joint>``) to header names, or, when every value is a 0-based integer index, reads a file
without a header line.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Collection, Mapping
from pathlib import Path

from excit_cli.domain.logs import DERIVATIVES
from excit_cli.errors import LogError, SettingsError

_INDEX = re.compile(r"\d+")
# Headers longer than this are abbreviated in error messages to keep them on one line.
_SHOWN_HEADER = 12


# --columns: its text ``t=time,...``, or typed (a cell config's mapping)
ColumnsSpec = str | Mapping[str, str]


def parse_columns(text: ColumnsSpec) -> dict[str, str]:
    """Parse the command-line column mapping "t=time,q_joint1=pos1,tau_joint1=cur1".

    A mapping (a cell config's ``log.columns``, read by its reader) is taken as it is.

    Returns:
        canonical name -> file column (a header name, or a 0-based index as a string).

    Raises:
        SettingsError: for an empty text, an item that is not NAME=COLUMN, or a name given twice.
    """
    if not isinstance(text, str):
        return {str(name): str(column) for name, column in text.items()}
    example = "write NAME=COLUMN pairs separated by commas, e.g. t=time,q_joint1=pos1"
    if not text.strip():
        raise SettingsError(f"--columns: the mapping is empty; {example}")
    mapping: dict[str, str] = {}
    for item in text.split(","):
        key, sep, value = (part.strip() for part in item.partition("="))
        if not item.strip():
            raise SettingsError(f"--columns: empty item in '{text}' (doubled or trailing comma)")
        if not sep or not key or not value or "=" in value:
            raise SettingsError(f"--columns: '{item.strip()}' is not NAME=COLUMN; {example}")
        if key in mapping:
            raise SettingsError(f"--columns: '{key}' is mapped twice")
        mapping[key] = value
    return mapping


def _canonical(names: tuple[str, ...], prefix: str) -> list[str]:
    return [f"{prefix}_{name}" for name in names]


def resolve_columns(
    path: Path,
    header: list[str],
    first_line: int,
    names: tuple[str, ...],
    columns: Mapping[str, str] | None,
    held: Collection[str] = (),
) -> tuple[list[int], list[str], tuple[str, ...], bool, tuple[str, ...]]:
    """Column indices of t, q, tau (and qd, qdd when complete), in that order.

    Args:
        header: the fields of the first line (the header, or the first row of a headerless
            file), first_line its 1-based line number.
        held: joints held still: a log may have neither their q nor their tau column.

    Returns:
        indices, a label per index for messages, the derivative blocks found ("qd", "qdd"),
        whether the first row is a header, and the held joints without columns (left out of
        the indices: the groups hold the other joints, in order).
    """
    mapping = dict(columns or {})
    valid = {"t"}.union(*(_canonical(names, kind) for kind in ("q", "tau", *DERIVATIVES)))
    indices = _maps_indices(path, mapping, valid, names)
    fields = set(header)

    def logged(canonical: str) -> bool:
        return (
            canonical in mapping if indices else mapping.get(canonical, canonical).strip() in fields
        )

    absent = tuple(j for j in names if j in held and not (logged(f"q_{j}") or logged(f"tau_{j}")))
    names = tuple(j for j in names if j not in absent)
    required = ["t", *_canonical(names, "q"), *_canonical(names, "tau")]
    optional = {d: _canonical(names, d) for d in DERIVATIVES}
    if indices:
        return (*_resolve_indices(path, header, first_line, mapping, required, optional), absent)
    return (*_resolve_names(path, header, mapping, required, optional), absent)


def _maps_indices(
    path: Path, mapping: dict[str, str], valid: set[str], names: tuple[str, ...]
) -> bool:
    """Whether a --columns mapping (of valid names only) maps to 0-based column indices."""
    for key in mapping:
        if key not in valid:
            close = difflib.get_close_matches(key, sorted(valid), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise LogError(
                path,
                f"--columns maps unknown name '{key}'{hint}; valid names are t, q_<joint>, "
                f"tau_<joint>, qd_<joint>, qdd_<joint> for joints {', '.join(names)}",
            )
    is_index = [bool(_INDEX.fullmatch(v.strip())) for v in mapping.values()]
    if any(is_index) and not all(is_index):
        raise LogError(
            path,
            "--columns mixes header names and 0-based column indices; use names for a file "
            "with a header line, indices for a file without one",
        )
    return bool(mapping) and all(is_index)


def _resolve_names(
    path: Path,
    header: list[str],
    mapping: dict[str, str],
    required: list[str],
    optional: dict[str, list[str]],
) -> tuple[list[int], list[str], tuple[str, ...], bool]:
    """Column indices in a header line, from a mapping of canonical names to header names."""
    position: dict[str, int] = {}
    for i, field in enumerate(header):
        position.setdefault(field, i)

    def file_name(canonical: str) -> str:
        return mapping.get(canonical, canonical).strip()

    missing = [c for c in required if file_name(c) not in position]
    if missing:
        shown = [c if file_name(c) == c else f"'{file_name(c)}' (for {c})" for c in missing]
        listed = ", ".join(header[:_SHOWN_HEADER]) + (
            ", ..." if len(header) > _SHOWN_HEADER else ""
        )
        if _all_numbers(header):
            hint = (
                "the file seems to have no header line: map 0-based column indices with "
                "--columns t=0,q_<joint>=1,..."
            )
        else:
            hint = "name them so, or map other names with --columns (e.g. t=time,q_joint1=pos1)"
        raise LogError(
            path, f"missing column(s) {', '.join(shown)}; the header has {listed}; {hint}"
        )
    found = tuple(d for d in DERIVATIVES if all(file_name(c) in position for c in optional[d]))
    wanted = required + [c for d in found for c in optional[d]]
    for c in wanted:
        count = header.count(file_name(c))
        if count > 1:
            raise LogError(
                path,
                f"column '{file_name(c)}' appears {count} times in the header; rename the "
                "duplicates or map another column with --columns",
            )
    labels = [f"'{file_name(c)}'" for c in wanted]
    return [position[file_name(c)] for c in wanted], labels, found, True


def _resolve_indices(
    path: Path,
    first: list[str],
    first_line: int,
    mapping: dict[str, str],
    required: list[str],
    optional: dict[str, list[str]],
) -> tuple[list[int], list[str], tuple[str, ...], bool]:
    """Column indices of a headerless file, from a mapping of canonical names to indices."""
    missing = [c for c in required if c not in mapping]
    if missing:
        raise LogError(
            path,
            "a mapping to 0-based column indices (a file without header) must give every "
            f"required column; missing: {', '.join(missing)}",
        )
    found = tuple(d for d in DERIVATIVES if all(c in mapping for c in optional[d]))
    wanted = required + [c for d in found for c in optional[d]]
    width = len(first)
    for c in wanted:
        i = int(mapping[c])
        if i >= width:
            raise LogError(
                path,
                f"--columns maps {c} to column {i} but line {first_line} has {width} "
                f"columns (0-based indices 0..{width - 1})",
            )
    labels = [f"{int(mapping[c])} ({c})" for c in wanted]
    return [int(mapping[c]) for c in wanted], labels, found, False


def _all_numbers(fields: list[str]) -> bool:
    try:
        [float(f) for f in fields]
    except ValueError:
        return False
    return True
