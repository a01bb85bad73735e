"""``report.json`` of ``excit identify`` (schema excit.identify-report/1; keys: docs/files.md)."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.robot import Robot
from excit_cli.files.outputs import finite_or_none
from excit_cli.files.parameters import inertia_dict
from excit_cli.formats.log_window import log_file
from excit_cli.identification.alignment import Alignment
from excit_cli.identification.estimators import BodyIdentification, Score
from excit_cli.identification.lmi import pseudo_inertia
from excit_cli.identification.payload_fit import PayloadIdentification
from excit_cli.identification.preprocess import ProcessedData
from excit_cli.identification.preprocess_options import preprocessing_details
from excit_cli.identification.uncertainty import Uncertainty
from excit_cli.regular import hash_file
from excit_cli.version import __version__

IDENTIFY_REPORT_SCHEMA = "excit.identify-report/1"


class Identification(Protocol):
    """The estimate a report describes: a body or a payload identification."""

    @property
    def body(self) -> BodyIdentification | None: ...

    @property
    def payload(self) -> PayloadIdentification | None: ...

    @property
    def fit(self) -> Any: ...


def _sha(path: Path) -> str:
    """sha256 of a file; of a folder (a ROS 2 bag), of its files' names and bytes in order."""
    digest = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for item in files:
        if path.is_dir():
            digest.update(str(item.relative_to(path)).encode() + b"\0")
        hash_file(digest, item)
    return digest.hexdigest()


def per_joint(names: tuple[str, ...], values: FloatArray) -> dict[str, float | None]:
    """Per-joint values keyed by joint name, NaN and infinities as None (JSON null)."""
    return {n: finite_or_none(v) for n, v in zip(names, values, strict=True)}


def score_entry(names: tuple[str, ...], score: Score) -> dict[str, Any]:
    """``eps_r``, ``eps_r_per_joint`` and ``rms_error_per_joint`` [N m or N] of a score."""
    return {
        "eps_r": finite_or_none(score.eps_r),
        "eps_r_per_joint": per_joint(names, score.eps_r_per_joint),
        "rms_error_per_joint": per_joint(names, score.rms_per_joint),
    }


def input_files(
    robot: Robot,
    logs: Sequence[Path],
    unloaded_logs: Sequence[Path],
    coefficients: Path | None,
    drives: Path | None,
    body_parameters: Path | None,
) -> dict[str, Any]:
    """The report's ``inputs``: paths, and sha256 of the URDF and of every log."""
    return {
        "urdf": {
            "path": str(robot.path),
            "sha256": robot.sha256(),
            "warnings": list(robot.warnings),
        },
        "logs": [{"path": str(p), "sha256": _sha(log_file(p))} for p in logs],
        "unloaded_logs": [{"path": str(p), "sha256": _sha(log_file(p))} for p in unloaded_logs],
        "coefficients": str(coefficients) if coefficients else None,
        "drives": str(drives) if drives else None,
        "body_parameters": str(body_parameters) if body_parameters else None,
    }


def identify_report(
    robot: Robot,
    inputs: dict[str, Any],
    model: str,
    data: list[ProcessedData],
    estimate: Identification,
    scores: tuple[Score, Score],
) -> dict[str, Any]:
    """The run report; ``total_time_s`` is None until the caller fills it in.

    Args:
        inputs: the :func:`input_files` section.
        data: the processed identification logs.
        estimate: the identification, with its fit (values, cond, residuals, solver).
        scores: the fit's score on every sample of the identification logs, and on the
            samples of the rows the fit used.
    """
    names, fit = robot.joint_names, estimate.fit
    report: dict[str, Any] = {
        "schema": IDENTIFY_REPORT_SCHEMA,
        "excit_version": __version__,
        "units": "SI (kg, m, s, N m); eps_r is a fraction",
        "inputs": inputs,
        "model": model,
        "estimator": fit.estimator,
        "solver": {
            "name": "clarabel" if fit.estimator == "lmi" else "lstsq",
            "status": fit.solver_status,
            "solve_time_s": fit.solve_time_s,
            "iterations": fit.iterations,
            "attempts": list(fit.attempts),
            "retried": len(fit.attempts) > 1,
        },
        "preprocessing": {
            "method": data[0].method,
            "periods_averaged": [d.periods for d in data],
            "noise_var_per_joint": [per_joint(names, d.noise_var) for d in data],
            **preprocessing_details(data),
        },
        "cond": finite_or_none(fit.cond),
        "n_parameters": len(fit.values),
        "residual_rms_per_joint": per_joint(names, fit.residual_rms),
        **score_entry(names, scores[0]),
        "eps_r_fitted_rows": score_entry(names, scores[1]),
        "torque_units": {
            n: "N" if p else "N m" for n, p in zip(names, robot.is_prismatic(), strict=True)
        },
        "total_time_s": None,
    }
    if fit.uncertainty is not None:
        dt = float(np.median(np.diff(data[0].t))) if len(data[0].t) > 1 else float("nan")
        report["uncertainty"] = uncertainty_entry(fit.uncertainty, names, estimate, dt)
    body, payload = estimate.body, estimate.payload
    if body is not None:
        report["physically_consistent"] = body.consistent
        if body.link_min_eig is not None:
            report["pseudo_inertia_min_eig"] = per_joint(names, body.link_min_eig)
        report["held_fixed"] = [n for k, n in enumerate(names) if body.limits.fixed[k]]
    if payload is not None:
        report["payload"] = _payload_report(payload)
    return report


def alignment_report(alignments: Sequence[Alignment], names: tuple[str, ...]) -> Any:
    """The report's ``alignment``: one pair's dict, or a list of them for several pairs."""
    entries = [
        {
            "lag_s": a.lag_s,
            "onsets_s": {"loaded": a.onsets_s[0], "unloaded": a.onsets_s[1]},
            "window_s": list(a.window_s),
            "rms_position_mismatch": per_joint(names, a.rms_mismatch),
            "motion_range": per_joint(names, a.motion_range),
            "tolerance_fraction": a.tolerance,
            "units": "s; positions in rad (revolute) or m (prismatic)",
        }
        for a in alignments
    ]
    return entries[0] if len(entries) == 1 else entries


def uncertainty_entry(
    uncertainty: Uncertainty, names: tuple[str, ...], estimate: Identification, dt: float
) -> dict[str, Any]:
    """The report's ``uncertainty``: how the stated std were found (identification.uncertainty).

    Args:
        dt: the processed grid's sample period [s].
    """
    rows = estimate.payload.rows if estimate.payload is not None else None
    if rows is None and estimate.body is not None:
        rows = estimate.body.limits.moving
    moving = tuple(names[j] for j in rows) if rows is not None else ()
    inflation = uncertainty.inflation[np.isfinite(uncertainty.inflation)]
    return {
        "method": "larger of the textbook covariance and a HAC sandwich (Bartlett window)",
        "window_s": uncertainty.bandwidth * dt,
        "residual_correlation_time_s": {
            n: float(c * dt) for n, c in zip(moving, uncertainty.correlation_time, strict=False)
        },
        "std_over_textbook": {
            "median": float(np.median(inflation)) if inflation.size else None,
            "max": float(np.max(inflation)) if inflation.size else None,
        },
        "units": "s; std_over_textbook a ratio",
    }


def _payload_report(payload: PayloadIdentification) -> dict[str, Any]:
    std = payload.summary_std()
    out = _payload_values(payload, std)
    if payload.eps_r is not None:
        out["eps_r"] = payload.eps_r
    if payload.fit.uncertainty is not None:
        textbook = payload.summary_std(payload.fit.uncertainty.textbook[:10, :10])
        out["mass_std_textbook"] = float(textbook["mass"][0])
        out["com_std_textbook"] = textbook["com"].tolist()
        out["std_note"] = (
            "mass_std/com_std: the larger of the textbook std (*_std_textbook, independent "
            "residuals) and the std robust to a residual correlated in time (report's uncertainty)"
        )
    if payload.friction is not None:
        f = payload.friction
        out["friction_difference"] = {
            name: {
                "viscous": float(f.viscous[i]),
                "viscous_std": float(f.viscous_std[i]),
                "coulomb": float(f.coulomb[i]),
                "coulomb_std": float(f.coulomb_std[i]),
                **(
                    {}
                    if f.load is None or f.load_std is None
                    else {"load": float(f.load[i]), "load_std": float(f.load_std[i])}
                ),
            }
            for i, name in enumerate(f.joints)
        }
        out["friction_difference_units"] = (
            "viscous N m s/rad (N s/m), coulomb N m (N), load N m per N m of load torque"
        )
    return out


def _payload_values(payload: PayloadIdentification, std: dict[str, FloatArray]) -> dict[str, Any]:
    return {
        "frame": payload.frame.name,
        "method": payload.method,
        "mass": payload.mass,
        "mass_std": float(std["mass"][0]),
        "com": payload.com.tolist(),
        "com_std": std["com"].tolist(),
        "inertia_com": inertia_dict(payload.inertia_com),
        "physically_consistent": bool(
            np.linalg.eigvalsh(pseudo_inertia(payload.fit.values))[0] > 0
        ),
    }
