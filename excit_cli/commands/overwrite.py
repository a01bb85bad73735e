"""No output over an input, nor over another command's output set (issue 26, item 7).

Checked before any work, from the paths alone (symlinks resolved, hard links compared with
``samefile``). The paths a command may replace are its *output set*: the file ``--out`` names
(simulate, export; the bag folder of ``export --format ros2-bag``), or the files of its kind in
the ``--out`` folder (optimize, identify, calibrate: the atomic switch of
:mod:`excit_cli.files.outfolder` replaces those and leaves every other file alone).

1. No path of the set is an input, contains one (a folder) or lies inside one (a bag folder
   given as a log, say).
2. A folder holds the set of the command its ``report.json`` names by its schema; a path of
   the set that exists there and belongs to that other command's set is refused: an identify
   run into an optimize folder would replace its report.json, an export to ``X/trajectory.csv``
   the optimised trajectory. A rerun of the same command replaces its own set, as before.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from excit_cli.errors import OutputError

# report.json's schema -> the command whose output set the folder holds
OWNERS = {
    "excit.report/1": "optimize",
    "excit.identify-report/1": "identify",
    "excit.calibrate-report/1": "calibrate",
}
# A report.json larger than this is no report of ours (read only to learn its schema).
_REPORT_MAX_BYTES = 50_000_000


def _real(path: Path) -> Path:
    return Path(os.path.realpath(path))


def _relation(output: Path, given: Path) -> str | None:
    """How an output path overlaps an input path: 'is', 'contains', 'is inside', or None."""
    out, inp = _real(output), _real(given)
    if out == inp:
        return "is"
    try:
        if output.exists() and given.exists() and os.path.samefile(output, given):
            return "is"  # a hard link
    except OSError:
        pass
    if inp.is_relative_to(out):
        return "contains"
    if out.is_relative_to(inp):
        return "is inside"
    return None


def refuse_inputs(out: Path, outputs: Sequence[Path], inputs: Iterable[tuple[str, Path]]) -> None:
    """Rule 1: refuse an output set that overlaps an input.

    Args:
        out: the ``--out`` path as given.
        outputs: the paths the command may replace (``[out]`` for a file).
        inputs: (option, path) of every file or folder the command reads.

    Raises:
        OutputError: naming the input and its option.
    """
    for option, given in inputs:
        for output in outputs:
            relation = _relation(output, given)
            if relation is None:
                continue
            what = f"--out {out}" if output == out else f"--out {out}: its {output.name}"
            raise OutputError(
                f"{what} {relation} the input {given} ({option}); an output never goes over "
                "an input: choose another --out"
            )


def folder_owner(folder: Path) -> str | None:
    """The command whose output set ``folder`` holds (its report.json's schema), or None."""
    report = folder / "report.json"
    try:
        if not report.is_file() or report.stat().st_size > _REPORT_MAX_BYTES:
            return None
        schema = json.loads(report.read_text(encoding="utf-8")).get("schema")
    except (OSError, ValueError, AttributeError):
        return None
    return OWNERS.get(schema) if isinstance(schema, str) else None


def refuse_foreign(
    command: str, out: Path, outputs: Sequence[Path], output_set: Callable[[str], tuple[str, ...]]
) -> None:
    """Rule 2: refuse replacing a file of another command's output set.

    Args:
        command: this command's name.
        outputs: the paths it may replace.
        output_set: a command's name -> the file names of its set.

    Raises:
        OutputError: naming the file, the folder and the command that wrote it.
    """
    for output in outputs:
        if not (output.exists() or output.is_symlink()):
            continue
        owner = folder_owner(output.parent)
        if owner is not None and owner != command and output.name in output_set(owner):
            raise OutputError(
                f"--out {out}: {output} belongs to the excit {owner} run in {output.parent} "
                f"(its report.json); excit {command} does not write over another command's "
                "files: choose another --out"
            )


# Options whose text may name a file: a calibration file as --torque-scale, and the files a
# cell config or a run record gives as text (a shipped name such as co605_body is no path).
_TEXT_FILES = ("torque_scale", "urdf", "limits", "drives", "body_parameters", "coefficients")


def output_set(command: str) -> tuple[str, ...] | None:
    """The file names a folder command may replace in ``--out``; None: ``--out`` is the file."""
    if command == "optimize":
        from excit_cli.commands.optimize import OPTIONAL_FILES, OUTPUT_FILES

        return OUTPUT_FILES + OPTIONAL_FILES
    if command == "identify":
        from excit_cli.commands.identify import IDENTIFY_FILES

        return IDENTIFY_FILES
    if command == "calibrate":
        from excit_cli.commands.calibrate import CALIBRATE_FILES

        return CALIBRATE_FILES
    return None


def check_outputs(command: str, options: dict[str, object], params: Sequence[Any]) -> None:
    """Rules 1 and 2 for a command's options (its inputs: every path among them but --out).

    Args:
        command: the command's name ('optimize', 'export'...).
        options: its options by name, settled (the files a cell config or run record named).
        params: the command's click parameters, for how the command line spells each option
            ('--urdf', 'COEFFICIENTS').

    Raises:
        OutputError: an output over an input, or over another command's files.
    """
    out = options.get("out")
    if not isinstance(out, Path):
        return
    labels = {
        p.name: p.opts[0] if p.param_type_name == "option" else (p.metavar or p.name.upper())
        for p in params
        if p.name is not None
    }
    names = output_set(command)
    outputs = [out] if names is None else [out / name for name in names]
    inputs: list[tuple[str, Path]] = []
    for key, value in options.items():
        values = value if isinstance(value, (list, tuple)) else [value]
        for item in values:
            if isinstance(item, str) and key in _TEXT_FILES and Path(item).exists():
                item = Path(item)
            if isinstance(item, Path) and key != "out":
                inputs.append((labels.get(key, key), item))
    refuse_inputs(out, outputs, inputs)
    refuse_foreign(command, out, outputs, lambda owner: output_set(owner) or ())
