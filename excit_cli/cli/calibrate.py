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
from excit_cli.cli.reading import (
    READING,
    SETUP,
    reading_options,
    run_setup,
    with_shared_options,
)

# Settings calibrate takes from --config and the --coefficients run record (inputs.settle):
# the robot, the payload frame and how the cell logs. Its model is always payload. A cell's
# torque_scale (a list, or its calibration file) is taken too, as the nominal gains: the fitted
# gains are k = c k0 with c fitted on torques read at k0: independent of a common scale of k0,
# moved by a per-joint k0 by a small fraction of their std (docs/design.md); a joint the data
# leave undetermined keeps the cell's gain instead of 1.
_CALIBRATE_SETTINGS = (*ROBOT_SETTINGS, "payload_frame", *CELL_LOG_OPTIONS)


@with_shared_options
def calibrate(
    ctx: typer.Context,
    loaded: opt.Loaded,
    unloaded_log: opt.UnloadedRequired,
    payload_mass: opt.PayloadMassKnown,
    payload_com: opt.PayloadComKnown = None,
    setup: Mapping[str, Any] = SETUP,
    reading: Mapping[str, Any] = READING,
    out: opt.Out = Path("excit-calibrate"),
    offsets: opt.Offsets = False,
    max_com_distance: opt.MaxComDistance = None,
    json_out: opt.Json = False,
) -> None:
    """Estimate each drive's gain k (tau = k x logged value) from a payload of known mass."""
    options = {**locals(), **reading, **setup}
    from excit_cli.commands.calibrate import CalibrateRequest, run_calibrate
    from excit_cli.plots.process import plotter as plot_process

    with plot_process(setup["plots"], "excit_cli.plots.identify") as plotter, reported():
        got = settled(ctx, options, _CALIBRATE_SETTINGS, setup["coefficients"])
        request = CalibrateRequest(
            loaded=loaded,
            unloaded_log=unloaded_log,
            payload_mass=payload_mass,
            payload_com=payload_com,
            reading=reading_options(got),
            setup=run_setup(got),
            offsets=offsets,
            max_com_distance=max_com_distance,
            out=out,
        )
        outcome = run_calibrate(request, ConsoleEvents(), plotter=plotter)
    if json_out:
        print_json(outcome.document())
        return
    out_console.print(views.gains_table(outcome))
    out_console.print(views.written_to(outcome.files[0].parent), soft_wrap=True)
