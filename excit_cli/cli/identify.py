"""``excit identify`` on the command line. Thin: parse, call the library, print."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import typer

from excit_cli.choices import CELL_LOG_OPTIONS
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
from excit_cli.cli.reading import (
    READING,
    SETUP,
    reading_options,
    run_setup,
    with_shared_options,
)
from excit_cli.errors import EXIT_QUALITY_GATE


@with_shared_options
def identify(
    ctx: typer.Context,
    logs: opt.Logs,
    setup: Mapping[str, Any] = SETUP,
    model: opt.Model = "body",
    reading: Mapping[str, Any] = READING,
    slow_rows: opt.SlowRows = None,
    validate: opt.Validate = None,
    unloaded_log: opt.UnloadedLog = None,
    body_parameters: opt.BodyParameters = None,
    drives: opt.Drives = None,
    estimator: opt.Estimator = "lmi",
    offsets: opt.Offsets = True,
    friction: opt.Friction = "symmetric",
    prior_weight: opt.PriorWeight = 1e-3,
    max_eps_r: opt.MaxEpsR = None,
    out: opt.Out = Path("excit-identify"),
    json_out: opt.Json = False,
) -> None:
    """Identify body or payload parameters from logged joint data."""
    options = {**locals(), **reading, **setup}
    from excit_cli.plots.process import plotter as plot_process

    unloaded = tuple(unloaded_log or ())
    with plot_process(setup["plots"], "excit_cli.plots.identify") as plotter, reported():
        from excit_cli.commands.identify import IdentifyRequest, run_identify

        wanted = (*ROBOT_SETTINGS, "model", "drives", "payload_frame", *CELL_LOG_OPTIONS)
        got = settled(ctx, options, wanted, setup["coefficients"])
        request = IdentifyRequest(
            logs=tuple(logs),
            setup=run_setup(got),
            model=got["model"],
            slow_rows=slow_rows,
            validate=validate,
            unloaded_logs=unloaded,
            body_parameters=body_parameters,
            drives=got["drives"],
            estimator=estimator,
            offsets=offsets,
            friction=friction,
            out=out,
            reading=reading_options(got),
            prior_weight=prior_weight,
            max_eps_r=max_eps_r,
        )
        steps = len(logs) + len(unloaded) + (validate is not None) + 2  # reading each, solve, write
        with views.stage_progress(err_console, steps, not json_out) as stage:
            outcome = run_identify(request, ConsoleEvents(stage=stage), plotter=plotter)
    if json_out:
        print_json(outcome.document())
    else:
        if outcome.payload is not None:
            out_console.print(views.payload_table(outcome.payload))
        elif outcome.body is not None:
            out_console.print(views.base_table(outcome.body))
            note = views.prior_note(outcome.body, outcome.scores.joints)
            if note is not None:
                out_console.print(note, soft_wrap=True)
        out_console.print(views.identification_summary(outcome))
        out_console.print(views.written_to(outcome.files[0].parent), soft_wrap=True)
    if outcome.gate_failed:
        from excit_cli.identification.gates import worst_eps_r

        worst = worst_eps_r(outcome.quality)
        shown = "unknown" if worst is None else f"{worst:.4g}"
        err_console.print(
            f"[bold red]quality gate:[/] eps_r = {shown} is above "
            f"--max-eps-r {max_eps_r:g} (files written to {out})",
            highlight=False,
        )
        raise typer.Exit(EXIT_QUALITY_GATE)
