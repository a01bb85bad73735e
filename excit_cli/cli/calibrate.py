"""``excit calibrate`` on the command line. Thin: parse, call the library, print."""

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
    out_console,
    print_json,
    reported,
    settled,
)
from excit_cli.cli.reading import READING, reading_options, with_reading_options

# Settings calibrate takes from --config and the --coefficients run record (inputs.settle):
# the robot, the payload frame and how the cell logs. Its model is always payload. A cell's
# torque_scale (a list, or its calibration file) is taken too, as the nominal gains: the fitted
# gains are k = c k0 with c fitted on torques read at k0: independent of a common scale of k0,
# moved by a per-joint k0 by a small fraction of their std (docs/design.md); a joint the data
# leave undetermined keeps the cell's gain instead of 1.
_CALIBRATE_SETTINGS = (*ROBOT_SETTINGS, "payload_frame", *CELL_LOG_OPTIONS)


@with_reading_options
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
    reading: Mapping[str, Any] = READING,
    payload_frame: opt.PayloadFrame = None,
    hold: opt.IdentifyHold = None,
    hold_tolerance: opt.HoldTolerance = None,
    out: opt.Out = Path("excit-calibrate"),
    pair_tolerance: opt.PairTolerance = 0.01,
    load_friction: opt.LoadFriction = True,
    friction_load: opt.FrictionLoad = None,
    offsets: opt.Offsets = False,
    max_com_distance: opt.MaxComDistance = None,
    plots: opt.Plots = True,
    config: opt.Config = None,
    json_out: opt.Json = False,
) -> None:
    """Estimate each drive's gain k (tau = k x logged value) from a payload of known mass."""
    options = {**locals(), **reading}
    from excit_cli.commands.calibrate import CalibrateRequest, run_calibrate
    from excit_cli.plots.process import plotter as plot_process

    with plot_process(plots, "excit_cli.plots.identify") as plotter, reported():
        got = settled(ctx, options, _CALIBRATE_SETTINGS, coefficients)
        request = CalibrateRequest(
            loaded=loaded,
            unloaded_log=unloaded_log,
            payload_mass=payload_mass,
            payload_com=payload_com,
            reading=reading_options(got),
            robot=got["robot"],
            urdf=got["urdf"],
            coefficients=coefficients,
            period=period,
            harmonics=harmonics,
            payload_frame=got["payload_frame"],
            hold=hold,
            hold_tolerance=hold_tolerance,
            pair_tolerance=pair_tolerance,
            load_friction=load_friction,
            friction_load=friction_load,
            offsets=offsets,
            max_com_distance=max_com_distance,
            out=out,
            plots=plots,
            config=config,
        )
        outcome = run_calibrate(request, ConsoleEvents(), plotter=plotter)
    if json_out:
        print_json(outcome.document())
        return
    out_console.print(views.gains_table(outcome))
    out_console.print(views.written_to(outcome.files[0].parent), soft_wrap=True)
