"""``report.json`` of ``excit identify`` (schema excit.identify-report/1; keys: docs/files.md).

The report is serialised from typed records (:class:`IdentifyInputs`, :class:`ProcessedLog`, the
fit, its scores), once, when it is written; ``excit calibrate``'s report uses the same ones.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.robot import Robot
from excit_cli.files.outputs import finite_or_none
from excit_cli.files.parameters import inertia_dict
from excit_cli.files.run_record import FileRef
from excit_cli.formats.log_window import log_file
from excit_cli.identification.alignment import Alignment
from excit_cli.identification.estimators import BodyIdentification, Score, Scores
from excit_cli.identification.lmi import pseudo_inertia
from excit_cli.identification.payload_fit import PayloadIdentification
from excit_cli.identification.preprocess import ProcessedData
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


@dataclass(frozen=True)
class IdentifyInputs:
    """What a run read (the report's ``inputs``).

    Attributes:
        urdf: the URDF read; urdf_sha256: of its bytes; urdf_warnings: what its check found.
        logs, unloaded_logs: each log as given (a window ``@...`` kept) and its sha256 (a
            ROS 2 bag folder's: of its files' names and bytes in order).
        coefficients, drives, body_parameters: the files of these options (None: not read).
    """

    urdf: Path
    urdf_sha256: str
    urdf_warnings: tuple[str, ...]
    logs: tuple[FileRef, ...]
    unloaded_logs: tuple[FileRef, ...]
    coefficients: Path | None
    drives: Path | None
    body_parameters: Path | None

    def entry(self) -> dict[str, Any]:
        """The report's ``inputs``."""
        return {
            "urdf": {
                "path": str(self.urdf),
                "sha256": self.urdf_sha256,
                "warnings": list(self.urdf_warnings),
            },
            "logs": [{"path": str(f.path), "sha256": f.sha256} for f in self.logs],
            "unloaded_logs": [
                {"path": str(f.path), "sha256": f.sha256} for f in self.unloaded_logs
            ],
            "coefficients": str(self.coefficients) if self.coefficients else None,
            "drives": str(self.drives) if self.drives else None,
            "body_parameters": str(self.body_parameters) if self.body_parameters else None,
        }


def input_files(
    robot: Robot,
    logs: Sequence[Path],
    unloaded_logs: Sequence[Path],
    coefficients: Path | None,
    drives: Path | None,
    body_parameters: Path | None,
) -> IdentifyInputs:
    """The files a run read, the URDF and every log hashed now."""
    return IdentifyInputs(
        robot.path,
        robot.sha256(),
        tuple(robot.warnings),
        tuple(FileRef(p, _sha(log_file(p))) for p in logs),
        tuple(FileRef(p, _sha(log_file(p))) for p in unloaded_logs),
        coefficients,
        drives,
        body_parameters,
    )


@dataclass(frozen=True)
class ProcessedLog:
    """What the report says of one processed log (a summary: no arrays but the noise).

    Attributes:
        method: 'periodic' or 'non-periodic'.
        periods: whole periods averaged (0 for non-periodic).
        noise_var: (n,) variance of one raw torque sample per joint [(N m)^2 or N^2].
        velocities: 'logged' or 'differentiated', where qd came from.
        cutoff: the low-pass cutoff [Hz] (None: periodic); decimation: samples per kept one.
        skipped_count, skipped_lines: the log's rows skipped as unreadable, and their lines.
        samples: raw samples eps_r scores; rows: processed rows; slow_rows: rows slower than
            the velocity resolution (None: periodic); rows_left_out: of the fit.
        grid_step: the processed grid's median sample period [s] (NaN: a single row).
    """

    method: str
    periods: int
    noise_var: FloatArray
    velocities: str
    cutoff: float | None
    decimation: int
    skipped_count: int
    skipped_lines: tuple[int, ...]
    samples: int
    rows: int
    slow_rows: int | None
    rows_left_out: int
    grid_step: float

    @classmethod
    def of(cls, data: ProcessedData) -> ProcessedLog:
        """The summary of a processed log."""
        t = data.t
        return cls(
            data.method,
            data.periods,
            data.noise_var,
            data.velocities,
            data.cutoff,
            data.decimation,
            data.skipped_count,
            tuple(data.skipped_lines),
            int(data.raw_tau.shape[0]),
            int(t.shape[0]),
            data.slow_rows if data.method == "non-periodic" else None,
            data.rows_left_out,
            float(np.median(np.diff(t))) if len(t) > 1 else float("nan"),
        )

    def row_counts(self) -> dict[str, int | None]:
        """The log's rows: ``samples`` (raw samples scored by eps_r), ``rows`` (processed
        rows), ``slow_rows`` (null for a periodic log) and ``rows_left_out`` (of the fit)."""
        return {
            "samples": self.samples,
            "rows": self.rows,
            "slow_rows": self.slow_rows,
            "rows_left_out": self.rows_left_out,
        }


def preprocessing_details(logs: Sequence[ProcessedLog]) -> dict[str, Any]:
    """The report's preprocessing entries beyond method and noise: per identification log,
    the cutoff [Hz] and decimation of a single run, where qd came from, skipped rows, and
    its rows (:meth:`ProcessedLog.row_counts`)."""
    details: dict[str, Any] = {"velocities": [d.velocities for d in logs]}
    if logs and logs[0].method == "non-periodic":
        details["cutoff_hz"] = [d.cutoff for d in logs]
        details["decimation"] = [d.decimation for d in logs]
    details["skipped_rows"] = [
        {"count": d.skipped_count, "lines": list(d.skipped_lines)} for d in logs
    ]
    details["rows"] = [d.row_counts() for d in logs]
    return details


def identify_report(
    inputs: IdentifyInputs,
    model: str,
    logs: Sequence[ProcessedLog],
    estimate: Identification,
    scores: Scores,
) -> dict[str, Any]:
    """The run report but its pairing, warnings, validation and time (which the caller adds).

    Args:
        logs: the processed identification logs.
        estimate: the identification, with its fit (values, cond, residuals, solver).
        scores: the fit's scores (on every sample of the identification logs, and on the
            samples of the rows the fit used), with the joints and their torque units.
    """
    names, fit = scores.joints, estimate.fit
    report: dict[str, Any] = {
        "schema": IDENTIFY_REPORT_SCHEMA,
        "excit_version": __version__,
        "units": "SI (kg, m, s, N m); eps_r is a fraction",
        "inputs": inputs.entry(),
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
            "method": logs[0].method,
            "periods_averaged": [d.periods for d in logs],
            "noise_var_per_joint": [per_joint(names, d.noise_var) for d in logs],
            **preprocessing_details(logs),
        },
        "cond": finite_or_none(fit.cond),
        "n_parameters": len(fit.values),
        "residual_rms_per_joint": per_joint(names, fit.residual_rms),
        **score_entry(names, scores.every_sample),
        "eps_r_fitted_rows": score_entry(names, scores.fitted_rows),
        "torque_units": dict(zip(names, scores.torque_units, strict=True)),
        "total_time_s": None,
    }
    if fit.uncertainty is not None:
        report["uncertainty"] = uncertainty_entry(
            fit.uncertainty, names, estimate, logs[0].grid_step
        )
    body, payload = estimate.body, estimate.payload
    if body is not None:
        report["physically_consistent"] = body.consistent
        if body.link_min_eig is not None:
            report["pseudo_inertia_min_eig"] = per_joint(names, body.link_min_eig)
        report["held_fixed"] = [n for k, n in enumerate(names) if body.limits.fixed[k]]
    if payload is not None:
        report["payload"] = _payload_report(payload)
    return report


def validation_entry(
    path: Path, names: tuple[str, ...], score: Score, processed: ProcessedLog
) -> dict[str, Any]:
    """The report's ``validation``: the log, its score on every sample and its rows."""
    return {"log": str(path), **score_entry(names, score), "rows": processed.row_counts()}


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
    textbook = payload.textbook_std()
    if textbook is not None:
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
