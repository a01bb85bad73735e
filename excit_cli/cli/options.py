"""Every option of the ``excit`` commands, declared once: its flag and its help text.

Each is an ``Annotated`` type whose metadata is the Typer option; each command's module gives
the defaults. Numbers inside an option's text are parsed by :mod:`excit_cli.options`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from excit_cli.choices import MAX_HARMONICS
from excit_cli.files.resources import DEFAULT_ROBOT

# Options of several commands.
Robot = Annotated[
    str | None,
    typer.Option(
        "--robot", help=f"Shipped robot name (see `excit robots`); default {DEFAULT_ROBOT}."
    ),
]
Urdf = Annotated[
    Path | None,
    typer.Option("--urdf", help="Any URDF file (needs --limits or --config).", dir_okay=False),
]
UrdfRecorded = Annotated[
    Path | None,
    typer.Option(
        "--urdf",
        help="Any URDF file (its limits: --limits, --config or the run record).",
        dir_okay=False,
    ),
]
UrdfAlone = Annotated[
    Path | None, typer.Option("--urdf", help="Any URDF file (instead of --robot).", dir_okay=False)
]
Limits = Annotated[
    Path | None,
    typer.Option("--limits", help="Joint-limits YAML (Table I / XIII style).", dir_okay=False),
]
Out = Annotated[Path, typer.Option("--out", help="Output directory.", file_okay=False)]
Seed = Annotated[int, typer.Option("--seed", help="Seed of every random choice.")]
Json = Annotated[bool, typer.Option("--json", help="Print the run report as JSON to stdout.")]
Model = Annotated[str, typer.Option("--model", help="body | payload.")]
PayloadFrame = Annotated[
    str | None,
    typer.Option("--payload-frame", help="Frame carrying the payload (default: last joint's)."),
]
Drives = Annotated[
    Path | None,
    typer.Option("--drives", help="Drives YAML (rotor inertia, friction); default: the robot's."),
]
Hold = Annotated[
    str | None,
    typer.Option(
        "--hold", help="Hold joints the limits leave out: joint=value,... (limits units)."
    ),
]
Plots = Annotated[
    bool,
    typer.Option("--plots/--no-plots", help="Write the PNG plots (--no-plots: pipelines, faster)."),
]
Config = Annotated[
    Path | None,
    typer.Option(
        "--config",
        help="Cell config YAML (schema excit.cell/1): robot, limits, drives, holds, payload "
        "frame, log format; options given here override it.",
        dir_okay=False,
    ),
]
IdentifyHold = Annotated[
    str | None,
    typer.Option(
        "--hold",
        help="Joints held still in the logs: joint=value,... (--units; not with --coefficients, "
        "which says what is held).",
    ),
]


# Options of one command.
Population = Annotated[
    int | None,
    typer.Option(
        help="TLBO population N_pop (default 15); with --optimizer cma-es, its lambda "
        "(default: from the budget)."
    ),
]
Iterations = Annotated[
    int | None,
    typer.Option(help="TLBO iterations N_iter (default 10; not with --evaluations)."),
]
Optimizer = Annotated[
    str,
    typer.Option(
        help="A registered optimiser: tlbo (the paper's), cma-es, ... (a wrong name lists them)."
    ),
]
Evaluations = Annotated[
    int | None,
    typer.Option(
        help="Evaluation budget, honoured exactly by every optimiser (default: TLBO's "
        "N_pop (1 + 2 N_iter), 315)."
    ),
]
InitRange = Annotated[float, typer.Option(help="Initial variables in [-r, r].")]
OptimizeHarmonics = Annotated[
    int, typer.Option(help=f"Fourier harmonics L (2 to {MAX_HARMONICS}).")
]
OptimizePeriod = Annotated[float, typer.Option(help="Trajectory period T_f [s].")]
SamplePeriod = Annotated[float, typer.Option(help="Sample spacing of H_b [s].")]
OutputPeriod = Annotated[
    float | None, typer.Option(help="Row spacing of trajectory.csv [s] (controller rate).")
]
Criterion = Annotated[str, typer.Option(help="cond | logdet | hadamard.")]
Margin = Annotated[float, typer.Option(help="Safety margin, a fraction of each bound.")]
Cycles = Annotated[int, typer.Option(help="Periods written to trajectory.csv.")]
MaxCond = Annotated[float | None, typer.Option(help="Exit 3 if cond(H_b) ends above this.")]
NormalizeColumns = Annotated[
    bool, typer.Option(help="Score H_b with unit-norm columns (report keeps plain cond).")
]
TimeBudget = Annotated[
    float | None, typer.Option(help="Stop the search after this many seconds [s].")
]
FromPose = Annotated[
    str | None,
    typer.Option(help="Current pose q1,q2,... (limits units): writes approach/retreat."),
]
DryRunScale = Annotated[
    float | None, typer.Option(help="Also write the trajectory slowed down by this factor.")
]
Processes = Annotated[
    int | None,
    typer.Option(
        help="Processes evaluating candidates (default: 2 for long runs where this "
        "process may use two cores); without --time-budget the result is the same for "
        "any number."
    ),
]
SimulateCoefficients = Annotated[
    Path, typer.Option("--coefficients", help="coefficients.yaml of the trajectory run.")
]
LogOut = Annotated[Path, typer.Option("--out", help="Log CSV to write.", dir_okay=False)]
Rate = Annotated[float, typer.Option(help="Controller sample rate [Hz].")]
Periods = Annotated[int, typer.Option(help="Whole periods logged.")]
PositionNoise = Annotated[float, typer.Option(help="Position noise std [rad or m] (0 to 1).")]
TorqueNoise = Annotated[
    float, typer.Option(help="Torque noise std, a fraction of each joint's RMS torque (0 to 10).")
]
PayloadMass = Annotated[float | None, typer.Option(help="Payload mass [kg] (0.001 to 10000).")]
PayloadCom = Annotated[
    str | None, typer.Option(help="Payload centre of mass x,y,z [m] in its frame.")
]
PayloadInertia = Annotated[
    str | None, typer.Option(help="Payload inertia about its com ixx,ixy,ixz,iyy,iyz,izz.")
]
Derivatives = Annotated[bool, typer.Option(help="Also log qd and qdd.")]
Jitter = Annotated[
    float,
    typer.Option(help="Field log: sample instants jitter uniformly by up to this [s], stamped."),
]
PositionQuantum = Annotated[
    float, typer.Option(help="Field log: position resolution [rad or m] (0: none).")
]
Gains = Annotated[
    str | None,
    typer.Option(help="Field log: drive gains k1,k2,...; torque columns hold torque / k."),
]
SimLoadFriction = Annotated[
    float,
    typer.Option(help="Field log: Coulomb friction + this fraction under the payload's load."),
]
LeadIn = Annotated[float, typer.Option(help="Field log: rest-to-rest lead-in into the motion [s].")]
Delay = Annotated[float, typer.Option(help="Field log: time at rest before the onset [s].")]
SinglePass = Annotated[
    bool,
    typer.Option(help="Field log: one pass (rate need not fit the period; ends at rest)."),
]
DamageLines = Annotated[
    int, typer.Option(help="Field log: truncate this many data lines (seeded), for tests.")
]
VelocityNoise = Annotated[
    float, typer.Option(help="Field log: noise std of logged qd (--derivatives) [rad/s or m/s].")
]
Logs = Annotated[
    list[Path],
    typer.Argument(
        help="Log(s) of the excitation: a log CSV, a UR RTDE recorder CSV, or a ROS 2 bag "
        "(its folder or .mcap file). LOG@START:END [s] or LOG@rows=FIRST:STOP (0-based data "
        "rows, the stop excluded) reads a window of it; so do --validate and --unloaded-log.",
        metavar="LOG",
    ),
]
IdentifyCoefficients = Annotated[
    Path | None, typer.Option(help="coefficients.yaml of the run (period, harmonics).")
]
IdentifyPeriod = Annotated[float | None, typer.Option(help="Trajectory period T_f [s].")]
IdentifyHarmonics = Annotated[
    int, typer.Option(help=f"Harmonics kept with --period (1 to {MAX_HARMONICS}).")
]
NonPeriodic = Annotated[
    bool,
    typer.Option(
        help="Butterworth + differences (with --coefficients: its robot and holds, not its period)."
    ),
]
Cutoff = Annotated[
    float | None,
    typer.Option(
        help="Low-pass cutoff for --non-periodic [Hz] (at least 0.01; default min(10, 0.2 x "
        "processed rate))."
    ),
]
Decimate = Annotated[
    int | None,
    typer.Option(
        "--decimate",
        help="--non-periodic: keep every Nth sample, 1 to 10000 (default: rate / (10 x cutoff), "
        "at least 1).",
    ),
]
SettlePeriods = Annotated[
    int, typer.Option(help="Periodic logs: whole periods dropped at the start (0 allowed).")
]
Velocities = Annotated[
    str | None,
    typer.Option(
        help="logged | differentiate: qd from the log's qd_<joint> columns, or from the "
        "positions (default differentiate; logged qd left out are warned about)."
    ),
]
SlowRows = Annotated[
    str | None,
    typer.Option(
        help="--non-periodic: drop | keep, in the fit, the rows where a moving joint is slower "
        "than the log's velocity resolution (default drop; eps_r scores every row)."
    ),
]
Validate = Annotated[Path | None, typer.Option(help="A log of another trajectory for eps_r.")]
UnloadedLog = Annotated[
    list[Path] | None, typer.Option(help="Same trajectory without the payload.")
]
BodyParameters = Annotated[
    Path | None, typer.Option(help="parameters.yaml of a body identification.")
]
Estimator = Annotated[str, typer.Option(help="lmi | ols | wls.")]
PriorWeight = Annotated[
    float, typer.Option(help="lmi's pull towards the URDF, relative to the weakest seen data.")
]
Offsets = Annotated[
    bool,
    typer.Option(
        "--offsets/--no-offsets",
        help="Fit one constant torque offset per joint (body), or its difference (payload "
        "difference fit, calibrate).",
    ),
]
Friction = Annotated[
    str,
    typer.Option(help="Body model's Coulomb friction: symmetric | asymmetric (per direction)."),
]
FrictionLoad = Annotated[
    bool | None,
    typer.Option(
        "--friction-load/--no-friction-load",
        help="Coulomb friction growing with the load torque, c |tau| sign(qd), two-step fit "
        "(default: on in identify's difference fit; off for body and calibrate).",
    ),
]
MaxEpsR = Annotated[
    float | None, typer.Option(help="Exit 3 if eps_r (fit or validation) ends above this.")
]
Units = Annotated[str, typer.Option(help="Log position units: rad | deg.")]
Columns = Annotated[
    str | None, typer.Option(help="Column mapping t=time,q_joint1=pos1,... (or indices).")
]
TorqueScale = Annotated[
    str | None,
    typer.Option(help="Per-joint gains k1,k2,... or a calibration.yaml (tau = k * logged value)."),
]
Start = Annotated[float | None, typer.Option(help="Use the log from this time [s].")]
End = Annotated[float | None, typer.Option(help="Use the log up to this time [s].")]
Trajectory = Annotated[
    Path,
    typer.Argument(
        help="coefficients.yaml (continuous time) or trajectory CSV.", metavar="TRAJECTORY"
    ),
]
CheckLimits = Annotated[
    Path | None,
    typer.Option(
        "--limits",
        help="Joint-limits YAML (default: the one the coefficients were optimised for).",
        dir_okay=False,
    ),
]
Scenario = Annotated[
    str,
    typer.Option(
        help="single-step | multistep | payload-1s | payload-5s | payload-20s (the paper's 20 s "
        "as evaluations) | payload-20s-wall (20 s of wall clock)."
    ),
]
Runs = Annotated[int, typer.Option(help="Seeded runs per method.")]
Methods = Annotated[str, typer.Option(help="Comma-separated: ours,cma-es,A1,A2,B1,B2,C1,C2.")]
Quick = Annotated[bool, typer.Option(help="A tiny payload scenario that still runs every method.")]
Paper = Annotated[bool, typer.Option(help="Show the paper's figures beside ours: 'ours / paper'.")]
HoldTolerance = Annotated[
    float | None,
    typer.Option(
        help="How far a held joint may be logged from its hold (--units; m if prismatic) "
        "[default: 0.01 rad, 0.01 m].",
        show_default=False,
    ),
]
PairTolerance = Annotated[
    float,
    typer.Option(help="Paired runs' RMS position mismatch allowed, a fraction of each range."),
]
UnloadedStart = Annotated[
    float | None, typer.Option(help="Read the unloaded log from this time, its clock [s].")
]
UnloadedEnd = Annotated[
    float | None, typer.Option(help="Read the unloaded log up to this time, its clock [s].")
]
LoadFriction = Annotated[
    bool,
    typer.Option(
        "--load-friction/--no-load-friction",
        help="Fit per-joint viscous and Coulomb friction differences (difference method).",
    ),
]
PayloadMassKnown = Annotated[
    float, typer.Option("--payload-mass", help="The known payload's mass [kg] (0.001 to 10000).")
]
PayloadComKnown = Annotated[
    str | None, typer.Option("--payload-com", help="Its centre of mass x,y,z [m], if known.")
]
MaxComDistance = Annotated[
    float | None,
    typer.Option(
        "--max-com-distance",
        help="Warn when the fitted com is farther than this from the payload frame [m] "
        "(default: a ball of the payload's mass at 100 kg/m^3; docs/manual.md).",
    ),
]
Loaded = Annotated[Path, typer.Argument(help="The log with the known payload.", metavar="LOADED")]
UnloadedRequired = Annotated[
    Path, typer.Option("--unloaded-log", help="The same trajectory without the payload.")
]
BenchmarkProcesses = Annotated[
    int,
    typer.Option(
        "--processes",
        help="Independent (method, seed) runs at a time, one process each (default 1); the "
        "results are the same for any number, except on a time budget (payload-20s-wall).",
    ),
]
Scheduler = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        help="Address of a running dask.distributed scheduler (tcp://HOST:8786): every "
        "(method, seed) run is one task on its workers, with the same results "
        "(pip install 'excit[cluster]').",
        metavar="ADDRESS",
    ),
]
Topic = Annotated[
    str, typer.Option(help="JointState topic of a ROS 2 bag log (a bag folder or .mcap file).")
]
# The two helps below name the registries' formats by hand: building them from
# formats.logs.LOG_READERS / formats.exports.EXPORT_FORMATS would import the readers (numpy)
# whenever the app is built, and `excit --help` imports no numpy; tests/test_help.py checks
# that each names every registered format.
LogFormat = Annotated[
    str | None,
    typer.Option(
        help="The logs' format, a registered one: csv, flobaroid, ros2-bag, rtde (a wrong name "
        "lists them; default: recognised from each log's contents)."
    ),
]
ExportFormat = Annotated[
    str,
    typer.Option(
        "--format",
        help="A registered format: ros2-yaml, ros2-bag, urscript (a wrong name lists them).",
    ),
]
ExportOut = Annotated[
    Path, typer.Option("--out", help="File to write (a folder for ros2-bag; must not exist).")
]
ExportCoefficients = Annotated[
    Path, typer.Argument(help="coefficients.yaml of an optimize run.", metavar="COEFFICIENTS")
]
ExportPeriod = Annotated[
    float | None,
    typer.Option(
        "--output-period",
        help="Controller period dt [s] (default 0.008; 0.002 for urscript, e-Series 500 Hz).",
    ),
]
BagTopic = Annotated[
    str | None,
    typer.Option(
        "--topic",
        help="ros2-bag: topic of the JointTrajectory message "
        "(default /joint_trajectory_controller/joint_trajectory).",
    ),
]
Storage = Annotated[str, typer.Option(help="ros2-bag storage: sqlite3 | mcap.")]
Lookahead = Annotated[
    float, typer.Option(help="urscript: servoj lookahead_time [s] (0.03 to 0.2).")
]
Gain = Annotated[float, typer.Option(help="urscript: servoj gain (100 to 2000).")]
