"""Sanity gates of an identification: warnings an engineer should read, and ``--max-eps-r``.

Warnings (report.json's top-level ``warnings``, and ``warning: ...`` lines on the terminal):

- eps_r of the fit or of the validation above :data:`EPS_R_WARNING` (10 %);
- a joint whose eps_r is more than :data:`JOINT_OUTLIER` (5) times the median of the others';
- cond of the data's regressor H_b above :data:`COND_WARNING` (1e3);
- a residual that is systematic rather than noise (:func:`model_error_warnings`): a model
  error; the stated std already cover the residual's correlation, not a bias it may bring;
- a hint on ``--units`` when the fit is poor (eps_r above 10 %) and the same fit with the
  positions read in the other unit (a cheap unweighted refit) is far better (its eps_r below
  :data:`UNITS_BETTER` of ours).

``--max-eps-r X`` fails the run (exit 3, after every output is written, as ``--max-cond`` does
for optimize) when the worst of the fit's and the validation's eps_r is above X. Both are the
report's ``eps_r``: on every sample, the rows the fit left out included.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.drives import DriveValues
from excit_cli.dynamics.regressor import DriveModel
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import ExcitError, SettingsError
from excit_cli.identification.estimators import Held, Score, identify_body, relative_error
from excit_cli.identification.preprocess import ProcessedData
from excit_cli.identification.uncertainty import Uncertainty, residual_structure
from excit_cli.options import PRIOR_WEIGHT

EPS_R_WARNING = 0.10  # [-]
JOINT_OUTLIER = 5.0  # [-] a joint's eps_r against the median of the others'
COND_WARNING = 1e3  # [-]
UNITS_BETTER = 1.0 / 3.0  # [-] the other unit's eps_r relative to ours, to hint at --units
LOAD_SHARE = 0.1  # [-] a residual this much explained by |tau| sign(qd) names the load friction


class FitQuality(NamedTuple):
    """What the gates judge of an identification (report.json's ``eps_r``,
    ``eps_r_per_joint``, ``cond`` and ``validation``, before they are written).

    Attributes:
        eps_r: the fit's eps_r on every sample of the identification logs [-] (NaN: unknown).
        eps_r_per_joint: the same by joint name (NaN: a joint not fitted).
        cond: cond(H_b) of the data [-] (NaN: unknown).
        validation: the validation log's score, or None without one.
        difference: a payload difference fit (its eps_r has its own warning, with the causes
            that fit has).
    """

    eps_r: float
    eps_r_per_joint: Mapping[str, float]
    cond: float
    validation: tuple[float, Mapping[str, float]] | None = None
    difference: bool = False

    @classmethod
    def of(
        cls,
        names: tuple[str, ...],
        fit: Score,
        cond: float,
        validation: Score | None = None,
        difference: bool = False,
    ) -> FitQuality:
        """The quality of a fit's score over ``names`` and of the validation's, if any."""
        checked = None if validation is None else (validation.eps_r, by_joint(names, validation))
        return cls(fit.eps_r, by_joint(names, fit), cond, checked, difference)


def by_joint(names: tuple[str, ...], score: Score) -> dict[str, float]:
    """A score's eps_r [-] by joint name (NaN: a joint not fitted)."""
    return dict(zip(names, map(float, score.eps_r_per_joint), strict=True))


def _finite(value: Any) -> float | None:
    return float(value) if isinstance(value, int | float) and np.isfinite(value) else None


def _eps_warnings(what: str, eps: float, per_joint: Mapping[str, float]) -> list[str]:
    out = []
    overall = _finite(eps)
    if overall is not None and overall > EPS_R_WARNING:
        out.append(
            f"eps_r of the {what} is {100 * overall:.1f} %, above {100 * EPS_R_WARNING:.0f} %: "
            "the model does not explain the torques (units, torque scale, drives, period?)"
        )
    return out + joint_outlier_warnings(what, per_joint)


def joint_outlier_warnings(what: str, per_joint: Mapping[str, float]) -> list[str]:
    """A warning per joint whose eps_r is above :data:`JOINT_OUTLIER` times the median of the
    others' (``per_joint``: eps_r [-] by joint name, NaN for a joint not fitted)."""
    out = []
    values = {k: _finite(v) for k, v in per_joint.items()}
    seen = {k: v for k, v in values.items() if v is not None}
    for name, value in seen.items():
        others = [v for k, v in seen.items() if k != name]
        if not others:
            continue
        median = float(np.median(others))
        if median > 0 and value > JOINT_OUTLIER * median:
            out.append(
                f"{name}: eps_r of the {what} is {100 * value:.2f} %, more than "
                f"{JOINT_OUTLIER:g}x the other joints' median ({100 * median:.2f} %)"
            )
    return out


def quality_warnings(quality: FitQuality) -> list[str]:
    """The eps_r and cond warnings of a finished fit (identification and validation)."""
    out = (
        []
        if quality.difference
        else _eps_warnings("identification data", quality.eps_r, quality.eps_r_per_joint)
    )
    if quality.validation is not None:
        out += _eps_warnings("validation", *quality.validation)
    cond = _finite(quality.cond)
    if cond is not None and cond > COND_WARNING:
        out.append(
            f"cond of the data's H_b is {cond:.3g}, above {COND_WARNING:.0e}: some parameters "
            "are barely excited (their std says which); optimise the trajectory for them"
        )
    return out


def worst_eps_r(quality: FitQuality) -> float | None:
    """The larger of the fit's and the validation's eps_r (None if neither is known)."""
    values = [_finite(quality.eps_r)]
    if quality.validation is not None:
        values.append(_finite(quality.validation[0]))
    known = [v for v in values if v is not None]
    return max(known) if known else None


def eps_r_gate_failed(quality: FitQuality, max_eps_r: float | None) -> bool:
    """``--max-eps-r``: True when the worst eps_r is above it (or unknown)."""
    if max_eps_r is None:
        return False
    worst = worst_eps_r(quality)
    return worst is None or worst > max_eps_r


def in_other_units(
    data: ProcessedData, revolute: NDArray[np.bool_], to_units: str
) -> ProcessedData:
    """The processed data as if the log's positions had been read in ``to_units``.

    Reading, averaging, filtering and differentiating are linear, so the revolute joints'
    q, qd and qdd are only scaled (by 180 / pi from deg to rad, pi / 180 the other way).
    """
    factor = np.degrees(1.0) if to_units == "rad" else np.radians(1.0)
    scale = np.where(np.asarray(revolute, dtype=bool), factor, 1.0)
    return dataclasses.replace(data, q=data.q * scale, qd=data.qd * scale, qdd=data.qdd * scale)


def units_hint(
    units: str,
    eps: float,
    refit_eps: Callable[[str], float],
) -> list[str]:
    """A warning naming ``--units`` when the other unit fits far better (only if eps_r > 10 %).

    Args:
        units: the ``--units`` of the run ('rad' or 'deg').
        eps: the fit's eps_r.
        refit_eps: eps_r of the same fit with the positions in the unit it is given.
    """
    if not (np.isfinite(eps) and eps > EPS_R_WARNING):
        return []
    other = "rad" if units == "deg" else "deg"
    try:
        theirs = refit_eps(other)
    except (ExcitError, np.linalg.LinAlgError, ValueError):  # a hint only: no refit, no hint
        return []
    if not (np.isfinite(theirs) and theirs < UNITS_BETTER * eps):
        return []
    return [
        f"--units {units} looks wrong: read in {other}, the same log fits with eps_r "
        f"{100 * theirs:.2f} % instead of {100 * eps:.1f} %; try --units {other}"
    ]


def body_units_refit(
    robot: Robot,
    data: list[ProcessedData],
    drive_values: DriveValues,
    drives: DriveModel,
    held: Held | None,
) -> Callable[[str], float]:
    """For :func:`units_hint`: eps_r of an OLS body fit of ``data`` read in another unit."""
    revolute = ~robot.is_prismatic()

    def refit(units: str) -> float:
        other = [in_other_units(d, revolute, units) for d in data]
        body = identify_body(robot, other, "ols", drive_values, drives, held)
        measured = np.vstack([d.raw_tau for d in other])
        predicted = np.vstack([body.predict(robot, d)[d.raw_index] for d in other])
        return relative_error(measured, predicted)[0]

    return refit


def units_warnings(
    model: str, units: str, eps: float, inputs: Any, data: list[ProcessedData]
) -> list[str]:
    """The ``--units`` hint of a run (body model only; ``inputs``: identify's loaded inputs)."""
    if model != "body":
        return []
    refit = body_units_refit(inputs.robot, data, inputs.drive_values, inputs.drives, inputs.held)
    return units_hint(units, eps, refit)


def check_gate_options(prior_weight: float, max_eps_r: float | None) -> None:
    """Refuse a ``--prior-weight`` outside :data:`~excit_cli.options.PRIOR_WEIGHT` and a
    non-positive ``--max-eps-r``."""
    PRIOR_WEIGHT.check(prior_weight, "--prior-weight")
    if max_eps_r is not None and not (np.isfinite(max_eps_r) and max_eps_r > 0):
        raise SettingsError(
            f"--max-eps-r must be a positive fraction (e.g. 0.05), got {max_eps_r:g}"
        )


def model_error_warnings(
    names: tuple[str, ...],
    data: ProcessedData,
    residual: FloatArray,
    predicted: FloatArray,
    uncertainty: Uncertainty | None,
    load_hint: str | None,
) -> list[str]:
    """One warning if the residual of a joint is systematic (identification.uncertainty).

    Args:
        names: the robot's joints.
        data: the first log, processed: its grid, cutoff and velocities.
        residual, predicted: (M, n) on its grid, measured minus predicted torques and the
            prediction [N m or N] (NaN columns: joints not fitted).
        uncertainty: how the stated std were found (their widening is quoted).
        load_hint: the option that would fit a load-dependent friction (None: it is fitted).
    """
    used = np.flatnonzero(np.all(np.isfinite(residual), axis=0))
    if len(data.t) < 16 or used.size == 0:
        return []
    rate = 1.0 / float(np.median(np.diff(data.t)))
    measured = residual[:, used] + predicted[:, used]
    found = residual_structure(residual[:, used], measured, rate, data.cutoff)
    hit = [k for k in range(len(used)) if found.structured[k]]
    if not hit:
        return []
    joints = ", ".join(f"{names[used[k]]} ({found.ratio[k]:.0f}x)" for k in hit)
    text = (
        f"the residual of {joints} is systematic, not noise (its power below "
        f"{found.band_hz:.2g} Hz, the motion's band, over its level above): a model error the "
        "fit does not carry"
    )
    if uncertainty is not None and np.isfinite(uncertainty.inflation).any():
        widest = float(np.nanmax(uncertainty.inflation))
        text += f"; the std are widened for it (up to {widest:.1f}x) but a bias it brings is not"
    share = [
        _load_share(residual[:, used[k]], predicted[:, used[k]], data.qd[:, used[k]]) for k in hit
    ]
    best = int(np.argmax(share))
    if load_hint is not None and share[best] > LOAD_SHARE:
        text += (
            f"; {100 * share[best]:.0f} % of {names[used[hit[best]]]}'s follows its load torque: "
            f"try {load_hint}"
        )
    return [text]


def _load_share(residual: FloatArray, predicted: FloatArray, qd: FloatArray) -> float:
    """The fraction of a residual that |tau| sign(qd) explains beyond a constant and sign(qd)
    (what the fit's offset and Coulomb columns already span)."""
    sign = np.sign(qd)
    base = np.column_stack([np.ones_like(qd), sign])
    load = np.abs(predicted) * sign

    def rest(y: FloatArray) -> FloatArray:
        return np.asarray(y - base @ np.linalg.lstsq(base, y, rcond=None)[0])

    r, x = rest(residual), rest(load)
    total, column = float(r @ r), float(x @ x)
    if total <= 0 or column <= 0:
        return 0.0
    return float((r @ x) ** 2 / (total * column))
