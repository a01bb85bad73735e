"""``excit export`` on the command line. Thin: parse, call the library, print."""

from __future__ import annotations

import typer

from excit_cli.cli import options as opt
from excit_cli.cli.console import ConsoleEvents, out_console, reported, settled

# Settings export takes from --config and its coefficients' run record (inputs.settle): the
# robot's, as check, and what optimize made its moves and CSVs with
_EXPORT_SETTINGS = (
    "robot",
    "urdf",
    "limits",
    "hold",
    "model",
    "margin",
    "from_pose",
    "cycles",
    "output_period",
)


def export(
    ctx: typer.Context,
    coefficients: opt.ExportCoefficients,
    format: opt.ExportFormat,
    out: opt.ExportOut,
    robot: opt.Robot = None,
    urdf: opt.UrdfRecorded = None,
    limits: opt.Limits = None,
    model: opt.Model = "body",
    hold: opt.Hold = None,
    from_pose: opt.FromPose = None,
    margin: opt.Margin = 0.0,
    output_period: opt.ExportPeriod = None,
    cycles: opt.Cycles = 1,
    topic: opt.BagTopic = None,
    storage: opt.Storage = "sqlite3",
    lookahead_time: opt.Lookahead = 0.1,
    gain: opt.Gain = 300.0,
    config: opt.Config = None,
) -> None:
    """Write a coefficients.yaml as a JointTrajectory (YAML or bag) or a URScript program."""
    options = dict(locals())
    from excit_cli.commands.export import ExportRequest, run_export

    with reported():
        got = settled(ctx, options, _EXPORT_SETTINGS, coefficients)
        request = ExportRequest(
            coefficients=coefficients,
            format=format,
            out=out,
            robot=got["robot"],
            urdf=got["urdf"],
            limits=got["limits"],
            model=got["model"],
            hold=got["hold"],
            from_pose=got["from_pose"],
            margin=got["margin"],
            output_period=got["output_period"],
            cycles=got["cycles"],
            topic=topic,
            storage=storage,
            lookahead_time=lookahead_time,
            gain=gain,
        )
        outcome = run_export(request, ConsoleEvents())
    out_console.print(outcome.summary(), highlight=False, soft_wrap=True, markup=False)
