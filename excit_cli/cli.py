"""The ``excit`` command line: parse, call the library, print with rich.

Exit codes (README): 0 done; 1 internal error (a bug); 2 bad input (nothing written);
3 a quality gate missed (files written).
"""

from __future__ import annotations

import json
import signal
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from excit_cli import __version__
from excit_cli.errors import EXIT_BAD_INPUT, EXIT_QUALITY_GATE, ExcitError
from excit_cli.excitation.problem import ExcitationSettings
from excit_cli.files.resources import DEFAULT_ROBOT, list_robots
from excit_cli.trajectory.fourier import MAX_HARMONICS

app = typer.Typer(
    name="excit",
    help="Optimal, feasible-by-construction excitation trajectories for robot identification.",
    add_completion=False,
    no_args_is_help=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)
out_console = Console()
err_console = Console(stderr=True)

# Options shared by several commands are declared once.
RobotOpt = Annotated[
    str | None,
    typer.Option(
        "--robot", help=f"Shipped robot name (see `excit robots`); default {DEFAULT_ROBOT}."
    ),
]
UrdfOpt = Annotated[
    Path | None, typer.Option("--urdf", help="Any URDF file (needs --limits).", dir_okay=False)
]
LimitsOpt = Annotated[
    Path | None,
    typer.Option("--limits", help="Joint-limits YAML (Table I / XIII style).", dir_okay=False),
]
OutOpt = Annotated[Path, typer.Option("--out", help="Output directory.", file_okay=False)]
SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of every random choice.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print the run report as JSON to stdout.")]
ModelOpt = Annotated[str, typer.Option("--model", help="body | payload.")]
PayloadFrameOpt = Annotated[
    str | None,
    typer.Option("--payload-frame", help="Frame carrying the payload (default: last joint's)."),
]
DrivesOpt = Annotated[
    Path | None,
    typer.Option("--drives", help="Drives YAML (rotor inertia, friction); default: the robot's."),
]
HoldOpt = Annotated[
    str | None,
    typer.Option(
        "--hold", help="Hold joints the limits leave out: joint=value,... (limits units)."
    ),
]


def _version(value: bool) -> None:
    if value:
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
        if _state["debug"]:
            err_console.print_exception()
        _fail(exc)


@app.command()
def optimize(
    robot: RobotOpt = None,
    urdf: UrdfOpt = None,
    limits: LimitsOpt = None,
    out: OutOpt = Path("excit-out"),
    seed: SeedOpt = 0,
    population: Annotated[int, typer.Option(help="TLBO population N_pop.")] = 15,
    iterations: Annotated[int, typer.Option(help="TLBO iterations N_iter.")] = 10,
    init_range: Annotated[float, typer.Option(help="Initial variables in [-r, r].")] = 3.0,
    harmonics: Annotated[
        int, typer.Option(help=f"Fourier harmonics L (2 to {MAX_HARMONICS}).")
    ] = 4,
    period: Annotated[float, typer.Option(help="Trajectory period T_f [s].")] = 6.0,
    sample_period: Annotated[float, typer.Option(help="Sample spacing of H_b [s].")] = 0.008,
    output_period: Annotated[
        float | None, typer.Option(help="Row spacing of trajectory.csv [s] (controller rate).")
    ] = None,
    criterion: Annotated[str, typer.Option(help="cond | logdet | hadamard.")] = "cond",
    margin: Annotated[float, typer.Option(help="Safety margin, a fraction of each bound.")] = 0.0,
    cycles: Annotated[int, typer.Option(help="Periods written to trajectory.csv.")] = 1,
    max_cond: Annotated[
        float | None, typer.Option(help="Exit 3 if cond(H_b) ends above this.")
    ] = None,
    model: ModelOpt = "body",
    payload_frame: PayloadFrameOpt = None,
    normalize_columns: Annotated[
        bool, typer.Option(help="Score H_b with unit-norm columns (report keeps plain cond).")
    ] = False,
    time_budget: Annotated[
        float | None, typer.Option(help="Stop the search after this many seconds [s].")
    ] = None,
    from_pose: Annotated[
        str | None,
        typer.Option(help="Current pose q1,q2,... (limits units): writes approach/retreat."),
    ] = None,
    dry_run_scale: Annotated[
        float | None, typer.Option(help="Also write the trajectory slowed down by this factor.")
    ] = None,
    hold: HoldOpt = None,
    processes: Annotated[
        int | None,
        typer.Option(
            help="Processes evaluating candidates (default: 2 for long runs where this "
            "process may use two cores); without --time-budget the result is the same for "
            "any number."
        ),
    ] = None,
    json_out: JsonOpt = False,
) -> None:
    """Optimise an excitation trajectory for the robot body or payload model."""
    from excit_cli.commands.optimize import OptimizeRequest, resolve_inputs, run_optimize
    from excit_cli.excitation.tlbo import TLBOSettings

    started = time.perf_counter()
    with _reported():
        robot_model, joint_limits = resolve_inputs(robot, urdf, limits, model, hold)
        for note in (*robot_model.warnings, *joint_limits.warnings):
            err_console.print(
                f"[yellow]warning:[/] {escape(note)}", highlight=False, soft_wrap=True
            )
        request = OptimizeRequest(
            robot=robot,
            urdf=urdf,
            limits=limits,
            out=out,
            seed=seed,
            settings=ExcitationSettings(
                harmonics=harmonics,
                period=period,
                sample_period=sample_period,
                criterion=criterion,
                margin=margin,
                model=model,
                payload_frame=payload_frame,
                normalize_columns=normalize_columns,
            ),
            tlbo=TLBOSettings(population, iterations, init_range),
            output_period=output_period,
            cycles=cycles,
            max_cond=max_cond,
            time_budget=time_budget,
            from_pose=from_pose,
            dry_run_scale=dry_run_scale,
            processes=processes,
        )
        total = request.tlbo.evaluations
        with _progress(total, criterion) as advance:
            outcome = run_optimize(request, robot_model, joint_limits, advance, started)
    for warning in outcome.report["peak_torque_warnings"]:
        err_console.print(f"[yellow]warning:[/] {escape(warning)}", highlight=False, soft_wrap=True)
    if json_out:
        sys.stdout.write(json.dumps(outcome.report, indent=2) + "\n")
    else:
        _print_summary(outcome)
    if outcome.gate_failed:
        err_console.print(
            f"[bold red]quality gate:[/] cond(H_b) = {outcome.result.cond:.4g} is above "
            f"--max-cond {max_cond:g} (files written to {out})",
            highlight=False,
        )
        raise typer.Exit(EXIT_QUALITY_GATE)


@contextmanager
def _progress(total: int, criterion: str) -> Iterator[Callable[[int, float], None]]:
    progress = Progress(
        TextColumn("[bold]TLBO"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("best {task.fields[best]}"),
        TimeElapsedColumn(),
        console=err_console,
        transient=True,
    )
    task = progress.add_task("tlbo", total=total, best="-")
    started = False

    def advance(count: int, best: float) -> None:
        nonlocal started
        if not started:  # shown from the first evaluation: input errors stay one line
            progress.start()
            started = True
        progress.update(task, completed=count, best=f"{criterion} {best:.4g}")

    try:
        yield advance
    finally:
        if started:
            progress.stop()


def _margins_table(margins: Any, limits: Any, title: str) -> Table:
    from excit_cli.files.outputs import margins_table

    rows = margins_table(margins, limits)
    table = Table(title=title)
    joints = list(margins.joint_names)
    table.add_column("item")
    for name in joints:
        table.add_column(name, justify="right")
    for quantity in ("position", "velocity", "acceleration"):
        sub = [r for r in rows if r["quantity"] == quantity]
        unit = sub[0]["unit"] if len({r["unit"] for r in sub}) == 1 else "mixed"
        label = {"position": "Pos.", "velocity": "Vel.", "acceleration": "Acc."}[quantity]
        head = escape(f"{label} [{unit}]")
        if quantity != "position":
            table.add_row(f"{head} at t=0", *(f"{r['at_t0']:.2f}" for r in sub))
        table.add_row(f"{head} UM", *(f"{r['UM']:.2f}" for r in sub))
        table.add_row(f"{head} LM", *(f"{r['LM']:.2f}" for r in sub))
    return table


def _print_summary(outcome: Any) -> None:
    result, problem = outcome.result, outcome.problem
    out_console.print(
        _margins_table(
            result.margins,
            problem.limits,
            "Margins (Table IV): UM = upper bound - max, LM = min - lower bound",
        )
    )
    report = outcome.report
    summary = Table(show_header=False, box=None)
    summary.add_row("cond(H_b)", f"{result.cond:.4f}")
    summary.add_row(f"criterion ({result.criterion})", f"{result.value:.6g}")
    summary.add_row("base parameters", str(problem.base.n_base))
    summary.add_row(
        "model",
        report["model"]
        + (f" (frame {report['payload_frame']})" if report["payload_frame"] else ""),
    )
    stopped = " (time budget reached)" if result.stopped_early else ""
    summary.add_row("evaluations", f"{result.evaluations}{stopped}")
    summary.add_row(escape("optimisation time [s]"), f"{result.wall_time_s:.3f}")
    summary.add_row(escape("total time [s]"), f"{report['total_time_s']:.3f}")
    summary.add_row("feasible (continuous time)", "yes" if result.feasible else "NO")
    summary.add_row("seed", str(result.seed))
    summary.add_row("written to", str(outcome.files[0].parent))
    out_console.print(summary)


def _floats(text: str | None, count: int, option: str, names: str) -> list[float] | None:
    from excit_cli.options import parse_numbers

    return None if text is None else parse_numbers(text, option, count, names.split(","))


@app.command()
def simulate(
    coefficients: Annotated[
        Path, typer.Option("--coefficients", help="coefficients.yaml of the trajectory run.")
    ],
    out: Annotated[Path, typer.Option("--out", help="Log CSV to write.", dir_okay=False)],
    robot: RobotOpt = None,
    urdf: UrdfOpt = None,
    drives: DrivesOpt = None,
    rate: Annotated[float, typer.Option(help="Controller sample rate [Hz].")] = 1000.0,
    periods: Annotated[int, typer.Option(help="Whole periods logged.")] = 5,
    position_noise: Annotated[float, typer.Option(help="Position noise std [rad or m].")] = 0.0,
    torque_noise: Annotated[
        float, typer.Option(help="Torque noise std, a fraction of each joint's RMS torque.")
    ] = 0.0,
    payload_mass: Annotated[float | None, typer.Option(help="Payload mass [kg].")] = None,
    payload_com: Annotated[
        str | None, typer.Option(help="Payload centre of mass x,y,z [m] in its frame.")
    ] = None,
    payload_inertia: Annotated[
        str | None, typer.Option(help="Payload inertia about its com ixx,ixy,ixz,iyy,iyz,izz.")
    ] = None,
    payload_frame: PayloadFrameOpt = None,
    derivatives: Annotated[bool, typer.Option(help="Also log qd and qdd.")] = False,
    seed: SeedOpt = 0,
) -> None:
    """Write a synthetic robot log (RNEA + drives + noise) for a trajectory."""
    import numpy as np

    from excit_cli.commands.optimize import resolve_robot
    from excit_cli.commands.simulate import Payload, SimulationSettings, run_simulate
    from excit_cli.dynamics.drives import DriveValues, load_drives
    from excit_cli.dynamics.inertia import matrix_from_urdf
    from excit_cli.files.outputs import read_coefficients

    with _reported():
        robot_model, shipped = resolve_robot(robot, urdf)
        for note in robot_model.warnings:
            err_console.print(
                f"[yellow]warning:[/] {escape(note)}", highlight=False, soft_wrap=True
            )
        drives_path = drives or shipped
        values = (
            load_drives(drives_path, robot_model.joint_names)
            if drives_path
            else DriveValues.zeros(robot_model.n_joints)
        )
        coeffs = read_coefficients(coefficients, robot_model.joint_names)
        payload = None
        if payload_mass is not None:
            com = _floats(payload_com or "0,0,0", 3, "--payload-com", "x,y,z")
            inertia = _floats(
                payload_inertia or "0,0,0,0,0,0", 6, "--payload-inertia", "ixx,ixy,ixz,iyy,iyz,izz"
            )
            assert com is not None and inertia is not None
            payload = Payload(
                payload_mass,
                np.array(com),
                matrix_from_urdf(inertia),
                payload_frame,
            )
        settings = SimulationSettings(rate, periods, position_noise, torque_noise, seed)
        log = run_simulate(robot_model, coeffs, values, settings, out, payload, derivatives)
    floor = float(np.linalg.norm(log.tau - log.tau_true) / np.linalg.norm(log.tau))
    err_console.print(
        f"wrote {out}: {len(log.t)} samples at {rate:g} Hz, {periods} periods; torque noise std "
        + ", ".join(f"{s:.3g}" for s in log.tau_noise_std)
        + f" [N m]; noise floor ||noise|| / ||tau|| = {floor:.5f}",
        highlight=False,
        soft_wrap=True,
    )


@app.command()
def identify(
    logs: Annotated[list[Path], typer.Argument(help="Log CSV file(s) of the excitation.")],
    robot: RobotOpt = None,
    urdf: UrdfOpt = None,
    model: ModelOpt = "body",
    coefficients: Annotated[
        Path | None, typer.Option(help="coefficients.yaml of the run (period, harmonics).")
    ] = None,
    period: Annotated[float | None, typer.Option(help="Trajectory period T_f [s].")] = None,
    harmonics: Annotated[
        int, typer.Option(help=f"Harmonics kept with --period (1 to {MAX_HARMONICS}).")
    ] = 4,
    non_periodic: Annotated[bool, typer.Option(help="Butterworth + differences.")] = False,
    cutoff: Annotated[float, typer.Option(help="Low-pass cutoff for --non-periodic [Hz].")] = 10.0,
    validate: Annotated[
        Path | None, typer.Option(help="A log of another trajectory for eps_r.")
    ] = None,
    unloaded_log: Annotated[
        list[Path] | None, typer.Option(help="Same trajectory without the payload.")
    ] = None,
    body_parameters: Annotated[
        Path | None, typer.Option(help="parameters.yaml of a body identification.")
    ] = None,
    drives: DrivesOpt = None,
    payload_frame: PayloadFrameOpt = None,
    estimator: Annotated[str, typer.Option(help="lmi | ols | wls.")] = "lmi",
    out: OutOpt = Path("excit-identify"),
    units: Annotated[str, typer.Option(help="Log position units: rad | deg.")] = "rad",
    columns: Annotated[
        str | None, typer.Option(help="Column mapping t=time,q_joint1=pos1,... (or indices).")
    ] = None,
    torque_scale: Annotated[
        str | None, typer.Option(help="Per-joint gains k1,k2,... (tau = k * logged value).")
    ] = None,
    start: Annotated[float | None, typer.Option(help="Use the log from this time [s].")] = None,
    end: Annotated[float | None, typer.Option(help="Use the log up to this time [s].")] = None,
    json_out: JsonOpt = False,
) -> None:
    """Identify body or payload parameters from logged joint data."""
    from excit_cli.commands.identify import IdentifyRequest, run_identify

    request = IdentifyRequest(
        logs=tuple(logs),
        robot=robot,
        urdf=urdf,
        model=model,
        coefficients=coefficients,
        period=period,
        harmonics=harmonics,
        non_periodic=non_periodic,
        cutoff=cutoff,
        validate=validate,
        unloaded_logs=tuple(unloaded_log or ()),
        body_parameters=body_parameters,
        drives=drives,
        payload_frame=payload_frame,
        estimator=estimator,
        out=out,
        units=units,
        columns=columns,
        torque_scale=torque_scale,
        start=start,
        end=end,
    )
    with _reported():
        outcome = run_identify(request)
    for note in outcome.report["inputs"]["urdf"]["warnings"]:
        err_console.print(f"[yellow]warning:[/] {escape(note)}", highlight=False, soft_wrap=True)
    if json_out:
        sys.stdout.write(json.dumps(outcome.report, indent=2) + "\n")
    else:
        _print_identification(outcome)


def _print_identification(outcome: Any) -> None:
    report = outcome.report
    if outcome.payload is not None:
        pay = outcome.payload
        std = pay.summary_std()
        table = Table(title=f"Payload in frame {pay.frame.name} ({pay.method})")
        for col in ("parameter", "value", "std", "%sigma"):
            table.add_column(col, justify="right")
        table.add_row(
            "mass [kg]",
            f"{pay.mass:.4f}",
            f"{std['mass'][0]:.2g}",
            f"{100 * std['mass'][0] / abs(pay.mass):.2f}",
        )
        for axis, c, s in zip("xyz", pay.com, std["com"], strict=True):
            table.add_row(
                escape(f"com {axis} [mm]"),
                f"{1e3 * c:.2f}",
                f"{1e3 * s:.2g}",
                f"{100 * s / abs(c):.2f}" if c else "-",
            )
        ic = pay.inertia_com
        for (name, value), s in zip(
            (
                ("ixx", ic[0, 0]),
                ("ixy", ic[0, 1]),
                ("ixz", ic[0, 2]),
                ("iyy", ic[1, 1]),
                ("iyz", ic[1, 2]),
                ("izz", ic[2, 2]),
            ),
            std["inertia"],
            strict=True,
        ):
            table.add_row(
                escape(f"{name} [kg m^2]"),
                f"{value:.5f}",
                f"{s:.2g}",
                f"{100 * s / abs(value):.1f}" if value else "-",
            )
        out_console.print(table)
    else:
        fit = outcome.body.fit
        table = Table(title=f"Base parameters ({fit.estimator}), SI")
        for col in ("parameter", "value", "%sigma"):
            table.add_column(col, justify="right")
        for name, value, rel in zip(fit.names, fit.values, fit.rel_std_percent, strict=True):
            table.add_row(name, f"{value:.5g}", f"{rel:.2f}")
        out_console.print(table)
    summary = Table(show_header=False, box=None)
    summary.add_row(
        "estimator",
        f"{report['estimator']} ({report['solver']['status']}, "
        f"{report['solver']['solve_time_s']:.3f} s)",
    )
    summary.add_row("cond of the data's H_b", f"{report['cond']:.4g}")
    if report.get("eps_r") is not None:
        summary.add_row("eps_r (identification data)", f"{100 * report['eps_r']:.2f} %")
    if "validation" in report:
        summary.add_row("eps_r (validation)", f"{100 * report['validation']['eps_r']:.2f} %")
    if "physically_consistent" in report:
        summary.add_row("physically consistent", "yes" if report["physically_consistent"] else "NO")
    summary.add_row("written to", str(outcome.files[0].parent))
    out_console.print(summary)


@app.command()
def check(
    trajectory: Annotated[
        Path, typer.Argument(help="coefficients.yaml (continuous time) or trajectory CSV.")
    ],
    limits: Annotated[Path, typer.Option("--limits", help="Joint-limits YAML.", dir_okay=False)],
    robot: RobotOpt = None,
    urdf: UrdfOpt = None,
    hold: HoldOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Check a trajectory's margins against a limits file (exit 3 on any violation)."""
    from excit_cli.commands.check import check_document, check_file
    from excit_cli.commands.optimize import resolve_inputs

    with _reported():
        _, joint_limits = resolve_inputs(robot, urdf, limits, hold=hold)
        result = check_file(trajectory, joint_limits)
    violations = result.violations()
    if json_out:
        doc = check_document(result, trajectory, limits, joint_limits)
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
    else:
        how = "continuous time" if result.continuous else "at the file's samples only"
        out_console.print(
            _margins_table(result.margins, joint_limits, f"Margins of {trajectory.name} ({how})")
        )
        for line in violations:
            err_console.print(f"[red]violation:[/] {escape(line)}", highlight=False)
        out_console.print(
            "OK: every margin is non-negative" if result.ok else f"{len(violations)} violation(s)"
        )
    if not result.ok:
        raise typer.Exit(EXIT_QUALITY_GATE)


@app.command()
def benchmark(
    scenario: Annotated[
        str,
        typer.Option(help="single-step | multistep | payload-1s | payload-5s | payload-20s."),
    ] = "single-step",
    runs: Annotated[int, typer.Option(help="Seeded runs per method.")] = 20,
    methods: Annotated[
        str, typer.Option(help="Comma-separated: ours,A1,A2,B1,B2,C1,C2.")
    ] = "ours,A1,A2,B1,B2,C1,C2",
    quick: Annotated[
        bool, typer.Option(help="A tiny payload scenario that still runs every method.")
    ] = False,
    out: OutOpt = Path("excit-benchmark"),
    json_out: JsonOpt = False,
) -> None:
    """Reproduce the paper's comparison (Tables III, XI, XIV) on this machine."""
    from excit_cli.comparison.benchmark import (
        benchmark_scenario,
        parse_methods,
        run_benchmark,
        table_rows,
        write_benchmark,
    )
    from excit_cli.files.outputs import claim_output_dir

    with _reported():
        chosen = parse_methods(methods)
        prepare = "quick" if quick else scenario
        benchmark_scenario(prepare, runs, chosen)

        def progress(method: str, seed: int, feasible: bool, cond: float) -> None:
            if not json_out:
                err_console.print(
                    f"{method} seed {seed}: feasible {feasible}, cond {cond:.4g}", highlight=False
                )

        with claim_output_dir(out):  # a folder it cannot write fails now, not after the run
            result = run_benchmark(prepare, 2 if quick and runs == 20 else runs, chosen, progress)
            files = write_benchmark(result, out)
    if json_out:
        sys.stdout.write((out / "benchmark.json").read_text())
        return
    table = Table(title=f"excit benchmark: {result.scenario} (co605, {result.settings.model})")
    table.add_column("item")
    for m in result.methods:
        table.add_column(m.method, justify="right")
    for name, cells in table_rows(result):
        table.add_row(escape(name), *cells)
    out_console.print(table)
    out_console.print(f"written to {files[0].parent} ({result.wall_time_s:.1f} s)")


@app.command()
def robots(json_out: JsonOpt = False) -> None:
    """List the robots --robot can name."""
    with _reported():
        entries = list_robots()
    if json_out:
        data = [
            {
                "name": e.name,
                "source": e.source,
                "urdf": str(e.urdf) if e.urdf else None,
                "body_config": str(e.body_config) if e.body_config else None,
            }
            for e in entries
        ]
        sys.stdout.write(json.dumps(data, indent=2) + "\n")
        return
    table = Table(title="Robots")
    for col in ("name", "source", "URDF", "body config"):
        table.add_column(col)
    for e in entries:
        table.add_row(
            e.name,
            e.source,
            str(e.urdf) if e.urdf else "[red]package not installed[/]",
            str(e.body_config) if e.body_config else "-",
        )
    out_console.print(table)


def main() -> None:
    """Console-script entry point: usage errors, too, end in one line and exit code 2.

    SIGTERM ends a run the way Ctrl-C (SIGINT) does: staging folders removed, nothing written.
    """
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:  # typer vendors click in recent releases
        from typer._click.exceptions import ClickException
    except ImportError:  # pragma: no cover - older typer uses click itself
        from click.exceptions import ClickException  # type: ignore[no-redef]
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
        err_console.print(f"[bold red]error:[/] {escape(exc.message)}", highlight=False)
        sys.exit(EXIT_BAD_INPUT)
    sys.exit(code if isinstance(code, int) else 0)
