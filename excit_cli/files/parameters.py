"""``parameters.yaml`` (schema excit.parameters/1), ``identified.urdf`` and
``identified.drives.yaml`` (schema excit.drives/1): what ``excit identify`` writes, and the body
parameters a payload identification reads back.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.base_params import BaseParameters
from excit_cli.dynamics.drives import SCHEMA as DRIVES_SCHEMA
from excit_cli.dynamics.inertia import URDF_NAMES, inertia_about_com, urdf_from_matrix
from excit_cli.dynamics.regressor import DriveModel, standard_names
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import ConfigError
from excit_cli.files.outputs import finite_or_none
from excit_cli.identification.estimators import BodyIdentification
from excit_cli.identification.payload_fit import PayloadIdentification
from excit_cli.version import __version__
from excit_cli.yamlio import is_number, quote, read_yaml

PARAMETERS_SCHEMA = "excit.parameters/1"
DRIVE_KEYS = {
    "Ia": "armature",
    "fv": "viscous",
    "fc": "coulomb",
    "fo": "offset",
    "fd": "coulomb_negative",
}
# A relative std is shown only for a value this many std away from 0; nearer, "%" of a value
# that is zero within its uncertainty means nothing (it was 6e15 % for UR10's fc1).
REL_STD_SIGMAS = 3.0
PRIOR_WHY = (
    "set by the prior (the URDF and drives file), not by the data: joint torques alone cannot "
    "separate them (they are not in the base set, only combinations of them are); more "
    "measurements would, e.g. a force/torque sensor under the base"
)


def parameter_std(fit: Any) -> FloatArray:
    """(n,) absolute std of a fit's parameters (the square roots of its covariance's diagonal)."""
    return np.asarray(np.sqrt(np.maximum(np.diag(fit.covariance), 0.0)), dtype=np.float64)


def meaningful_rel_std(values: FloatArray, std: FloatArray) -> list[float | None]:
    """100 std / |value| [%] where |value| > REL_STD_SIGMAS std, else None (shown as '-')."""
    return [
        float(100.0 * s / abs(v)) if abs(v) > REL_STD_SIGMAS * s and np.isfinite(s) else None
        for v, s in zip(values, std, strict=True)
    ]


def prior_set(regroup: FloatArray) -> NDArray[np.bool_]:
    """(n_std,) True for a standard parameter the base parameters do not determine.

    x_i is seen by the data only if e_i lies in the row space of the regrouping K (base = K x);
    every other value is where the prior (and the consistency constraints) put it.
    """
    k = np.asarray(regroup, dtype=float)
    if k.size == 0:
        return np.ones(k.shape[1], dtype=bool)
    projector = np.linalg.pinv(k) @ k
    miss = np.linalg.norm(projector - np.eye(k.shape[1]), axis=0)
    return np.asarray(miss > 1e-8, dtype=bool)


_LINK_QUANTITIES = (("mass", (0,)), ("com", (0, 1, 2, 3)), ("inertia", tuple(range(10))))


def prior_quantities(
    joint_names: Iterable[str], regroup: FloatArray, drives: DriveModel
) -> dict[str, list[str]]:
    """Per joint, the ``links`` entries (mass, com, inertia, drives) the prior set."""
    mask = prior_set(regroup)
    width = drives.per_joint()
    out: dict[str, list[str]] = {}
    for j, name in enumerate(joint_names):
        block = mask[width * j : width * (j + 1)]
        found = [q for q, idx in _LINK_QUANTITIES if block[list(idx)].any()]
        names = drives.drive_names()
        for k in np.flatnonzero(block[10:]):
            # fc +- fd are the two directions' magnitudes: either unseen leaves both so
            paired = "fd" in names and names[k] in ("fc", "fd")
            keys = ["coulomb", "coulomb_negative"] if paired else [DRIVE_KEYS[names[k]]]
            found += [key for key in keys if key not in found]
        if found:
            out[name] = found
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
        doc.update(_body_doc(robot, body, drives))
    if payload is not None:
        doc.update(_payload_doc(payload))
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def _body_doc(robot: Robot, body: BodyIdentification, drives: DriveModel) -> dict[str, Any]:
    fit = body.fit
    doc: dict[str, Any] = {
        "model": "body",
        "estimator": fit.estimator,
        "units": {
            "base": "SI per parameter: M kg, MX.. kg m, XX.. kg m^2, Ia kg m^2 (kg), "
            "fv N m s/rad (N s/m), fc fo fd N m (N), fl N m per N m of rigid-body torque "
            "(--friction-load)",
            "groups": "per regrouped ('R') base parameter, the standard parameters it holds "
            "and their coefficients (SI ratios)",
            "std": "the value's unit",
            "rel_std_percent": f"% (null where |value| is within {REL_STD_SIGMAS:g} std of 0)",
            "links": "mass kg, com m (joint frame), inertia kg m^2 about the com",
        },
        "base": _base_entries(fit, body.base),
    }
    doc.update(_drive_summary(robot, body))
    if fit.standard is not None:
        doc["standard_order"] = list(standard_names(robot.n_joints, drives))
        doc["standard"] = [float(v) for v in fit.standard]
        doc["links"] = _links(robot, fit.standard, drives)
        prior = prior_quantities(robot.joint_names, body.base.regroup, drives)
        for name, quantities in prior.items():
            doc["links"][name]["set_by_prior"] = quantities
        if prior:
            doc["set_by_prior"] = PRIOR_WHY
    return doc


def _base_entries(fit: Any, base: BaseParameters | None = None) -> dict[str, dict[str, Any]]:
    std = parameter_std(fit)
    rel = meaningful_rel_std(fit.values, std)
    out: dict[str, dict[str, Any]] = {
        n: {"value": float(v), "std": finite_or_none(s), "rel_std_percent": r}
        for n, v, s, r in zip(fit.names, fit.values, std, rel, strict=True)
    }
    if base is not None:
        for i, name in enumerate(base.names):
            if name.endswith("R"):
                row = base.regroup[i]
                out[name]["groups"] = {
                    base.standard_names[k]: float(row[k]) for k in np.flatnonzero(row)
                }
    return out


def _drive_summary(robot: Robot, body: BodyIdentification) -> dict[str, Any]:
    """Per joint, the torque offset and (asymmetric friction) both Coulomb magnitudes, from
    the base parameters with their std; a joint whose term is regrouped ('R') shows the base
    combination (its ``groups`` in ``base``)."""
    fit, names, cov = body.fit, body.drives.drive_names(), body.fit.covariance
    index = {n.rstrip("R"): i for i, n in enumerate(fit.names)}
    out: dict[str, Any] = {}
    offsets, directions = {}, {}
    for j, joint in enumerate(robot.joint_names):
        if f"fo{j + 1}" in index:
            i = index[f"fo{j + 1}"]
            std = finite_or_none(float(np.sqrt(max(cov[i, i], 0.0))))
            offsets[joint] = {"base": fit.names[i], "value": float(fit.values[i]), "std": std}
        # fd_jR holds other parameters (a prismatic joint's constant gravity force): no split
        if "fd" in names and f"fd{j + 1}" in fit.names and f"fc{j + 1}" in index:
            c, d = index[f"fc{j + 1}"], index[f"fd{j + 1}"]
            entry: dict[str, Any] = {}
            for key, sign in (("positive", 1.0), ("negative", -1.0)):
                var = cov[c, c] + cov[d, d] + 2 * sign * cov[c, d]
                entry[key] = float(fit.values[c] + sign * fit.values[d])
                entry[f"{key}_std"] = finite_or_none(float(np.sqrt(max(var, 0.0))))
            directions[joint] = entry
    if offsets:
        out["offsets"] = offsets
    if "fd" in names:
        out["coulomb_directions"] = directions
        out["coulomb_directions_note"] = (
            "fc + fd at positive velocity, fc - fd (a magnitude) at negative; only for joints "
            "whose fd is a base parameter of its own: with a torque offset it is regrouped "
            "into it (fo_jR = fo_j + fd_j), and so is a constant gravity force (docs/design.md)"
        )
    return out


def _payload_doc(payload: PayloadIdentification) -> dict[str, Any]:
    doc = _payload_values(payload)
    if payload.offsets is not None:
        o = payload.offsets
        doc["units"]["offset_difference"] = "N m (N), loaded minus unloaded run; std: residual"
        doc["offset_difference"] = {
            name: {"value": float(o.offset[i]), "std": finite_or_none(float(o.offset_std[i]))}
            for i, name in enumerate(o.joints)
        }
    return doc


def _payload_values(payload: PayloadIdentification) -> dict[str, Any]:
    std = payload.summary_std()
    return {
        "model": "payload",
        "estimator": payload.fit.estimator,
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
            "std": finite_or_none(std["mass"][0]),
            "rel_std_percent": meaningful_rel_std(
                np.array([payload.mass]), np.asarray(std["mass"])
            )[0],
        },
        "com": {"value": payload.com.tolist(), "std": std["com"].tolist()},
        "inertia": {
            "value": inertia_dict(payload.inertia_com),
            "std": dict(zip(URDF_NAMES, map(float, std["inertia"]), strict=True)),
        },
        "parameters": [float(v) for v in payload.fit.values],
    }


def inertia_dict(m: FloatArray) -> dict[str, float]:
    """A (3, 3) inertia [kg m^2] keyed as URDF and parameters.yaml write it (ixx..izz)."""
    return dict(zip(URDF_NAMES, map(float, urdf_from_matrix(m)), strict=True))


def _links(robot: Robot, standard: FloatArray, drives: DriveModel) -> dict[str, Any]:
    """Per joint body: mass [kg], com [m], inertia about the com [kg m^2], drives."""
    width = drives.per_joint()
    out = {}
    for j, name in enumerate(robot.joint_names):
        pi = standard[width * j : width * j + 10]
        entry: dict[str, Any] = {"mass": float(pi[0])}
        if pi[0] > 0:
            entry["com"] = (pi[1:4] / pi[0]).tolist()
            entry["inertia"] = inertia_dict(inertia_about_com(pi))
        entry.update(_drive_values(standard[width * j + 10 : width * (j + 1)], drives))
        out[name] = entry
    return out


def _drive_values(values: FloatArray, drives: DriveModel) -> dict[str, float]:
    """One joint's drive parameters keyed as the drives file (schema excit.drives/1) has them:
    with fd, ``coulomb`` = fc + fd (positive velocity) and ``coulomb_negative`` = fc - fd."""
    by_name = dict(zip(drives.drive_names(), map(float, values), strict=True))
    out = {DRIVE_KEYS[d]: v for d, v in by_name.items() if d != "fd"}
    if "fd" in by_name:
        out["coulomb"] = by_name["fc"] + by_name["fd"]
        out["coulomb_negative"] = by_name["fc"] - by_name["fd"]
    return out


def identified_drives(robot: Robot, standard: FloatArray, drives: DriveModel) -> str:
    """``identified.drives.yaml``: the fitted drive parameters as a drives file (for
    ``--drives`` of simulate and identify), from a body fit's consistent standard parameters."""
    width = drives.per_joint()
    joints = {
        name: _drive_values(standard[width * j + 10 : width * (j + 1)], drives)
        for j, name in enumerate(robot.joint_names)
    }
    doc = {
        "schema": DRIVES_SCHEMA,
        "units": {
            "armature": "kg m^2 (revolute) / kg (prismatic), link side",
            "viscous": "N m s/rad (revolute) / N s/m (prismatic)",
            "coulomb": "N m (revolute) / N (prismatic); at positive velocity when "
            "coulomb_negative is given",
            "coulomb_negative": "N m (revolute) / N (prismatic), its magnitude at negative "
            "velocity",
            "offset": "N m (revolute) / N (prismatic), either sign",
        },
        "joints": joints,
    }
    return (
        f"# identified by excit {__version__} (standard parameters of the lmi fit)\n"
        + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
    )


def read_body_parameters(path: Path, robot: Robot) -> tuple[FloatArray, DriveModel]:
    """The standard parameters of a previous body identification (parameters.yaml), and the
    drive model they are of (with or without offsets and Coulomb asymmetry: from their names).

    Raises:
        ConfigError: not a body parameters file with standard parameters for this robot.
    """
    data = read_yaml(path)
    models = [
        DriveModel(offset=offset, asymmetric=asymmetric)
        for offset in (False, True)
        for asymmetric in (False, True)
    ]
    order = data.get("standard_order") if isinstance(data, dict) else None
    found = [m for m in models if order == list(standard_names(robot.n_joints, m))]
    drives = found[0] if found else DriveModel()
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
        with_offsets = len(standard_names(robot.n_joints, DriveModel(offset=True)))
        raise ConfigError(
            path,
            f"its parameters are for another robot or drive model "
            f"({len(data.get('standard_order') or [])} parameters, expected "
            f"{len(expected)}, or {with_offsets} with offsets)",
        )
    standard = data["standard"]
    if (
        not isinstance(standard, list)
        or len(standard) != len(expected)
        or not all(map(is_number, standard))
    ):
        raise ConfigError(
            path, f"standard: expected {len(expected)} finite numbers, got {quote(standard)}"
        )
    return np.asarray(standard, dtype=np.float64), drives


def identified_urdf(robot: Robot, standard: FloatArray, drives: DriveModel) -> str:
    """The robot's URDF with every joint body's inertial and dynamics replaced.

    Pinocchio merges links attached by fixed joints into their parent joint's body, so the
    identified inertia goes on the joint's child link and the merged links lose theirs.
    """
    tree = ET.parse(robot.path)
    root = tree.getroot()
    joints = {j.get("name"): j for j in root.findall("joint")}
    links = {lk.get("name"): lk for lk in root.findall("link")}
    fixed_children = _fixed_children(joints.values())
    width = drives.per_joint()
    for k, name in enumerate(robot.joint_names):
        joint = joints[name]
        child_el = joint.find("child")
        assert child_el is not None
        link = links[str(child_el.get("link"))]
        pi = standard[width * k : width * k + 10]
        for old in link.findall("inertial"):
            link.remove(old)
        _clear_merged(link, links, fixed_children)
        inertial = ET.SubElement(link, "inertial")
        com = pi[1:4] / pi[0]
        ET.SubElement(inertial, "origin", xyz=" ".join(f"{v:.12g}" for v in com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=f"{pi[0]:.12g}")
        ic = inertia_dict(inertia_about_com(pi))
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


def _fixed_children(joints: Iterable[ET.Element]) -> dict[str, list[str]]:
    """Per link name, the child links attached to it by fixed joints."""
    fixed_children: dict[str, list[str]] = {}
    for j in joints:
        if j.get("type") == "fixed":
            parent, child = j.find("parent"), j.find("child")
            if parent is not None and child is not None:
                fixed_children.setdefault(str(parent.get("link")), []).append(
                    str(child.get("link"))
                )
    return fixed_children


def _clear_merged(
    link: ET.Element, links: dict[str | None, ET.Element], fixed_children: dict[str, list[str]]
) -> None:
    """Remove the inertials of the links merged into ``link``: its identified body holds them."""
    stack = list(fixed_children.get(str(link.get("name")), []))
    while stack:
        merged = links[stack.pop()]
        for old in merged.findall("inertial"):
            merged.remove(old)
        stack += fixed_children.get(str(merged.get("name")), [])
