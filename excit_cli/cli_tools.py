"""``excit export``, ``excit benchmark`` and ``excit robots`` on the command line: the tools
around a run, not the run itself (registered by :mod:`excit_cli.cli`, as
:mod:`excit_cli.cli_calibrate` is, so cli.py stays below its size limit). Thin: parse, call
the library, print."""

from __future__ import annotations

from pathlib import Path

import typer

from excit_cli import cli_options as opt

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
    from excit_cli.cli import _reported, _settled, out_console
    from excit_cli.commands.export import ExportRequest, run_export

    with _reported():
        got = _settled(ctx, options, _EXPORT_SETTINGS, coefficients)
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
        outcome = run_export(request)
    out_console.print(outcome.summary(), highlight=False, soft_wrap=True, markup=False)


def benchmark(
    scenario: opt.Scenario = "single-step",
    runs: opt.Runs = 20,
    methods: opt.Methods = "ours,cma-es,A1,A2,B1,B2,C1,C2",
    quick: opt.Quick = False,
    paper: opt.Paper = False,
    processes: opt.BenchmarkProcesses = 1,
    out: opt.Out = Path("excit-benchmark"),
    json_out: opt.Json = False,
) -> None:
    """Reproduce the paper's comparison (Tables III, XI, XIV) on this machine."""
    from excit_cli import views
    from excit_cli.cli import _print_json, _reported, err_console, out_console
    from excit_cli.commands.benchmark import BenchmarkRequest, run_benchmark
    from excit_cli.comparison.benchmark import parse_methods, table_rows

    def progress(method: str, seed: int, feasible: bool, cond: float) -> None:
        if not json_out:
            err_console.print(
                f"{method} seed {seed}: feasible {feasible}, cond {cond:.4g}", highlight=False
            )

    with _reported():
        request = BenchmarkRequest(
            scenario="quick" if quick else scenario,
            runs=2 if quick and runs == 20 else runs,  # --quick's own default: 2 runs
            methods=parse_methods(methods),
            processes=processes,
            out=out,
        )
        outcome = run_benchmark(request, progress)
    if json_out:
        _print_json(outcome.report)
        return
    result = outcome.result
    out_console.print(views.benchmark_table(result, table_rows(result, paper), paper))
    out_console.print(f"written to {outcome.files[0].parent} ({result.wall_time_s:.1f} s)")


def robots(json_out: opt.Json = False) -> None:
    """List the robots --robot can name."""
    from excit_cli import views
    from excit_cli.cli import _print_json, _reported, out_console
    from excit_cli.files.resources import list_robots

    with _reported():
        entries = list_robots()
    if json_out:
        _print_json(views.robots_json(entries))
    else:
        out_console.print(views.robots_listing(entries), soft_wrap=True)
