"""``excit identify`` as a library call, and its output files.

Files: ``parameters.yaml`` (schema excit.parameters/1), ``report.json``, ``torques.png``
(with ``--validate``) and, for a body identification by LMI, ``identified.urdf``.
"""

from __future__ import annotations

import hashlib
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from excit_cli import __version__
from excit_cli.choices import ESTIMATORS, MODELS
from excit_cli.commands.optimize import resolve_robot
from excit_cli.dynamics.drives import DriveValues, load_drives
from excit_cli.dynamics.inertia import URDF_NAMES, urdf_from_matrix
from excit_cli.dynamics.payload import payload_frame
from excit_cli.dynamics.regressor import DriveModel, standard_names, standard_parameters
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import ConfigError, LogError, SettingsError, UnknownChoiceError
from excit_cli.files.outputs import (
    atomic_outputs,
    finite_or_none,
    read_coefficients,
    report_json,
)
from excit_cli.files.yamlio import read_yaml
from excit_cli.identification.estimators import (
    STILL,
    BodyIdentification,
    PayloadIdentification,
    body_torques,
    hold_still,
    identify_body,
    identify_payload,
    relative_error,
)
from excit_cli.identification.lmi import pseudo_inertia
from excit_cli.identification.log_reader import JointLog, parse_columns, read_log
from excit_cli.identification.preprocess import ProcessedData, process_nonperiodic, process_periodic
from excit_cli.options import parse_numbers
from excit_cli.trajectory.fourier import check_harmonics_cap, check_period

FloatArray = NDArray[np.float64]
PARAMETERS_SCHEMA = "excit.parameters/1"
IDENTIFY_REPORT_SCHEMA = "excit.identify-report/1"
IDENTIFY_FILES = ("parameters.yaml", "report.json", "torques.png", "identified.urdf")


@dataclass(frozen=True)
class IdentifyRequest:
    """Everything ``excit identify`` is asked to do (see the CLI for each option)."""

    logs: tuple[Path, ...]
    robot: str | None = None
    urdf: Path | None = None
    model: str = "body"
    coefficients: Path | None = None
    period: float | None = None
    harmonics: int = 4
    non_periodic: bool = False
    cutoff: float = 10.0
    decimation: int = 10
    settle_periods: int = 1
    validate: Path | None = None
    unloaded_logs: tuple[Path, ...] = ()
    body_parameters: Path | None = None
    drives: Path | None = None
    payload_frame: str | None = None
    estimator: str = "lmi"
    out: Path = Path("excit-identify")
    units: str = "rad"
    columns: str | None = None
    torque_scale: str | None = None
    start: float | None = None
    end: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class IdentifyOutcome:
    """What a run produced: the estimate, the report and the files written."""

    body: BodyIdentification | None
    payload: PayloadIdentification | None
    report: dict[str, Any]
    files: tuple[Path, ...]


def _scale(text: str | None, n: int) -> list[float] | None:
    # the count is checked against the joints actually read (logs.py)
    return None if text is None else parse_numbers(text, "--torque-scale")


def _sha(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:  # in blocks: a log may be larger than the memory it may use
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def run_identify(request: IdentifyRequest) -> IdentifyOutcome:
    """Read, preprocess, identify, validate and write every output (all or nothing)."""
    started = time.perf_counter()
    if request.model not in MODELS:
        raise UnknownChoiceError("model", request.model, MODELS)
    if request.estimator not in ESTIMATORS:
        raise UnknownChoiceError("estimator", request.estimator, ESTIMATORS)
    if not request.logs:
        raise SettingsError("give at least one log file")
    modes = [request.coefficients is not None, request.period is not None, request.non_periodic]
    if sum(modes) != 1:
        raise SettingsError("give exactly one of --coefficients, --period or --non-periodic")
    if request.model == "body" and request.unloaded_logs:
        raise SettingsError("--unloaded-log is for --model payload")
    if request.period is not None:
        check_period(request.period)
        check_harmonics_cap(request.harmonics)
    robot, shipped_drives = resolve_robot(request.robot, request.urdf)
    names = robot.joint_names
    period, harmonics = request.period, request.harmonics
    held = None
    if request.coefficients is not None:
        coeffs = read_coefficients(request.coefficients, names)
        period, harmonics = coeffs.period, coeffs.harmonics
        held = np.all(coeffs.a == 0, axis=1) & np.all(coeffs.b == 0, axis=1)
    drives_path = request.drives or shipped_drives
    drive_values = (
        load_drives(drives_path, names)
        if drives_path is not None
        else DriveValues.zeros(robot.n_joints)
    )
    columns = parse_columns(request.columns) if request.columns else None
    scale = _scale(request.torque_scale, robot.n_joints)
    prismatic = list(robot.is_prismatic())

    def process(path: Path) -> ProcessedData:
        log = read_log(
            path,
            names,
            prismatic=prismatic,
            units=request.units,
            columns=columns,
            torque_scale=scale,
            start=request.start,
            end=request.end,
        )
        _check_torques_vary(log)
        if request.non_periodic:
            data = process_nonperiodic(log, request.cutoff, request.decimation)
        else:
            assert period is not None
            data = process_periodic(log, period, harmonics, request.settle_periods)
            _check_repeats(log, data, period, request.settle_periods)
        if held is not None:
            _check_moves(path, names, data, held)
        return data

    data = [process(p) for p in request.logs]
    unloaded = [process(p) for p in request.unloaded_logs] or None
    validation = process(request.validate) if request.validate is not None else None
    drives = DriveModel()
    body = payload = None
    if request.model == "body":
        body = identify_body(robot, data, request.estimator, drive_values, drives, held)
        fit = body.fit

        def predict(d: ProcessedData) -> FloatArray:
            assert body is not None
            return body.predict(robot, d)
    else:
        frame = payload_frame(robot, request.payload_frame)
        known = (
            read_body_parameters(request.body_parameters, robot, drives)
            if request.body_parameters is not None
            else standard_parameters(robot, drives, drive_values.as_standard())
        )
        payload = identify_payload(
            robot, data, frame, known, drives, unloaded, request.estimator, held
        )
        fit = payload.fit

        def predict(d: ProcessedData) -> FloatArray:
            assert payload is not None
            still = hold_still(d, payload.held)
            return body_torques(robot, still, known, drives) + payload.predict(robot, still)

    def errors(d: ProcessedData) -> tuple[float, FloatArray]:
        return relative_error(d.raw_tau, predict(d)[d.raw_index])

    eps, eps_joint = (float("nan"), np.full(robot.n_joints, np.nan))
    if unloaded is None:
        eps, eps_joint = errors(data[0]) if len(data) == 1 else _pooled(data, predict)
    report = _report(request, robot, data, fit, body, payload, eps, eps_joint, drives_path)
    files = ["parameters.yaml", "report.json"]
    out = request.out  # made only now (by atomic_outputs): a bad input leaves no folder
    with atomic_outputs(out, IDENTIFY_FILES) as stage:
        (stage / "parameters.yaml").write_text(parameters_yaml(robot, body, payload, drives))
        if validation is not None:
            v_eps, v_joint = errors(validation)
            report["validation"] = {
                "log": str(request.validate),
                "eps_r": v_eps,
                "eps_r_per_joint": _per_joint(names, v_joint),
            }
            from excit_cli.files.plots import plot_torques

            measured = validation.raw_tau
            predicted = predict(validation)[validation.raw_index]
            plot_torques(measured, predicted, names, validation.dt, stage / "torques.png")
            files.append("torques.png")
        if body is not None and body.fit.standard is not None:
            (stage / "identified.urdf").write_text(
                identified_urdf(robot, body.fit.standard, drives)
            )
            files.append("identified.urdf")
        report["total_time_s"] = time.perf_counter() - started
        (stage / "report.json").write_text(report_json(report))
    return IdentifyOutcome(body, payload, report, tuple(out / f for f in files))


# Positions of a periodic log repeat from period to period up to noise; a spread above this
# fraction of a joint's range means the period is not the log's (wrong --period/coefficients).
REPEAT_TOLERANCE = 0.02


def _check_repeats(log: Any, data: ProcessedData, period: float, settle: int) -> None:
    per = round(period / log.dt)
    start = settle * per
    whole = (len(log.t) - start) // per
    q = log.q[start : start + whole * per].reshape(whole, per, -1)
    spread = np.sqrt(np.mean((q - q.mean(axis=0)) ** 2, axis=(0, 1)))
    span = data.q.max(axis=0) - data.q.min(axis=0)
    moving = span > STILL
    bad = moving & (spread > REPEAT_TOLERANCE * np.where(moving, span, 1.0))
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise LogError(
            log.path,
            f"the positions do not repeat every {period:g} s ({log.joint_names[k]} differs by "
            f"{100 * spread[k] / span[k]:.0f} % of its range from period to period); is the "
            "period (--period or the coefficients file) the one this log was recorded with?",
        )


def _check_torques_vary(log: JointLog) -> None:
    """Refuse a log whose every torque column is constant: it says nothing of the dynamics."""
    flat = np.all(log.tau == log.tau[0], axis=0)
    if np.all(flat):
        raise LogError(
            log.path,
            f"every torque column is constant (tau_{log.joint_names[0]} is "
            f"{log.tau[0, 0]:g} throughout); a log whose torques are all zero or constant "
            "carries no information: check that the drives' torques were logged, or map "
            "their columns with --columns",
        )


def _check_moves(
    path: Path, names: tuple[str, ...], data: ProcessedData, held: NDArray[np.bool_]
) -> None:
    span = data.q.max(axis=0) - data.q.min(axis=0)
    still = ~held & (span < STILL)
    if np.any(still):
        k = int(np.flatnonzero(still)[0])
        raise LogError(
            path,
            f"{names[k]} should move (the coefficients give it a trajectory) but stays within "
            f"{span[k]:.2g} rad in the log; is this the log of that trajectory?",
        )


def _pooled(data: list[ProcessedData], predict: Any) -> tuple[float, FloatArray]:
    measured = np.vstack([d.raw_tau for d in data])
    predicted = np.vstack([predict(d)[d.raw_index] for d in data])
    return relative_error(measured, predicted)


def _per_joint(names: tuple[str, ...], values: FloatArray) -> dict[str, float | None]:
    return {n: finite_or_none(v) for n, v in zip(names, values, strict=True)}


def _report(
    request: IdentifyRequest,
    robot: Robot,
    data: list[ProcessedData],
    fit: Any,
    body: BodyIdentification | None,
    payload: PayloadIdentification | None,
    eps: float,
    eps_joint: FloatArray,
    drives_path: Path | None,
) -> dict[str, Any]:
    names = robot.joint_names
    report: dict[str, Any] = {
        "schema": IDENTIFY_REPORT_SCHEMA,
        "excit_version": __version__,
        "units": "SI (kg, m, s, N m); eps_r is a fraction",
        "inputs": {
            "urdf": {
                "path": str(robot.path),
                "sha256": robot.sha256(),
                "warnings": list(robot.warnings),
            },
            "logs": [{"path": str(p), "sha256": _sha(p)} for p in request.logs],
            "unloaded_logs": [{"path": str(p), "sha256": _sha(p)} for p in request.unloaded_logs],
            "coefficients": str(request.coefficients) if request.coefficients else None,
            "drives": str(drives_path) if drives_path else None,
            "body_parameters": str(request.body_parameters) if request.body_parameters else None,
        },
        "model": request.model,
        "estimator": fit.estimator,
        "solver": {
            "name": "clarabel" if fit.estimator == "lmi" else "lstsq",
            "status": fit.solver_status,
            "solve_time_s": fit.solve_time_s,
        },
        "preprocessing": {
            "method": data[0].method,
            "periods_averaged": [d.periods for d in data],
            "noise_var_per_joint": [_per_joint(names, d.noise_var) for d in data],
        },
        "cond": finite_or_none(fit.cond),
        "n_parameters": len(fit.values),
        "residual_rms_per_joint": _per_joint(names, fit.residual_rms),
        "eps_r": finite_or_none(eps),
        "eps_r_per_joint": _per_joint(names, eps_joint),
        "total_time_s": None,
    }
    if body is not None:
        report["physically_consistent"] = body.consistent
        if body.link_min_eig is not None:
            report["pseudo_inertia_min_eig"] = _per_joint(names, body.link_min_eig)
        report["held_fixed"] = [n for k, n in enumerate(names) if body.limits.fixed[k]]
    if payload is not None:
        std = payload.summary_std()
        report["payload"] = {
            "frame": payload.frame.name,
            "method": payload.method,
            "mass": payload.mass,
            "mass_std": float(std["mass"][0]),
            "com": payload.com.tolist(),
            "com_std": std["com"].tolist(),
            "inertia_com": _inertia_dict(payload.inertia_com),
            "physically_consistent": bool(
                np.linalg.eigvalsh(pseudo_inertia(payload.fit.values))[0] > 0
            ),
        }
    return report


def _inertia_dict(m: FloatArray) -> dict[str, float]:
    return dict(zip(URDF_NAMES, map(float, urdf_from_matrix(m)), strict=True))


def _links(robot: Robot, standard: FloatArray, drives: DriveModel) -> dict[str, Any]:
    """Per joint body: mass [kg], com [m], inertia about the com [kg m^2], drives."""
    from excit_cli.identification.estimators import _inertia_about_com

    width = drives.per_joint()
    out = {}
    for j, name in enumerate(robot.joint_names):
        pi = standard[width * j : width * j + 10]
        entry: dict[str, Any] = {"mass": float(pi[0])}
        if pi[0] > 0:
            entry["com"] = (pi[1:4] / pi[0]).tolist()
            entry["inertia"] = _inertia_dict(_inertia_about_com(pi))
        for k, drive in enumerate(drives.drive_names()):
            entry[{"Ia": "armature", "fv": "viscous", "fc": "coulomb", "fo": "offset"}[drive]] = (
                float(standard[width * j + 10 + k])
            )
        out[name] = entry
    return out


def parameters_yaml(
    robot: Robot,
    body: BodyIdentification | None,
    payload: PayloadIdentification | None,
    drives: DriveModel,
) -> str:
    """The identified parameters (schema excit.parameters/1)."""
    doc: dict[str, Any] = {"schema": PARAMETERS_SCHEMA}
    if body is not None:
        fit = body.fit
        doc.update(
            {
                "model": "body",
                "estimator": fit.estimator,
                "units": {
                    "base": "SI per parameter: M kg, MX.. kg m, XX.. kg m^2, Ia kg m^2 (kg), "
                    "fv N m s/rad (N s/m), fc N m (N)",
                    "rel_std_percent": "%",
                    "links": "mass kg, com m (joint frame), inertia kg m^2 about the com",
                },
                "base": {
                    n: {"value": float(v), "rel_std_percent": finite_or_none(s)}
                    for n, v, s in zip(fit.names, fit.values, fit.rel_std_percent, strict=True)
                },
            }
        )
        if fit.standard is not None:
            doc["standard_order"] = list(standard_names(robot.n_joints, drives))
            doc["standard"] = [float(v) for v in fit.standard]
            doc["links"] = _links(robot, fit.standard, drives)
    if payload is not None:
        std = payload.summary_std()
        fit = payload.fit
        doc.update(
            {
                "model": "payload",
                "estimator": fit.estimator,
                "frame": payload.frame.name,
                "units": {
                    "mass": "kg",
                    "com": "m (payload frame)",
                    "inertia": "kg m^2 about the com, payload-frame axes",
                    "parameters": "M kg, MX..MZ kg m, XX..ZZ kg m^2 about the frame origin",
                    "rel_std_percent": "%",
                },
                "mass": {
                    "value": payload.mass,
                    "rel_std_percent": finite_or_none(100 * std["mass"][0] / abs(payload.mass)),
                },
                "com": {"value": payload.com.tolist(), "std": std["com"].tolist()},
                "inertia": {
                    "value": _inertia_dict(payload.inertia_com),
                    "std": dict(
                        zip(
                            URDF_NAMES,
                            map(float, std["inertia"]),
                            strict=True,
                        )
                    ),
                },
                "parameters": [float(v) for v in fit.values],
            }
        )
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def read_body_parameters(path: Path, robot: Robot, drives: DriveModel) -> FloatArray:
    """The standard parameters of a previous body identification (parameters.yaml).

    Raises:
        ConfigError: not a body parameters file with standard parameters for this robot.
    """
    data = read_yaml(path)
    expected = list(standard_names(robot.n_joints, drives))
    if (
        not isinstance(data, dict)
        or data.get("schema") != PARAMETERS_SCHEMA
        or data.get("model") != "body"
        or "standard" not in data
    ):
        raise ConfigError(
            path,
            "not a body parameters file with standard parameters "
            "(identify the body with --estimator lmi first)",
        )
    if data.get("standard_order") != expected:
        raise ConfigError(
            path,
            f"its parameters are for another robot or drive model "
            f"({len(data.get('standard_order') or [])} parameters, expected "
            f"{len(expected)})",
        )
    return np.asarray(data["standard"], dtype=np.float64)


def identified_urdf(robot: Robot, standard: FloatArray, drives: DriveModel) -> str:
    """The robot's URDF with every joint body's inertial and dynamics replaced.

    Pinocchio merges links attached by fixed joints into their parent joint's body, so the
    identified inertia goes on the joint's child link and the merged links lose theirs.
    """
    from excit_cli.identification.estimators import _inertia_about_com

    tree = ET.parse(robot.path)
    root = tree.getroot()
    joints = {j.get("name"): j for j in root.findall("joint")}
    links = {lk.get("name"): lk for lk in root.findall("link")}
    fixed_children: dict[str, list[str]] = {}
    for j in joints.values():
        if j.get("type") == "fixed":
            parent, child = j.find("parent"), j.find("child")
            if parent is not None and child is not None:
                fixed_children.setdefault(str(parent.get("link")), []).append(
                    str(child.get("link"))
                )
    width = drives.per_joint()
    for k, name in enumerate(robot.joint_names):
        joint = joints[name]
        child_el = joint.find("child")
        assert child_el is not None
        link = links[str(child_el.get("link"))]
        pi = standard[width * k : width * k + 10]
        for old in link.findall("inertial"):
            link.remove(old)
        stack = list(fixed_children.get(str(link.get("name")), []))
        while stack:  # merged links: their mass is inside the identified body now
            merged = links[stack.pop()]
            for old in merged.findall("inertial"):
                merged.remove(old)
            stack += fixed_children.get(str(merged.get("name")), [])
        inertial = ET.SubElement(link, "inertial")
        com = pi[1:4] / pi[0]
        ET.SubElement(inertial, "origin", xyz=" ".join(f"{v:.12g}" for v in com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=f"{pi[0]:.12g}")
        ic = _inertia_dict(_inertia_about_com(pi))
        ET.SubElement(inertial, "inertia", attrib={key: f"{v:.12g}" for key, v in ic.items()})
        names = drives.drive_names()
        if "fv" in names:
            dyn = joint.find("dynamics")
            if dyn is None:
                dyn = ET.SubElement(joint, "dynamics")
            dyn.set("damping", f"{standard[width * k + 10 + names.index('fv')]:.12g}")
            dyn.set("friction", f"{standard[width * k + 10 + names.index('fc')]:.12g}")
    ET.indent(tree)
    return (
        '<?xml version="1.0"?>\n<!-- identified by excit '
        + __version__
        + ": inertial and dynamics replaced -->\n"
        + ET.tostring(root, encoding="unicode")
        + "\n"
    )
