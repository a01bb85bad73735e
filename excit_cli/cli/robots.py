"""``excit robots`` on the command line. Thin: parse, call the library, print."""

from __future__ import annotations

from excit_cli.cli import options as opt
from excit_cli.cli import views
from excit_cli.cli.console import out_console, print_json, reported


def robots(json_out: opt.Json = False) -> None:
    """List the robots --robot can name."""
    from excit_cli.files.resources import list_robots

    with reported():
        entries = list_robots()
    if json_out:
        print_json(views.robots_json(entries))
    else:
        out_console.print(views.robots_listing(entries), soft_wrap=True)
