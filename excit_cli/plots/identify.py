"""Figures of ``excit identify``: torques with residuals, parameters with uncertainty.

The ``*_job`` functions run in the command's process: they take arrays the command computed
anyway (no prediction is made again here) and return :class:`PlotJob` s of plain, picklable
values, which :mod:`excit_cli.plots.process` draws, usually in a child process that
imported matplotlib while the logs were read and the fit solved. The ``plot_*`` functions
draw; matplotlib is imported inside them (through :mod:`excit_cli.plots.optimize`).

Titles, labels and margins are placed by hand (in inches): matplotlib's automatic placement
and ``tight_layout`` measure every tick label, which cost more than the drawing itself.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.plots.process import PlotJob

if TYPE_CHECKING:  # the drawing child imports this module: nothing of the robot or the fit
    from excit_cli.dynamics.robot import Robot
    from excit_cli.identification.estimators import BodyIdentification
    from excit_cli.identification.payload_fit import PayloadIdentification

MODULE = "excit_cli.plots.identify"
WIDTH_IN, DPI = 9.0, 90  # torques.png: 810 px wide
LEFT_IN, RIGHT_IN = 0.75, 0.15  # margins of the torque panels [in]
LABEL_IN = 0.55  # y labels' centre left of the panels [in]
_PANEL_STYLE = {
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "axes.grid": True,
    "grid.alpha": 0.3,
}
# Bins of the display envelope: 4 per pixel column of a torque panel (one per column leaves
# a noise band's thin lines lighter than the tens of overlapping ones of every sample).
COLUMNS = 4 * (int((WIDTH_IN - LEFT_IN - RIGHT_IN) * DPI) + 1)


# A child's torque figure made and drawn once while it waits, for this many joints (co605's,
# the default robot's): its axes and ticks exist, which is most of a first draw's cost.
PREPARED_JOINTS = 6
_prepared: dict[int, tuple[Any, Any]] = {}


def warm_up() -> None:
    """Import matplotlib and prepare a torque figure (:data:`PREPARED_JOINTS` joints) by
    drawing it once, into memory, with stand-in data: a process's first figure pays for
    loading fonts and the PNG writer, and each new figure for making its axes and ticks
    (0.2 s of torques.png's 0.35 s); a child does that while the command reads and solves.
    The figure of a command with as many joints reuses those axes (its data and texts are
    all set anew), another joint count makes its own."""
    import io

    from excit_cli.plots.optimize import _pyplot, warm_up

    warm_up()
    plt = _pyplot()
    n = PREPARED_JOINTS
    t = np.linspace(0.0, 20.0, 200)
    fig, axes = _torque_axes(plt, n)
    for ax in axes[:, 0]:
        ax.plot(t, np.sin(t), label="x")
        ax.set_title("x", fontsize=9, loc="left", y=1.0, pad=3.0)
        ax.set_ylabel("x", fontsize=8)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle("x", fontsize=10)
    fig.canvas.draw()  # the ticks made (at DPI, as saved), no PNG encoded
    for ax in axes[:, 0]:
        for line in list(ax.lines):
            line.remove()
        ax.relim()  # the stand-in data's limits forgotten, the view a new panel's
        ax.set_ylim(0.0, 1.0)
        ax.set_autoscaley_on(True)
        ax.set_title("", loc="left")
    axes[0, 0].get_legend().remove()
    _prepared[n] = fig, axes
    panel = plt.subplots(figsize=(2.0, 2.0))[1]  # parameters.png's texts
    _symlog(panel, 1e-3)
    panel.set_yticks([0.0], ["x"], fontsize=6)
    panel.figure.savefig(io.BytesIO(), dpi=DPI, format="png")
    plt.close(panel.figure)


def _torque_axes(plt: Any, n: int) -> tuple[Any, Any]:
    """The figure and (2 n, 1) panels of a torque figure: the prepared one, else new."""
    if n in _prepared:
        return _prepared.pop(n)
    # tick sizes and grids as the axes are made: set afterwards, every tick is restyled
    with plt.rc_context(_PANEL_STYLE):
        return plt.subplots(
            2 * n,
            1,
            figsize=(WIDTH_IN, 2.1 * n + 0.8),
            dpi=DPI,
            sharex=True,
            squeeze=False,
            gridspec_kw={"height_ratios": [3, 1] * n},
        )


def display_envelope(values: FloatArray, columns: int = COLUMNS) -> tuple[FloatArray, FloatArray]:
    """Rows of ``values`` reduced for display: per bin its min and max, in their order.

    A line through these points covers, in every pixel column, the same vertical extent as
    the line through every sample (a spike or a residual band looks the same), with 2 points
    per column instead of tens. Logs with at most ``2 columns`` rows are returned whole.

    Args:
        values: (K, n) samples, one column per series; NaN series stay NaN.
        columns: bins wanted (at least the pixel columns the panel is wide).

    Returns:
        (m,) positions [samples, fractional] and (m, n) values at them: each bin's first
        extreme at its start, the other at its middle (both within one pixel column).
    """
    rows = values.shape[0]
    if rows <= 2 * columns:
        return np.arange(rows, dtype=float), values
    per = -(-rows // columns)  # ceiling: bins of `per` rows, the last padded with its last row
    bins = -(-rows // per)
    padded = np.concatenate([values, np.repeat(values[-1:], bins * per - rows, axis=0)])
    blocks = padded.reshape(bins, per, values.shape[1])
    low, high = np.argmin(blocks, axis=1), np.argmax(blocks, axis=1)
    low_v = np.take_along_axis(blocks, low[:, None, :], axis=1)[:, 0, :]
    high_v = np.take_along_axis(blocks, high[:, None, :], axis=1)[:, 0, :]
    low_first = low <= high
    pairs = np.stack(
        [np.where(low_first, low_v, high_v), np.where(low_first, high_v, low_v)], axis=1
    )
    start = per * np.arange(bins, dtype=float)
    middle = np.minimum(start + 0.5 * per, rows - 1.0)
    return np.stack([start, middle], axis=1).reshape(-1), pairs.reshape(2 * bins, -1)


def torques_job(
    path: Path,
    title: str,
    measured: FloatArray,
    predicted: FloatArray,
    robot: Robot,
    dt: float,
    labels: tuple[str, str] | None = None,
) -> tuple[PlotJob, FloatArray]:
    """The job drawing :func:`plot_identify_torques`, and the (n,) per-joint eps_r it shows.

    Args:
        measured, predicted: (K, n) raw torque samples and the fit's prediction at them
            [N m or N] (logs one after the other); of a difference fit, the loaded minus
            unloaded torques and the fitted difference.
        dt: step [s] of the raw samples.
        labels: the legend's names of the two (default 'measured', 'predicted').
    """
    from excit_cli.identification.estimators import relative_error

    eps_joint = relative_error(measured, predicted)[1]
    at, shown = display_envelope(np.hstack([measured, predicted, measured - predicted]))
    n = measured.shape[1]
    units = tuple("N" if p else "N m" for p in robot.is_prismatic())
    traces = (dt * at, shown[:, :n], shown[:, n : 2 * n], shown[:, 2 * n :])
    legend = labels or ("measured", "predicted")
    args = (*traces, robot.joint_names, units, eps_joint, legend, title, path)
    return PlotJob("plot_identify_torques", args, MODULE), eps_joint


def plot_identify_torques(
    t: FloatArray,
    measured: FloatArray,
    predicted: FloatArray,
    residual: FloatArray,
    joint_names: tuple[str, ...],
    units: tuple[str, ...],
    eps_joint: FloatArray,
    labels: tuple[str, str],
    title: str,
    path: Path,
) -> None:
    """Per joint: measured and predicted torque, and below it the residual, eps_r in the title.

    Args:
        t: (m,) times [s] of the rows (a display envelope: :func:`display_envelope`).
        measured, predicted, residual: (m, n) torques [N m or N]; a joint predicted NaN (never
            moved) shows the measured torque only.
        units: (n,) 'N m' or 'N' per joint.
        eps_joint: (n,) eps_r per joint (fraction; NaN: not fitted).
        labels: the legend's names of ``measured`` and ``predicted``.
        title: what the log is ("identification log x.csv", "validation log y.csv").
    """
    from excit_cli.plots.optimize import _pyplot, ylabel_room

    plt = _pyplot()
    n = len(joint_names)
    height = 2.1 * n + 0.8
    fig, axes = _torque_axes(plt, n)
    for k, name in enumerate(joint_names):
        top, bottom = axes[2 * k, 0], axes[2 * k + 1, 0]
        top.plot(t, measured[:, k], lw=0.6, color="tab:blue", label=labels[0])
        if bool(np.all(np.isfinite(predicted[:, k]))):
            top.plot(t, predicted[:, k], lw=0.8, color="tab:orange", label=labels[1])
            bottom.plot(t, residual[:, k], lw=0.5, color="tab:red")
        eps = eps_joint[k]
        shown = f"eps_r {100 * eps:.2f} %" if np.isfinite(eps) else "not fitted (held)"
        top.set_title(f"{name}: {shown}", fontsize=9, loc="left", y=1.0, pad=3.0)
        top.set_ylabel(f"tau [{units[k]}]", fontsize=8)
        bottom.set_ylabel(f"resid. [{units[k]}]", fontsize=8)
        for ax in (top, bottom):  # by hand (plots.ylabel_room), clear of the tick labels
            label_in = max(LABEL_IN, ylabel_room(ax, 7.0))
            ax.yaxis.set_label_coords(-label_in / (WIDTH_IN - LEFT_IN - RIGHT_IN), 0.5)
    # on the first joint with both lines (a held first joint has only the measured one)
    predicted_joints = [k for k in range(n) if bool(np.all(np.isfinite(predicted[:, k])))]
    axes[2 * (predicted_joints or [0])[0], 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10, y=1 - 0.12 / height, va="top")
    _place(fig, height, 2 * n, (0.55, 0.55, 0.33))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _place(fig: Any, height: float, rows: int, inches: tuple[float, float, float]) -> None:
    """Margins in inches: (top, bottom, gap between rows) of a column of ``rows`` panels."""
    top, bottom, gap = inches
    room = height - top - bottom  # panels and gaps
    mean = (room - gap * (rows - 1)) / rows  # mean panel height [in]
    fig.subplots_adjust(
        left=LEFT_IN / WIDTH_IN,
        right=1 - RIGHT_IN / WIDTH_IN,
        top=1 - top / height,
        bottom=bottom / height,
        hspace=gap / mean,
    )


def parameters_job(
    path: Path,
    robot: Robot,
    body: BodyIdentification | None,
    payload: PayloadIdentification | None,
    prior: FloatArray | None,
) -> PlotJob:
    """The job drawing parameters.png of a body (base, and standard with prior-set marks) or
    payload fit.

    Args:
        prior: the standard parameters lmi was pulled towards (body with lmi), else None.
    """
    from excit_cli.dynamics.regressor import standard_names
    from excit_cli.files.parameters import parameter_std, prior_set

    if payload is not None:
        fit = payload.fit
        args: tuple[Any, ...] = (fit.names, fit.values, parameter_std(fit), "payload parameters")
        return PlotJob("plot_parameters", (*args, path), MODULE)
    assert body is not None
    fit = body.fit
    standard = None
    if fit.standard is not None and prior is not None:
        names = standard_names(robot.n_joints, body.drives)
        standard = (names, fit.standard, prior_set(body.base.regroup), prior)
    title = f"base parameters ({fit.estimator})"
    args = (fit.names, fit.values, parameter_std(fit), title, path, standard)
    return PlotJob("plot_parameters", args, MODULE)


def plot_parameters(
    names: tuple[str, ...],
    values: FloatArray,
    std: FloatArray,
    title: str,
    path: Path,
    standard: tuple[tuple[str, ...], FloatArray, NDArray[np.bool_], FloatArray] | None = None,
) -> None:
    """Each parameter with a +-2 std bar (symmetric-log axis); prior-set values marked.

    Filled markers: the value is more than 3 std from 0; hollow: zero within its uncertainty.

    Args:
        names, values, std: the base (or payload) parameters, SI, and their std.
        standard: for an lmi body fit, (names, values, prior_set, prior) of the standard
            parameters: a second panel with every value the prior set (not the data) marked
            and the prior's values beside them.
    """
    from excit_cli.plots.optimize import _pyplot

    plt = _pyplot()
    labels = [names] + ([standard[0]] if standard is not None else [])
    height = 0.17 * max(len(n) for n in labels) + 1.6
    fig, axes = plt.subplots(1, len(labels), figsize=(6.0 * len(labels), height), squeeze=False)
    ax = axes[0, 0]
    _errorbars(ax, names, values, std)
    ax.set_title(f"{title}: value +- 2 std (SI)", fontsize=9, y=1.0, pad=6.0)
    if standard is not None:
        _standard_panel(axes[0, 1], *standard)
    for panel, (ax, shown) in enumerate(zip(axes[0], labels, strict=True)):
        # left of each panel: its longest y tick label (about 0.55 em per character)
        size = 6 if panel == 0 else 5
        left = 0.2 + 0.55 * size / 72 * max((len(n) for n in shown), default=1)
        width = 6.0 * len(labels)
        ax.set_position(
            [(6.0 * panel + left) / width, 0.4 / height, (5.85 - left) / width, 1 - 0.75 / height]
        )
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


_SUPERSCRIPT = str.maketrans(
    "-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079"
)


def decade_label(value: float, _position: object = None) -> str:
    """A symlog tick's label, '-10⁻⁵' in Unicode superscripts (what matplotlib writes in
    mathtext, whose parser costs 10 ms a label); a tick off the decades in plain digits."""
    if value == 0:
        return "0"
    exponent = round(float(np.log10(abs(value))))
    if not np.isclose(abs(value), 10.0**exponent, rtol=1e-9):
        return f"{value:g}".replace("-", "\u2212")
    sign = "\u2212" if value < 0 else ""
    return f"{sign}10{str(exponent).translate(_SUPERSCRIPT)}"


def _symlog(ax: Any, linthresh: float) -> None:
    from matplotlib.ticker import FuncFormatter

    ax.set_xscale("symlog", linthresh=linthresh)
    ax.xaxis.set_major_formatter(FuncFormatter(decade_label))


def _linthresh(values: FloatArray) -> float:
    finite = np.abs(values[np.isfinite(values) & (values != 0)])
    return float(max(np.min(finite), 1e-6 * np.max(finite))) if finite.size else 1.0


def _errorbars(ax: Any, names: tuple[str, ...], values: FloatArray, std: FloatArray) -> None:
    y = np.arange(len(names))[::-1]
    clear = np.abs(values) > 3.0 * std
    ax.errorbar(values, y, xerr=2.0 * std, fmt="none", ecolor="tab:gray", lw=0.8)
    ax.plot(values[clear], y[clear], "o", color="tab:blue", ms=3.5, label="> 3 std from 0")
    ax.plot(
        values[~clear],
        y[~clear],
        "o",
        mfc="none",
        color="tab:blue",
        ms=3.5,
        label="zero within 3 std",
    )
    _value_axis(ax, y, names, 6, np.concatenate([values, std]))


def _standard_panel(
    ax: Any,
    names: tuple[str, ...],
    values: FloatArray,
    prior_set: NDArray[np.bool_],
    prior: FloatArray,
) -> None:
    y = np.arange(len(names))[::-1]
    ax.plot(prior, y, "|", color="tab:gray", ms=6, label="prior (URDF, drives file)")
    ax.plot(values[~prior_set], y[~prior_set], "o", color="tab:blue", ms=3, label="set by data")
    ax.plot(
        values[prior_set],
        y[prior_set],
        "x",
        color="tab:orange",
        ms=4,
        label="set by the prior: torques cannot separate it",
    )
    ax.set_title("standard parameters (lmi), SI", fontsize=9, y=1.0, pad=6.0)
    _value_axis(ax, y, names, 5, np.concatenate([values, prior]))


def _value_axis(
    ax: Any, y: NDArray[np.intp], names: tuple[str, ...], name_pt: float, shown: FloatArray
) -> None:
    """A panel of named values: names down the side, a symmetric-log value axis fitting
    ``shown``, zero marked, the legend."""
    ax.set_yticks(y, names, fontsize=name_pt)
    _symlog(ax, _linthresh(shown))
    ax.axvline(0.0, color="k", lw=0.5)
    ax.grid(alpha=0.3, axis="x")
    ax.tick_params(axis="x", labelsize=7)
    ax.legend(fontsize=7, loc="lower right")
