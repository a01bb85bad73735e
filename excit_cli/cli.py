"""The ``excit`` command line: parse, call the library, print with rich.

Exit codes (docs/manual.md): 0 done; 1 internal error (a bug); 2 bad input (nothing written);
3 a quality gate missed (files written).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from excit_cli import cli_options as opt
from excit_cli import signals_held, views
from excit_cli.cli_calibrate import calibrate
from excit_cli.cli_tools import benchmark, export, robots
from excit_cli.errors import EXIT_INTERNAL, EXIT_QUALITY_GATE, ExcitError
from excit_cli.views import margins_table as _margins_table

app = typer.Typer(
    name="excit",
    help="Optimal, feasible-by-construction excitation trajectories for robot identification.",
    add_completion=False,
    rich_markup_mode=None,
    no_args_is_help=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)
out_console = Console()
err_console = Console(stderr=True)


def _version(value: bool) -> None:
    if value:
        from excit_cli import __version__

        out_console.print(f"excit {__version__}")
        raise typer.Exit()


_state = {"debug": False}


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
    _state["debug"] = debug


def _fail(exc: ExcitError) -> NoReturn:
    err_console.print(f"[bold red]error:[/] {escape(exc.message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(exc.exit_code)


@contextmanager
def _reported() -> Iterator[None]:
    try:
        yield
    except ExcitError as exc:
        if exc.exit_code == EXIT_INTERNAL:
            raise  # a programming error: its traceback, exit 1
        if _state["debug"]:
            err_console.print_exception()
        _fail(exc)


def _warn(note: str) -> None:
    err_console.print(f"[yellow]warning:[/] {escape(note)}", highlight=False, soft_wrap=True)


def _print_json(doc: Any) -> None:
    sys.stdout.write(json.dumps(doc, indent=2) + "\n")


# Settings the commands take from --config and the run record (inputs.settle).
_ROBOT = ("robot", "urdf")
_LOG_FORMAT = ("columns", "units", "torque_scale", "calibration")


def _settled(
    ctx: typer.Context,
    options: dict[str, Any],
    wanted: tuple[str, ...],
    coefficients: Path | None = None,
) -> dict[str, Any]:
    """The options, those not given filled from --config and the run record (printed: which);
    an --out over an input or another command's files refused (files/overwrite.py)."""
    from excit_cli.inputs import settle

    sources = {name: getattr(ctx.get_parameter_source(name), "name", None) for name in ctx.params}
    given = {name for name, source in sources.items() if source not in (None, "DEFAULT")}
    settled = settle(options, given, wanted, options.get("config"), coefficients)
    if settled.notes:
        err_console.print(f"settings {escape(settled.notes)}", highlight=False, soft_wrap=True)
    for note in settled.warnings:
        _warn(note)
    from excit_cli.files.overwrite import check_outputs

    check_outputs(ctx.info_name or "", settled.options, ctx.command.params)
    return settled.options


@app.command(short_help="Optimise an excitation trajectory (body or payload model).")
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
    from excit_cli.files.plot_process import plotter as plot_process

    started = time.perf_counter()
    # started before the heavy imports below: its matplotlib import runs alongside them
    with plot_process(plots) as plotter, _reported():
        from excit_cli.commands.optimize import OptimizeRequest, run_optimize
        from excit_cli.excitation.problem import ExcitationSettings
        from excit_cli.excitation.search import search_settings

        got = _settled(ctx, options, (*_ROBOT, "limits", "hold", "payload_frame"))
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
        with views.tlbo_progress(
            err_console, search.evaluations, criterion, label=label, shown=not json_out
        ) as advance:
            outcome = run_optimize(request, _warn, advance, started, plotter)
    for warning in [*outcome.report["peak_torque_warnings"], *outcome.report["cond_warnings"]]:
        _warn(warning)
    if json_out:
        _print_json(outcome.report)
    else:
        out_console.print(*views.optimize_tables(outcome))
        out_console.print(views.written_to(outcome.files[0].parent), soft_wrap=True)
        err_console.print(views.next_steps(outcome.report, outcome.files[0].parent), soft_wrap=True)
    if outcome.gate_failed:
        err_console.print(
            f"[bold red]quality gate:[/] cond(H_b) = {outcome.result.cond:.4g} is above "
            f"--max-cond {max_cond:g} (files written to {out})",
            highlight=False,
        )
        raise typer.Exit(EXIT_QUALITY_GATE)


@app.command(short_help="Write a synthetic robot log (RNEA + drives + noise).")
def simulate(
    ctx: typer.Context,
    coefficients: opt.SimulateCoefficients,
    out: opt.LogOut,
    robot: opt.Robot = None,
    urdf: opt.UrdfAlone = None,
    drives: opt.Drives = None,
    rate: opt.Rate = 1000.0,
    periods: opt.Periods = 5,
    position_noise: opt.PositionNoise = 0.0,
    torque_noise: opt.TorqueNoise = 0.0,
    payload_mass: opt.PayloadMass = None,
    payload_com: opt.PayloadCom = None,
    payload_inertia: opt.PayloadInertia = None,
    payload_frame: opt.PayloadFrame = None,
    derivatives: opt.Derivatives = False,
    jitter: opt.Jitter = 0.0,
    position_quantum: opt.PositionQuantum = 0.0,
    gains: opt.Gains = None,
    load_friction: opt.SimLoadFriction = 0.0,
    lead_in: opt.LeadIn = 0.0,
    delay: opt.Delay = 0.0,
    single_pass: opt.SinglePass = False,
    damage_lines: opt.DamageLines = 0,
    velocity_noise: opt.VelocityNoise = 0.0,
    seed: opt.Seed = 0,
    config: opt.Config = None,
) -> None:
    """Write a synthetic robot log (RNEA + drives + noise) for a trajectory.

    The field-log options write what a real controller records (docs/manual.md, "Field logs").
    """
    options = dict(locals())
    from excit_cli.commands.simulate import SimulateRequest, SimulationSettings, run_simulate
    from excit_cli.commands.simulate_field import FieldSettings

    with _reported():
        got = _settled(ctx, options, (*_ROBOT, "drives", "payload_frame"), coefficients)
        settings = SimulationSettings(
            rate=rate,
            periods=periods,
            position_noise=position_noise,
            torque_noise=torque_noise,
            seed=seed,
        )
        field_log = FieldSettings(
            jitter=jitter,
            position_quantum=position_quantum,
            gains=gains,
            load_friction=load_friction,
            lead_in=lead_in,
            delay=delay,
            single_pass=single_pass,
            damage_lines=damage_lines,
            velocity_noise=velocity_noise,
        )
        request = SimulateRequest(
            coefficients=coefficients,
            out=out,
            robot=got["robot"],
            urdf=got["urdf"],
            drives=got["drives"],
            settings=settings,
            payload_mass=payload_mass,
            payload_com=payload_com,
            payload_inertia=payload_inertia,
            payload_frame=got["payload_frame"],
            derivatives=derivatives,
            field_log=field_log,
        )
        outcome = run_simulate(request, _warn)
    log = outcome.log
    err_console.print(
        f"wrote {out}: {len(log.t)} samples at {rate:g} Hz, {periods} periods; torque noise std "
        + ", ".join(f"{s:.3g}" for s in log.tau_noise_std)
        + f" [N m]; noise floor ||noise|| / ||tau|| = {outcome.noise_floor:.5f}",
        highlight=False,
        soft_wrap=True,
    )


@app.command()
def identify(
    ctx: typer.Context,
    logs: opt.Logs,
    robot: opt.Robot = None,
    urdf: opt.UrdfAlone = None,
    model: opt.Model = "body",
    coefficients: opt.IdentifyCoefficients = None,
    period: opt.IdentifyPeriod = None,
    harmonics: opt.IdentifyHarmonics = 4,
    non_periodic: opt.NonPeriodic = False,
    cutoff: opt.Cutoff = None,
    decimation: opt.Decimate = None,
    settle_periods: opt.SettlePeriods = 1,
    velocities: opt.Velocities = None,
    slow_rows: opt.SlowRows = None,
    validate: opt.Validate = None,
    unloaded_log: opt.UnloadedLog = None,
    body_parameters: opt.BodyParameters = None,
    drives: opt.Drives = None,
    payload_frame: opt.PayloadFrame = None,
    hold: opt.IdentifyHold = None,
    hold_tolerance: opt.HoldTolerance = None,
    estimator: opt.Estimator = "lmi",
    offsets: opt.Offsets = True,
    friction: opt.Friction = "symmetric",
    friction_load: opt.FrictionLoad = None,
    prior_weight: opt.PriorWeight = 1e-3,
    max_eps_r: opt.MaxEpsR = None,
    out: opt.Out = Path("excit-identify"),
    units: opt.Units = "rad",
    columns: opt.Columns = None,
    torque_scale: opt.TorqueScale = None,
    start: opt.Start = None,
    end: opt.End = None,
    pair_tolerance: opt.PairTolerance = 0.01,
    unloaded_start: opt.UnloadedStart = None,
    unloaded_end: opt.UnloadedEnd = None,
    load_friction: opt.LoadFriction = True,
    topic: opt.Topic = "/joint_states",
    plots: opt.Plots = True,
    config: opt.Config = None,
    json_out: opt.Json = False,
) -> None:
    """Identify body or payload parameters from logged joint data."""
    options = dict(locals())
    from excit_cli.files.plot_process import plotter as plot_process

    unloaded = tuple(unloaded_log or ())
    with plot_process(plots, "excit_cli.files.identify_plots") as plotter, _reported():
        from excit_cli.commands.identify import IdentifyRequest, run_identify

        wanted = (*_ROBOT, "model", "drives", "payload_frame", *_LOG_FORMAT)
        got = _settled(ctx, options, wanted, coefficients)
        request = IdentifyRequest(
            logs=tuple(logs),
            robot=got["robot"],
            urdf=got["urdf"],
            model=got["model"],
            coefficients=coefficients,
            period=period,
            harmonics=harmonics,
            non_periodic=non_periodic,
            cutoff=cutoff,
            decimation=decimation,
            settle_periods=settle_periods,
            velocities=velocities,
            slow_rows=slow_rows,
            validate=validate,
            unloaded_logs=unloaded,
            body_parameters=body_parameters,
            drives=got["drives"],
            payload_frame=got["payload_frame"],
            estimator=estimator,
            offsets=offsets,
            friction=friction,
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
            prior_weight=prior_weight,
            max_eps_r=max_eps_r,
            topic=topic,
            plots=plots,
            config=config,
        )
        steps = len(logs) + len(unloaded) + (validate is not None) + 2  # reading each, solve, write
        with views.stage_progress(err_console, steps, not json_out) as stage:
            outcome = run_identify(request, stage, plotter)
    for note in [*outcome.report["inputs"]["urdf"]["warnings"], *outcome.report["warnings"]]:
        _warn(note)
    if json_out:
        _print_json(outcome.report)
    else:
        if outcome.payload is not None:
            out_console.print(views.payload_table(outcome.payload))
        elif outcome.body is not None:
            out_console.print(views.base_table(outcome.body))
            note = views.prior_note(outcome.body, tuple(outcome.report["eps_r_per_joint"]))
            if note is not None:
                out_console.print(note, soft_wrap=True)
        out_console.print(views.identification_summary(outcome.report))
        out_console.print(views.written_to(outcome.files[0].parent), soft_wrap=True)
    if outcome.gate_failed:
        from excit_cli.identification.gates import worst_eps_r

        worst = worst_eps_r(outcome.report)
        shown = "unknown" if worst is None else f"{worst:.4g}"
        err_console.print(
            f"[bold red]quality gate:[/] eps_r = {shown} is above "
            f"--max-eps-r {max_eps_r:g} (files written to {out})",
            highlight=False,
        )
        raise typer.Exit(EXIT_QUALITY_GATE)


@app.command(short_help="Check a trajectory's margins against limits (exit 3 if missed).")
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

    with _reported():
        record = trajectory if trajectory.suffix.lower() in (".yaml", ".yml") else None
        got = _settled(ctx, options, (*_ROBOT, "limits", "hold", "model"), record)
        request = CheckRequest(
            trajectory=trajectory,
            robot=got["robot"],
            urdf=got["urdf"],
            limits=got["limits"],
            model=got.get("model") or "body",  # not an option: a run record's, if any
            hold=got["hold"],
        )
        outcome = run_check(request)
    result, joint_limits = outcome.result, outcome.limits
    if json_out:
        _print_json(outcome.document())
    else:
        how = "continuous time" if result.continuous else "at the file's samples only"
        title = f"Margins of {trajectory.name} ({how})"
        out_console.print(_margins_table(result.margins, joint_limits, title))
        for line in result.violations():
            err_console.print(f"[red]violation:[/] {escape(line)}", highlight=False)
        n = len(result.violations())
        out_console.print("OK: every margin is non-negative" if result.ok else f"{n} violation(s)")
    if not result.ok:
        raise typer.Exit(EXIT_QUALITY_GATE)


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
    sys.exit(code if isinstance(code, int) else 0)


app.command(short_help="Drive gains from one known weight (loaded + unloaded run).")(calibrate)
app.command(short_help="Write a trajectory for a controller: ROS 2 YAML or bag, URScript.")(export)
app.command(short_help="Reproduce the paper's comparison (Tables III, XI, XIV).")(benchmark)
app.command()(robots)
