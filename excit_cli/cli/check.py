"""``excit check`` on the command line. Thin: parse, call the library, print."""

from __future__ import annotations

import typer
from rich.markup import escape

from excit_cli.cli import options as opt
from excit_cli.cli import views
from excit_cli.cli.console import (
    ROBOT_SETTINGS,
    ConsoleEvents,
    err_console,
    out_console,
    print_json,
    reported,
    settled,
)
from excit_cli.errors import EXIT_QUALITY_GATE


def check(
    ctx: typer.Context,
    trajectory: opt.Trajectory,
    limits: opt.CheckLimits = None,
    robot: opt.Robot = None,
    urdf: opt.UrdfRecorded = None,
    hold: opt.Hold = None,
    config: opt.Config = None,
    json_out: opt.Json = False,
) -> None:
    """Check a trajectory's margins against a limits file (exit 3 on any violation)."""
    options = dict(locals())
    from excit_cli.commands.check import CheckRequest, run_check

    with reported():
        record = trajectory if trajectory.suffix.lower() in (".yaml", ".yml") else None
        got = settled(ctx, options, (*ROBOT_SETTINGS, "limits", "hold", "model"), record)
        request = CheckRequest(
            trajectory=trajectory,
            robot=got["robot"],
            urdf=got["urdf"],
            limits=got["limits"],
            model=got.get("model") or "body",  # not an option: a run record's, if any
            hold=got["hold"],
        )
        outcome = run_check(request, ConsoleEvents())
    result, joint_limits = outcome.result, outcome.limits
    if json_out:
        print_json(outcome.document())
    else:
        how = "continuous time" if result.continuous else "at the file's samples only"
        title = f"Margins of {trajectory.name} ({how})"
        out_console.print(views.margins_table(result.margins, joint_limits, title))
        for line in result.violations():
            err_console.print(f"[red]violation:[/] {escape(line)}", highlight=False)
        n = len(result.violations())
        out_console.print("OK: every margin is non-negative" if result.ok else f"{n} violation(s)")
    if not result.ok:
        raise typer.Exit(EXIT_QUALITY_GATE)
