"""Scores and least-squares baselines of the real-data benchmark (:mod:`real_data`).

Every score is taken on every raw sample of the validation log (``raw_tau``, the prediction at
its nearest processed row, as excit's eps_r takes it) and only on the joints that move.
Baselines: numpy lstsq on excit's base regressor (the same held joints, base set, filtering
and Coulomb smoothing as excit's fit), over every processed row of the identification logs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.base_params import select_base_parameters
from excit_cli.dynamics.observation import ObservationPlan
from excit_cli.dynamics.regressor import DriveModel, coulomb_sign
from excit_cli.dynamics.robot import Robot
from excit_cli.files.outputs import finite_or_none
from excit_cli.identification.estimators import BodyIdentification, hold_still, relative_error
from excit_cli.identification.preprocess import ProcessedData

Metric = Callable[[FloatArray, FloatArray], float]


@dataclass(frozen=True)
class Scored:
    """A model's prediction of a validation log, scored.

    Attributes:
        eps_r: ||tau_m - tau_p|| / ||tau_m|| over every sample and moving joint.
        eps_r_per_joint: (n,) the same per joint (NaN: a held joint).
        rms_per_joint: (n,) RMS residual per joint [N m or N] (NaN: a held joint).
        authors_metric: the data set's authors' metric on this prediction (a fraction).
        eps_r_low_passed: eps_r against the processed (low-passed) torques on the processed
            rows, for authors who score against filtered torques.
        offsets: (n_moving,) the fitted constant offsets [N m], for the fits that have them.
    """

    eps_r: float
    eps_r_per_joint: FloatArray
    rms_per_joint: FloatArray
    authors_metric: float
    eps_r_low_passed: float
    offsets: FloatArray | None = None

    def as_dict(self) -> dict[str, Any]:
        """results.json's entry: a figure that is not finite (a held joint's) is null."""
        return {
            "eps_r": finite_or_none(self.eps_r),
            "eps_r_per_joint": [finite_or_none(float(v)) for v in self.eps_r_per_joint],
            "rms_per_joint": [finite_or_none(float(v)) for v in self.rms_per_joint],
            "authors_metric": finite_or_none(self.authors_metric),
            "eps_r_low_passed": finite_or_none(self.eps_r_low_passed),
            "offsets": None if self.offsets is None else self.offsets.tolist(),
        }


def score(
    validation: ProcessedData,
    predicted: FloatArray,
    metric: Metric,
    offsets: FloatArray | None = None,
) -> Scored:
    """Scores of ``predicted`` (M, n), on the processed rows, against every raw sample."""
    measured = validation.raw_tau
    at_raw = predicted[validation.raw_index]
    eps, per_joint = relative_error(measured, at_raw)
    used = np.all(np.isfinite(at_raw), axis=0)
    rms = np.full(measured.shape[1], np.nan)
    rms[used] = np.sqrt(np.mean((measured[:, used] - at_raw[:, used]) ** 2, axis=0))
    authors = metric(measured[:, used], at_raw[:, used])
    low_passed = relative_error(validation.tau[:, used], predicted[:, used])[0]
    return Scored(eps, per_joint, rms, authors, low_passed, offsets)


@dataclass(frozen=True)
class _Design:
    """How a baseline's regressor is built: the plan plus which extra columns per joint."""

    plan: ObservationPlan
    rows: np.ndarray
    width: tuple[float, ...]
    offset: bool
    asymmetric: bool

    def matrix(self, data: ProcessedData) -> FloatArray:
        a = self.plan(data.q, data.qd, data.qdd)
        m, nr = data.q.shape[0], len(self.rows)
        extra = []
        if self.offset:
            extra.append(np.tile(np.eye(nr), (m, 1)))
        if self.asymmetric:
            # fc+ and fc- apart: fc sign(qd) + d |sign(qd)|, d per joint
            width = np.asarray(self.width)[self.rows] if self.width else None
            s = np.abs(coulomb_sign(data.qd[:, self.rows], width))
            extra.append((s[:, :, None] * np.eye(nr)[None]).reshape(m * nr, nr))
        return np.asarray(np.hstack([a, *extra]), dtype=np.float64)


def _fit_and_score(
    design: _Design,
    ident: list[ProcessedData],
    validation: ProcessedData,
    metric: Metric,
) -> Scored:
    a = np.vstack([design.matrix(d) for d in ident])
    y = np.concatenate([d.tau[:, design.rows].ravel() for d in ident])
    x = np.linalg.lstsq(a, y, rcond=None)[0]
    predicted = np.full(validation.tau.shape, np.nan)
    predicted[:, design.rows] = (design.matrix(validation) @ x).reshape(-1, len(design.rows))
    nr = len(design.rows)
    n_base = design.plan(validation.q[:1], validation.qd[:1], validation.qdd[:1]).shape[1]
    # with the |sign| columns too, offset and direction share the constant: not shown
    offsets = x[n_base : n_base + nr] if design.offset and not design.asymmetric else None
    return score(validation, predicted, metric, offsets)


def least_squares_scores(
    robot: Robot,
    body: BodyIdentification,
    ident: list[ProcessedData],
    validation: ProcessedData,
    metric: Metric,
    diagnose: bool = False,
    ident_fast: list[ProcessedData] | None = None,
) -> dict[str, Scored]:
    """Plain LS and LS with an offset per joint (with ``diagnose``, more variants).

    The base set and held joints are excit's fit's (``body``); the drive columns are the
    default ones (rotor inertia, viscous, Coulomb smoothed as excit's), whatever options the
    excit run had, so the baseline stays the same plain least squares.
    """
    limits = body.limits
    rows = limits.moving
    held = {int(k): float(limits.fixed_value[k]) for k in np.flatnonzero(limits.fixed)}
    width = body.drives.coulomb_width
    # explicit: the baseline stays plain whatever identify's defaults become
    drives = DriveModel(armature=True, friction=True, offset=False, coulomb_width=width)
    base = select_base_parameters(robot, limits, drives)
    plan = ObservationPlan.build(robot, rows, base.columns, drives, held)

    def still(data: list[ProcessedData]) -> list[ProcessedData]:
        return [hold_still(d, limits.fixed, limits.fixed_value) for d in data]

    ident, (val,) = still(ident), still([validation])
    variants = {"LS": (False, False), "LS + offset": (True, False)}
    if diagnose:
        variants["LS + offset + asym. Coulomb"] = (True, True)
    out = {
        name: _fit_and_score(_Design(plan, rows, width, off, asym), ident, val, metric)
        for name, (off, asym) in variants.items()
    }
    if diagnose and ident_fast is not None:
        design = _Design(plan, rows, width, True, False)
        out["LS + offset, slow rows out"] = _fit_and_score(design, still(ident_fast), val, metric)
    return out
