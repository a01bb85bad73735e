"""``excit optimize`` on the command line. Thin: parse, call the library, print."""

from __future__ import annotations

import time
from pathlib import Path

import typer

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


def optimize(
    ctx: typer.Context,
    robot: opt.Robot = None,
    urdf: opt.Urdf = None,
    limits: opt.Limits = None,
    out: opt.Out = Path("excit-out"),
    seed: opt.Seed = 0,
    population: opt.Population = None,
    iterations: opt.Iterations = None,
    init_range: opt.InitRange = 3.0,
    optimizer: opt.Optimizer = "tlbo",
    evaluations: opt.Evaluations = None,
    harmonics: opt.OptimizeHarmonics = 4,
    period: opt.OptimizePeriod = 6.0,
    sample_period: opt.SamplePeriod = 0.008,
    output_period: opt.OutputPeriod = None,
    criterion: opt.Criterion = "cond",
    margin: opt.Margin = 0.0,
    cycles: opt.Cycles = 1,
    max_cond: opt.MaxCond = None,
    model: opt.Model = "body",
    payload_frame: opt.PayloadFrame = None,
    normalize_columns: opt.NormalizeColumns = False,
    time_budget: opt.TimeBudget = None,
    from_pose: opt.FromPose = None,
    dry_run_scale: opt.DryRunScale = None,
    hold: opt.Hold = None,
    processes: opt.Processes = None,
    plots: opt.Plots = True,
    config: opt.Config = None,
    json_out: opt.Json = False,
) -> None:
    """Optimise an excitation trajectory for the robot body or payload model."""
    options = dict(locals())
    from excit_cli.plots.process import plotter as plot_process

    started = time.perf_counter()
    # started before the heavy imports below: its matplotlib import runs alongside them
    with plot_process(plots) as plotter, reported():
        from excit_cli.commands.optimize import OptimizeRequest, run_optimize
        from excit_cli.excitation.problem import ExcitationSettings
        from excit_cli.excitation.search import search_settings

        got = settled(ctx, options, (*ROBOT_SETTINGS, "limits", "hold", "payload_frame"))
        search = search_settings(optimizer, population, iterations, evaluations, init_range)
        request = OptimizeRequest(
            robot=got["robot"],
            urdf=got["urdf"],
            limits=got["limits"],
            hold=got["hold"],
            out=out,
            seed=seed,
            settings=ExcitationSettings(
                harmonics=harmonics,
                period=period,
                sample_period=sample_period,
                criterion=criterion,
                margin=margin,
                model=model,
                payload_frame=got["payload_frame"],
                normalize_columns=normalize_columns,
            ),
            search=search,
            output_period=output_period,
            cycles=cycles,
            max_cond=max_cond,
            time_budget=time_budget,
            from_pose=from_pose,
            dry_run_scale=dry_run_scale,
            processes=processes,
            plots=plots,
        )
        label = search.chosen.label
        with views.tlbo_progress(err_console, label=label, shown=not json_out) as advance:
            events = ConsoleEvents(progress=advance)
            outcome = run_optimize(request, events, started=started, plotter=plotter)
    if json_out:
        print_json(outcome.document())
    else:
        out_console.print(*views.optimize_tables(outcome))
        out_console.print(views.written_to(outcome.files[0].parent), soft_wrap=True)
        err_console.print(views.next_steps(outcome, outcome.files[0].parent), soft_wrap=True)
    if outcome.gate_failed:
        err_console.print(
            f"[bold red]quality gate:[/] cond(H_b) = {outcome.result.cond:.4g} is above "
            f"--max-cond {max_cond:g} (files written to {out})",
            highlight=False,
        )
        raise typer.Exit(EXIT_QUALITY_GATE)
