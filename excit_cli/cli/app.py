"""The ``excit`` command line: the Typer app, its commands (one module each in this package)
registered in the order ``excit --help`` lists them, and :func:`main`.

Exit codes (docs/exit-codes.md): 0 done; 1 internal error (a bug); 2 bad input (nothing written);
3 a quality gate missed (files written).
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer
from rich.markup import escape

from excit_cli import signals_held
from excit_cli.cli.benchmark import benchmark
from excit_cli.cli.calibrate import calibrate
from excit_cli.cli.check import check
from excit_cli.cli.console import err_console, out_console, state
from excit_cli.cli.export import export
from excit_cli.cli.identify import identify
from excit_cli.cli.optimize import optimize
from excit_cli.cli.robots import robots
from excit_cli.cli.simulate import simulate
from excit_cli.errors import EXIT_INTERNAL, ExcitError

app = typer.Typer(
    name="excit",
    help="Optimal, feasible-by-construction excitation trajectories for robot identification.",
    add_completion=False,
    rich_markup_mode=None,
    no_args_is_help=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        from excit_cli.version import __version__

        out_console.print(f"excit {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Show the version."),
    ] = False,
    debug: Annotated[
        bool, typer.Option("--debug", help="Show the traceback of an error, too.")
    ] = False,
) -> None:
    """excit: excitation trajectories and dynamic identification for robot arms."""
    state["debug"] = debug


app.command(short_help="Optimise an excitation trajectory (body or payload model).")(optimize)
app.command(short_help="Write a synthetic robot log (RNEA + drives + noise).")(simulate)
app.command()(identify)
app.command(short_help="Check a trajectory's margins against limits (exit 3 if missed).")(check)
app.command(short_help="Drive gains from one known weight (loaded + unloaded run).")(calibrate)
app.command(short_help="Write a trajectory for a controller: ROS 2 YAML or bag, URScript.")(export)
app.command(short_help="Reproduce the paper's comparison (Tables III, XI, XIV).")(benchmark)
app.command()(robots)


def main() -> None:
    """The command line (after :mod:`excit_cli.__main__`): usage errors end in one line, exit 2.

    SIGTERM ends a run the way Ctrl-C (SIGINT) does: staging folders removed, nothing written.
    """
    signals_held.install()  # a signal is recorded: one whose raise is dropped still counts
    try:  # typer vendors click in recent releases
        from typer._click.exceptions import ClickException
    except ImportError:  # pragma: no cover - older typer uses click itself
        from click.exceptions import ClickException  # type: ignore[no-redef, assignment, unused-ignore]
    try:
        code = app(standalone_mode=False)
    except ClickException as exc:
        err_console.print(
            f"[bold red]error:[/] {escape(exc.format_message())}", highlight=False, soft_wrap=True
        )
        sys.exit(exc.exit_code)
    except typer.Abort:
        sys.exit(1)
    except ExcitError as exc:  # raised outside a command body (e.g. in a callback)
        if exc.exit_code == EXIT_INTERNAL:
            raise  # a programming error: its traceback, exit 1
        err_console.print(f"[bold red]error:[/] {escape(exc.message)}", highlight=False)
        sys.exit(exc.exit_code)
    line = signals_held.unsaid_interrupt() if code == signals_held.EXIT_INTERRUPTED else ""
    if line:  # the interrupt came after the command's body, as it printed its tables
        err_console.print(f"excit: {escape(line)}", highlight=False, soft_wrap=True)
    sys.exit(code if isinstance(code, int) else 0)
