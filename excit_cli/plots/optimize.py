"""optimize's figures, written next to the trajectory, and the Agg set-up every figure shares
(matplotlib is imported only here)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.domain.limits import JointLimits
from excit_cli.trajectory.fourier import FourierCoefficients


def _pyplot() -> Any:
    # excit only writes PNG files, with Agg: an MPLBACKEND of the user's shell names a backend
    # for windows, and an unknown one failed matplotlib's import (a traceback)
    os.environ["MPLBACKEND"] = "Agg"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def warm_up() -> None:
    """Import what drawing needs (a process started early calls this while it waits)."""
    _pyplot()
    import matplotlib.backends.backend_agg  # noqa: F401  (savefig would import it)


def _save(plt: Any, fig: Any, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_trajectory(coeffs: FourierCoefficients, limits: JointLimits, path: Path) -> None:
    """q, qd, qdd of every moving joint over one period, bounds dashed, in file units."""
    plt = _pyplot()
    moving = limits.moving
    t = np.linspace(0.0, coeffs.period, 1201)
    q, qd, qdd = coeffs.evaluate(t)
    scale = limits.display_scale()
    fig, axes = plt.subplots(
        3, len(moving), figsize=(3.0 * len(moving), 7.0), squeeze=False, sharex=True
    )
    rows = (
        (q, limits.q_min, limits.q_max, 0),
        (qd, -limits.qd_max, limits.qd_max, 1),
        (qdd, -limits.qdd_max, limits.qdd_max, 2),
    )
    period = coeffs.period
    for col, k in enumerate(moving):
        units = limits.unit_names(k)
        for row, (values, lo, hi, u) in enumerate(rows):
            ax = axes[row, col]
            ax.plot(t, values[k] * scale[k], lw=1.2)
            bounds = [lo[k] * scale[k]] * 2, [hi[k] * scale[k]] * 2
            ax.plot(
                [0.0, period], bounds[0], [0.0, period], bounds[1], ls="--", c="tab:red", lw=0.8
            )
            ax.set_ylabel(f"{('q', 'qd', 'qdd')[row]} [{units[u]}]")
            if row == 0:
                ax.set_title(limits.joint_names[k], fontsize=9, y=1.0, pad=6.0)
            if row == 2:
                ax.set_xlabel("t [s]")
            ax.grid(alpha=0.3)
    axes[0, 0].set_xlim(0.0, period)  # shared: every column
    # fixed margins in inches instead of tight_layout, which draws the figure once more to
    # measure it (0.4 s of a 1.5 s command): left of every column its tick labels and y label
    label_in = max(0.53, *(ylabel_room(ax, 10.0) for ax in axes.flat))
    width, n = 3.0 * len(moving), len(moving)
    gap_in = label_in + 0.32  # the label's own height and a gap
    panel_in = (width - gap_in * n - 0.1) / n
    fig.subplots_adjust(
        left=gap_in / width, right=1 - 0.1 / width, bottom=0.07, top=0.95, wspace=gap_in / panel_in
    )
    for ax in axes.flat:
        ax.yaxis.set_label_coords(-label_in / panel_in, 0.5)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def ylabel_room(ax: Any, tick_pt: float) -> float:
    """The room [in] ``ax``'s tick labels take left of its panel ('-10000' at 10 pt: 0.7 in).

    Counted, not measured: matplotlib's automatic placement of titles and labels measures
    every tick label of the figure first (a fifth of the drawing time).

    Args:
        tick_pt: the tick labels' font size [pt].
    """
    labels = ax.yaxis.get_major_formatter().format_ticks(ax.get_yticks())
    widest = max((len(label) for label in labels), default=0)
    return widest * 0.7 * tick_pt / 72 + 0.12  # 0.7 em a character; tick, pad and a gap


class ConvergenceCurve(NamedTuple):
    """One run's convergence: the best criterion after each iteration or generation.

    Attributes:
        label: the optimiser ('TLBO', 'CMA-ES').
        evaluations: (k,) evaluations made at each point.
        best: (k,) best criterion value by then [-].
    """

    label: str
    evaluations: NDArray[np.intp]
    best: FloatArray


def plot_convergence(curves: Sequence[ConvergenceCurve], criterion: str, path: Path) -> None:
    """Best criterion against evaluations, one line per run: optimisers compare on one plot."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.0, 3.2))
    for curve in curves:
        ax.plot(curve.evaluations, curve.best, marker="o", markersize=3, label=curve.label)
    ax.set_xlabel("evaluations")
    ax.set_ylabel(f"best {criterion} [-]")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.subplots_adjust(left=0.16, right=0.97, bottom=0.15, top=0.96)  # tight_layout: a draw more
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_conds(
    methods: list[str],
    conds: list[FloatArray],
    feasible: list[NDArray[np.bool_]],
    title: str,
    path: Path,
) -> None:
    """Box plot of cond(H_b) of the feasible results of each method (benchmark).

    ``feasible``: the runs that pass the judge the box plot counts (the benchmark: sampled).
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    data = [c[ok] for c, ok in zip(conds, feasible, strict=True)]
    labels = [
        f"{m}\n({int(ok.sum())}/{len(c)})"
        for m, c, ok in zip(methods, conds, feasible, strict=True)
    ]
    ax.boxplot([d if d.size else [np.nan] for d in data], tick_labels=labels)
    ax.set_yscale("log")
    ax.set_ylabel("cond(H_b), runs meeting the sampled bounds [-]")
    ax.set_title(f"excit benchmark: {title}")
    ax.grid(alpha=0.3)
    _save(plt, fig, path)
