"""What every ``excit`` command shares on the command line: the two consoles, an error as one
line and its exit code, warnings and the commands' events, JSON on stdout, and the settings
taken from --config and the run record.

Exit codes (docs/exit-codes.md): 0 done; 1 internal error (a bug); 2 bad input (nothing written);
3 a quality gate missed (files written).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from excit_cli.errors import EXIT_INTERNAL, ExcitError
from excit_cli.events import Events
from excit_cli.signals_held import interrupt_reported

out_console = Console()
err_console = Console(stderr=True)

# Set by the root callback (--debug): an error also shows its traceback.
state = {"debug": False}

# Settings the commands take from --config and the run record (inputs.settle).
ROBOT_SETTINGS = ("robot", "urdf")


def _say(line: str) -> None:
    err_console.print(f"excit: {escape(line)}", highlight=False, soft_wrap=True)


def fail(exc: ExcitError) -> NoReturn:
    """Print an error as one line and exit with its code."""
    err_console.print(f"[bold red]error:[/] {escape(exc.message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(exc.exit_code)


@contextmanager
def reported() -> Iterator[None]:
    """A command's body: an :class:`ExcitError` ends in one line and its exit code (a bug's,
    exit 1, keeps its traceback); an interrupt in one line saying whether the outputs were
    complete (exit 130, :func:`~excit_cli.signals_held.interrupt_reported`)."""
    try:
        with interrupt_reported(_say):
            yield
    except ExcitError as exc:
        if exc.exit_code == EXIT_INTERNAL:
            raise  # a programming error: its traceback, exit 1
        if state["debug"]:
            err_console.print_exception()
        fail(exc)


def warn(note: str) -> None:
    """Print a warning on stderr."""
    err_console.print(f"[yellow]warning:[/] {escape(note)}", highlight=False, soft_wrap=True)


class ConsoleEvents(Events):
    """A command's events on the command line, the one implementation every command is given.

    Each warning is one line ``warning: TEXT`` on stderr (:func:`warn`); the stages and the
    progress go to the command's view of them (a transient bar of :mod:`excit_cli.cli.views`,
    benchmark's lines), and nowhere for a command that shows none.
    """

    def __init__(
        self,
        *,
        stage: Callable[[str], None] | None = None,
        progress: Callable[[int, int, str], None] | None = None,
    ) -> None:
        self._stage = stage
        self._progress = progress

    def warning(self, text: str) -> None:
        warn(text)

    def stage(self, name: str) -> None:
        if self._stage is not None:
            self._stage(name)

    def progress(self, done: int, total: int, detail: str) -> None:
        if self._progress is not None:
            self._progress(done, total, detail)


def print_json(doc: Any) -> None:
    """Print a document as indented JSON on stdout."""
    sys.stdout.write(json.dumps(doc, indent=2) + "\n")


def settled(
    ctx: typer.Context,
    options: dict[str, Any],
    wanted: tuple[str, ...],
    coefficients: Path | None = None,
) -> dict[str, Any]:
    """The options, those not given filled from --config and the run record (printed: which);
    an --out over an input or another command's files refused (commands/overwrite.py)."""
    from excit_cli.inputs import settle

    sources = {name: getattr(ctx.get_parameter_source(name), "name", None) for name in ctx.params}
    given = {name for name, source in sources.items() if source not in (None, "DEFAULT")}
    result = settle(options, given, wanted, options.get("config"), coefficients)
    if result.notes:
        err_console.print(f"settings {escape(result.notes)}", highlight=False, soft_wrap=True)
    for note in result.warnings:
        warn(note)
    from excit_cli.commands.overwrite import check_outputs

    check_outputs(ctx.info_name or "", result.options, ctx.command.params)
    return result.options
