"""``excit calibrate`` on the command line. Thin: parse, call the library, print."""

from __future__ import annotations

from pathlib import Path

import typer

from excit_cli import views
from excit_cli.cli import options as opt
from excit_cli.cli.console import out_console, print_json, reported, settled, warn

# Settings calibrate takes from --config and the --coefficients run record (inputs.settle):
# the robot, the payload frame and how the cell logs. Its model is always payload. A cell's
# torque_scale (a list, or its calibration file) is taken too, as the nominal gains: the fitted
# gains are k = c k0 with c fitted on torques read at k0: independent of a common scale of k0,
# moved by a per-joint k0 by a small fraction of their std (docs/design.md); a joint the data
# leave undetermined keeps the cell's gain instead of 1.
_CALIBRATE_SETTINGS = ("robot", "urdf", "payload_frame", "columns", "units", "torque_scale")


def calibrate(
    ctx: typer.Context,
    loaded: opt.Loaded,
    unloaded_log: opt.UnloadedRequired,
    payload_mass: opt.PayloadMassKnown,
    payload_com: opt.PayloadComKnown = None,
    robot: opt.Robot = None,
    urdf: opt.UrdfAlone = None,
    coefficients: opt.IdentifyCoefficients = None,
    period: opt.IdentifyPeriod = None,
    harmonics: opt.IdentifyHarmonics = 4,
    non_periodic: opt.NonPeriodic = False,
    cutoff: opt.Cutoff = None,
    payload_frame: opt.PayloadFrame = None,
    hold: opt.IdentifyHold = None,
    hold_tolerance: opt.HoldTolerance = None,
    out: opt.Out = Path("excit-calibrate"),
    units: opt.Units = "rad",
    columns: opt.Columns = None,
    torque_scale: opt.TorqueScale = None,
    start: opt.Start = None,
    end: opt.End = None,
    pair_tolerance: opt.PairTolerance = 0.01,
    unloaded_start: opt.UnloadedStart = None,
    unloaded_end: opt.UnloadedEnd = None,
    load_friction: opt.LoadFriction = True,
    friction_load: opt.FrictionLoad = None,
    offsets: opt.Offsets = False,
    max_com_distance: opt.MaxComDistance = None,
    plots: opt.Plots = True,
    config: opt.Config = None,
    json_out: opt.Json = False,
) -> None:
    """Estimate each drive's gain k (tau = k x logged value) from a payload of known mass."""
    options = dict(locals())
    from excit_cli.commands.calibrate import CalibrateRequest, run_calibrate
    from excit_cli.commands.identify import IdentifyRequest
    from excit_cli.files.plot_process import plotter as plot_process

    with plot_process(plots, "excit_cli.files.identify_plots") as plotter, reported():
        got = settled(ctx, options, _CALIBRATE_SETTINGS, coefficients)
        reading = IdentifyRequest(
            logs=(loaded,),
            robot=got["robot"],
            urdf=got["urdf"],
            model="payload",
            coefficients=coefficients,
            period=period,
            harmonics=harmonics,
            non_periodic=non_periodic,
            cutoff=cutoff,
            unloaded_logs=(unloaded_log,),
            payload_frame=got["payload_frame"],
            offsets=offsets,
            friction_load=friction_load,
            out=out,
            units=got["units"],
            columns=got["columns"],
            torque_scale=got["torque_scale"],
            start=start,
            end=end,
            hold=hold,
            hold_tolerance=hold_tolerance,
            pair_tolerance=pair_tolerance,
            unloaded_start=unloaded_start,
            unloaded_end=unloaded_end,
            load_friction=load_friction,
            plots=plots,
            config=config,
        )
        request = CalibrateRequest(
            reading=reading,
            payload_mass=payload_mass,
            payload_com=payload_com,
            offsets=offsets,
            max_com_distance=max_com_distance,
        )
        outcome = run_calibrate(request, plotter)
    for note in outcome.report["warnings"]:
        warn(note)
    if json_out:
        print_json(outcome.report)
        return
    out_console.print(views.gains_table(outcome.report))
    out_console.print(views.written_to(outcome.files[0].parent), soft_wrap=True)
