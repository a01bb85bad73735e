"""What the command line shows: rich tables of each command's outcome, and TLBO's progress.

Each function builds a renderable from library results; :mod:`excit_cli.cli` prints it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.console import Console, Group
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table
from rich.text import Text


@contextmanager
def tlbo_progress(
    console: Console, *, label: str = "TLBO", shown: bool = True
) -> Iterator[Callable[[int, int, str], None]]:
    """A progress bar on ``console``, shown from the first evaluation; yields its update
    (:meth:`excit_cli.events.Events.progress`: evaluations, budget, the best value).

    Not shown unless ``shown`` (False with ``--json``) and ``console`` is a terminal.

    Args:
        label: the optimiser's name (TLBO, CMA-ES).
    """
    progress = Progress(
        TextColumn(f"[bold]{label}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[detail]}"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )
    task = progress.add_task("tlbo", total=None, detail="best -")
    started = False

    def advance(count: int, total: int, detail: str) -> None:
        nonlocal started
        progress.update(task, completed=count, total=total, detail=detail)
        if not started and shown and console.is_terminal:  # from the first evaluation
            progress.start()
            started = True

    try:
        yield advance
    finally:
        if started:
            progress.stop()


def margins_table(margins: Any, limits: Any, title: str) -> Table:
    """Table IV with joints as rows: per joint and quantity, at t=0, UM and LM (limits units).

    A margin within the check's tolerance (BOUND_TOL of the range or bound) shows as 0.00,
    the way the check counts it: met.
    """
    from excit_cli.files.outputs import margins_table as rows_of
    from excit_cli.trajectory.constraints import BOUND_TOL, START_TOL

    table = Table(title=title, caption="UM = upper bound - max, LM = min - lower bound")
    for col in ("joint", "", "unit"):
        table.add_column(col, no_wrap=True)
    for col in ("at t=0", "UM", "LM"):
        table.add_column(col, justify="right", no_wrap=True)
    rows = rows_of(margins, limits)
    for n, row in enumerate(rows):
        first = row["quantity"] == "position"
        last = n + 1 == len(rows) or rows[n + 1]["quantity"] == "position"
        table.add_row(
            row["joint"] if first else "",
            _QUANTITY[row["quantity"]],
            escape(row["unit"]),
            "-" if row["at_t0"] is None else f"{_shown(row['at_t0'], row, START_TOL):.2f}",
            f"{_shown(row['UM'], row, BOUND_TOL):.2f}",
            f"{_shown(row['LM'], row, BOUND_TOL):.2f}",
            end_section=last,
        )
    return table


_QUANTITY = {"position": "pos.", "velocity": "vel.", "acceleration": "acc."}


def _shown(value: float, row: dict[str, Any], tolerance: float) -> float:
    """``value`` as the table shows it: 0 within ``tolerance`` of the row's range (position)
    or bound (velocity, acceleration), the tolerances of the check."""
    lo, hi = row["lower_bound"], row["upper_bound"]
    scale = hi - lo if row["quantity"] == "position" else hi
    return 0.0 if abs(value) <= tolerance * scale else value


def optimize_tables(outcome: Any) -> tuple[Table, Table]:
    """The margins of an optimised trajectory, and a summary of the run."""
    result, problem = outcome.result, outcome.problem
    margins = margins_table(
        result.margins,
        problem.limits,
        "Margins (Table IV)",
    )
    run = outcome.run
    summary = Table(show_header=False, box=None)
    summary.add_row("cond(H_b)", f"{result.cond:.4f}")
    summary.add_row(f"criterion ({result.criterion})", f"{result.value:.6g}")
    summary.add_row("base parameters", str(problem.base.n_base))
    summary.add_row(
        "model",
        problem.settings.model + (f" (frame {run.payload_frame})" if run.payload_frame else ""),
    )
    stopped = " (time budget reached)" if result.stopped_early else ""
    summary.add_row("evaluations", f"{result.evaluations}{stopped}")
    summary.add_row(escape("optimisation time [s]"), f"{result.wall_time_s:.3f}")
    summary.add_row(escape("total time [s]"), f"{run.total_time_s:.3f}")
    summary.add_row("feasible (continuous time)", "yes" if result.feasible else "NO")
    summary.add_row("seed", str(result.seed))
    return margins, summary


def payload_table(pay: Any) -> Table:
    """An identified payload: mass, com, inertia about the com, with their standard deviations."""
    from excit_cli.files.parameters import inertia_dict

    std = pay.summary_std()
    table = Table(title=f"Payload in frame {pay.frame.name} ({pay.method})")
    for col in ("parameter", "value", "std", "%sigma"):
        table.add_column(col, justify="right")
    table.add_row(
        escape("mass [kg]"),
        f"{pay.mass:.4f}",
        f"{std['mass'][0]:.2g}",
        _rel(pay.mass, std["mass"][0]),
    )
    for axis, c, s in zip("xyz", pay.com, std["com"], strict=True):
        table.add_row(
            escape(f"com {axis} [mm]"),
            f"{1e3 * c:.2f}",
            f"{1e3 * s:.2g}",
            _rel(c, s),
        )
    inertia = inertia_dict(pay.inertia_com)
    for (name, value), s in zip(inertia.items(), std["inertia"], strict=True):
        table.add_row(
            escape(f"{name} [kg m^2]"),
            f"{value:.5f}",
            f"{s:.2g}",
            _rel(value, s),
        )
    return table


def _rel(value: float, std: float) -> str:
    """The %sigma cell: 100 std / |value| where |value| is a few std from 0, else '-'."""
    from excit_cli.files.parameters import REL_STD_SIGMAS

    if not (math.isfinite(std) and abs(value) > REL_STD_SIGMAS * std):
        return "-"
    return f"{100 * std / abs(value):.2f}"


def base_table(body: Any) -> Table:
    """Identified base parameters, their std and (where it means something) relative std."""
    from excit_cli.files.parameters import parameter_std

    fit = body.fit
    table = Table(title=f"Base parameters ({fit.estimator}), SI")
    for col in ("parameter", "value", "std", "%sigma"):
        table.add_column(col, justify="right")
    for name, value, std in zip(fit.names, fit.values, parameter_std(fit), strict=True):
        table.add_row(name, f"{value:.5g}", f"{std:.2g}", _rel(value, std))
    return table


def prior_note(body: Any, joint_names: Sequence[str]) -> Text | None:
    """The link values the prior set rather than the data, and why (None: the data set all)."""
    from excit_cli.files.parameters import PRIOR_WHY, prior_quantities

    if body.fit.standard is None:
        return None
    prior = prior_quantities(joint_names, body.base.regroup, body.drives)
    if not prior:
        return None
    listed = "; ".join(f"{j}: {', '.join(q)}" for j, q in prior.items())
    return Text(f"In parameters.yaml's links, {listed} are {PRIOR_WHY}.")


def identification_summary(outcome: Any) -> Group:
    """Estimator, cond, eps_r and consistency of an identification, and per joint eps_r with
    the RMS error [N m or N] of the fit and of the validation."""
    fit, scores = outcome.fit, outcome.scores
    summary = Table(show_header=False, box=None)
    summary.add_row("estimator", f"{fit.estimator} ({fit.solver_status}, {fit.solve_time_s:.3f} s)")
    summary.add_row(
        "cond of the data's H_b",
        f"{fit.cond:.4g}"
        if math.isfinite(fit.cond)
        else "not defined (H_b is rank deficient: some parameters move no torque of these logs)",
    )
    if math.isfinite(scores.every_sample.eps_r):
        line = f"{100 * scores.every_sample.eps_r:.2f} % (every sample)"
        fitted = scores.fitted_rows.eps_r
        if scores.rows_left_out and math.isfinite(fitted):
            line += f"; {100 * fitted:.2f} % on the rows fitted ({scores.rows_left_out} left out)"
        summary.add_row("eps_r (identification data)", line)
    if scores.validation is not None:
        summary.add_row(
            "eps_r (validation)", f"{100 * scores.validation.eps_r:.2f} % (every sample)"
        )
    if outcome.body is not None:
        summary.add_row("physically consistent", "yes" if outcome.body.consistent else "NO")
    return Group(summary, *_joint_scores(scores))


def _joint_scores(scores: Any) -> list[Table]:
    """Per joint: eps_r and RMS error of the identification data and of the validation."""
    shown = [("identification", scores.every_sample)]
    if scores.validation is not None:
        shown.append(("validation", scores.validation))
    if not any(math.isfinite(v) for _, s in shown for v in s.rms_per_joint):
        return []  # no joint predicted: no per-joint score
    table = Table(title="Per joint, on every sample")
    table.add_column("joint")
    for what, _ in shown:
        table.add_column(f"eps_r {what}", justify="right")
        table.add_column(f"RMS error {what}", justify="right")
    for j, name in enumerate(scores.joints):
        cells = [name]
        for _, score in shown:
            eps, rms = score.eps_r_per_joint[j], score.rms_per_joint[j]
            cells.append(f"{100 * eps:.2f} %" if math.isfinite(eps) else "-")
            cells.append(f"{rms:.4g} {scores.torque_units[j]}" if math.isfinite(rms) else "-")
        table.add_row(*cells)
    return [table]


def written_to(folder: Path) -> Text:
    """The output folder's line, printed with soft wrap so that the path is never cut."""
    return Text(f"written to {folder}")


def benchmark_table(
    result: Any, rows: Sequence[tuple[str, Sequence[str]]], paper: bool = False
) -> Table:
    """The comparison of the methods (Tables III, XI, XIV): one column a method.

    The caption says what the cond rows are over and, with ``paper``, what 'ours / paper' is.
    """
    from excit_cli.benchmarks.comparison.paper import paper_note

    caption = "cond: over the runs that pass the sampled judge."
    if paper:
        caption += " " + paper_note(result.scenario)
    table = Table(
        title=f"excit benchmark: {result.scenario} (co605, {result.settings.model})",
        caption=caption.strip(),
    )
    table.add_column("item")
    for m in result.methods:
        table.add_column(m.method, justify="right")
    for name, cells in rows:
        table.add_row(escape(name), *cells)
    return table


def robots_json(entries: Sequence[Any]) -> list[dict[str, Any]]:
    """The robots ``--robot`` can name, as ``excit robots --json`` prints them."""
    return [
        {
            "name": e.name,
            "source": e.source,
            "urdf": str(e.urdf) if e.urdf else None,
            "body_config": str(e.body_config) if e.body_config else None,
        }
        for e in entries
    ]


def robots_listing(entries: Sequence[Any]) -> Group:
    """The robots ``--robot`` can name and where their files are, each path whole on its line.

    A table would cut a long path to its column; these lines are printed with soft wrap, so a
    path longer than the terminal wraps there and copies as one.
    """
    lines = [Text("Robots", style="bold")]
    for e in entries:
        lines.append(Text.assemble((e.name, "bold"), f"  ({e.source})"))
        urdf = Text(str(e.urdf)) if e.urdf else Text("package not installed", style="red")
        lines.append(Text.assemble("  URDF         ", urdf))
        lines.append(Text(f"  body config  {e.body_config or '-'}"))
    return Group(*lines)


def gains_table(outcome: Any) -> Table:
    """excit calibrate's gains: nominal, fitted (std), whether the data determined them, and
    per joint the fit's eps_r and RMS residual [N m or N]; the fitted payload below."""
    payload = outcome.payload
    table = Table(title=f"drive gains (payload {payload.mass:g} kg)")
    for name in ("joint", "nominal k", "k", "std", "determined", "eps_r %", "RMS resid."):
        table.add_column(name, justify="left" if name == "joint" else "right")
    score, determined = outcome.score, outcome.calibration.determined
    for j, joint in enumerate(outcome.joints):
        std, eps, rms = outcome.gains_std[j], score.eps_r_per_joint[j], score.rms_per_joint[j]
        table.add_row(
            joint,
            f"{outcome.nominal[j]:.5g}",
            f"{outcome.gains[j]:.5g}",
            f"{std:.2g}" if math.isfinite(std) else "-",
            "yes" if determined[j] else "no (nominal kept)",
            f"{100 * eps:.2f}" if math.isfinite(eps) else "-",
            f"{rms:.3g}" if math.isfinite(rms) else "-",
        )
    consistent = "yes" if payload.physically_consistent else "NO"
    table.caption = (
        f"eps_r of the difference torques {100 * outcome.calibration.eps_r:.2f} %; payload com "
        f"{1000 * payload.com_distance:.0f} mm from {payload.frame}, physically "
        f"consistent: {consistent}"
    )
    return table


# The margin the "next" hint suggests for a first run on a real robot: a fraction of each bound.
SUGGESTED_MARGIN = 0.05


def next_steps(outcome: Any, folder: Path) -> Text:
    """What to do after ``excit optimize``: check, dry run, how long to record, then identify.

    Identification drops the first (settling) period and needs two whole periods after it, so
    at least 3 periods must be recorded; 5 average the noise down further.
    """
    settings, run = outcome.problem.settings, outcome.run
    period, cycles = settings.period, run.cycles
    coefficients = folder / "coefficients.yaml"
    dry_line = (
        f"dry run: play {folder / 'dry_run.csv'} ({run.dry_run.scale:g}x slower) first"
        if run.dry_run is not None
        else "dry run: --dry-run-scale 4 also writes the trajectory 4x slower, to play first"
    )
    margin = settings.margin
    margin_line = (
        f"margin: --margin {margin:g} keeps {100 * margin:g} % of each bound in reserve"
        if margin > 0
        else f"margin: --margin 0 lets joints reach their bounds exactly; on a real robot "
        f"--margin {SUGGESTED_MARGIN:g} keeps {100 * SUGGESTED_MARGIN:g} % of each bound for "
        "tracking error"
    )
    model = " --model payload" if settings.model == "payload" else ""
    lines = [
        f"  1. excit check {coefficients}",
        f"  2. {dry_line}",
        f"  3. record at least 3 periods of {period:g} s (5 are better; identify drops the "
        f"first): trajectory.csv holds {cycles}, --cycles 5 writes 5",
        f"  4. excit identify LOG.csv{model} --coefficients {coefficients}",
        f"  {margin_line}",
    ]
    return Text("\n").join([Text("next:", style="bold"), *map(Text, lines)])


@contextmanager
def stage_progress(console: Console, total: int, shown: bool) -> Iterator[Callable[[str], None]]:
    """A progress bar of a run's steps (step, its name, elapsed); yields the step's update.

    Shown only if ``shown`` and ``console`` is a terminal, from the first step (input errors
    stay one line), and cleared at the end.
    """
    progress = Progress(
        TextColumn("[bold]identify"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[step]}"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )
    task = progress.add_task("identify", total=total, step="")
    live = shown and console.is_terminal
    steps = 0

    def step(name: str) -> None:
        nonlocal steps
        if live and steps == 0:
            progress.start()
        progress.update(task, completed=steps, step=escape(name), refresh=live)
        steps += 1

    try:
        yield step
    finally:
        if live and steps:
            progress.stop()
