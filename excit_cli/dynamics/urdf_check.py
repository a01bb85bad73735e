"""URDF checks made before pinocchio sees the file.

urdfdom and pinocchio accept some URDFs they then misread (a locked or inverted limit read as
no limit, a zero joint axis, a NaN mass dropped with only a note on stderr) or crash on (a link
with two parents: a segfault). These checks run on the structure yourdfpy parsed (lxml, with
its protections against external entities and entity bombs) and refuse such files in one line
that names the link or joint and the value.

Rules (docs/files.md, "Files and units"):

- joint names hold no ',', '=', line break or other control character, nor spaces at either
  end (they go into CSV headers, ``--hold`` and ``--columns``), link names no line break;
- the joints form one tree: every joint's parent and child links exist, every link has at most
  one parent joint, exactly one link (the root) has none, and every link is reached from it;
- a movable joint's axis is three finite numbers, not all zero (a non-unit axis is normalised,
  as urdfdom does);
- position limits are finite with lower <= upper; lower == upper is a locked joint (it must be
  held at that value, see :mod:`excit_cli.files.limits`); velocity and effort limits are not
  negative;
- masses are finite and not negative (zero is a massless link); inertias are finite;
- an inertia that is not positive semidefinite or breaks the triangle inequality is only a
  warning: published URDFs (pr2, allegro hand, romeo, tiago in example-robot-data) have such
  links, and the excitation itself does not depend on the inertial values. Only links that
  move are checked: links fixed to the root do not enter a fixed-base robot's dynamics.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from excit_cli.dynamics.inertia import URDF_NAMES, urdf_rows
from excit_cli.errors import UrdfError
from excit_cli.options import option_name
from excit_cli.yamlio import quote

_MOVABLE = ("revolute", "continuous", "prismatic")
# The URDF attribute of each entry of the 3 x 3 inertia, for messages.
_INERTIA_NAMES = urdf_rows(URDF_NAMES)
# Relative tolerance of the inertia checks (of the link's trace), plus an absolute floor for
# links whose inertia is numerically zero (icub has entries of -5e-20 kg m^2).
_REL_TOL = 1e-6
_ABS_TOL = 1e-12  # [kg m^2]


def check_urdf(path: Path, robot: Any) -> tuple[str, ...]:
    """Refuse a URDF pinocchio would crash on or misread.

    Args:
        path: the URDF file (for messages).
        robot: ``yourdfpy.URDF.robot``: its ``links`` and ``joints``.

    Returns:
        One-line warnings (physically inconsistent inertias of moving links).

    Raises:
        UrdfError: a kinematic structure that is not one tree, a zero or non-finite axis,
            inverted or non-finite limits, a negative or non-finite mass or inertia.
    """
    _check_tree(path, robot)
    for joint in robot.joints:
        _check_joint(path, joint)
    for link in robot.links:
        _check_mass(path, link)
    moving = _moving_links(robot)
    bad = [
        (link.name, problem)
        for link in robot.links
        if link.name in moving
        and (problem := _inertia_problem(link.inertial.inertia if link.inertial else None))
    ]
    if not bad:
        return ()
    name, problem = bad[0]
    more = f"; {len(bad) - 1} more link(s) likewise" if len(bad) > 1 else ""
    return (
        f"{path}: link '{name}' has a physically inconsistent inertia ({problem}){more}; "
        "simulated and nominal torques use it as given",
    )


def _check_tree(path: Path, robot: Any) -> None:
    links = [str(link.name) for link in robot.links]
    if not links:
        raise UrdfError(path, "the URDF has no links")
    known: set[str] = set()
    for name in links:
        if name in known:
            raise UrdfError(path, f"link '{name}' is defined more than once")
        if not name.isprintable():  # a line break would split every message naming it
            raise UrdfError(path, f"link {quote(name)} holds a line break or control character")
        known.add(name)
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {}
    joint_names: set[str] = set()
    for joint in robot.joints:
        if joint.name in joint_names:
            raise UrdfError(path, f"joint '{joint.name}' is defined more than once")
        problem = option_name(joint.name)  # it goes into CSV headers, --hold and --columns
        if problem:
            raise UrdfError(path, f"joint {quote(joint.name)}: a name excit cannot use ({problem})")
        joint_names.add(joint.name)
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link is None:
                raise UrdfError(path, f"joint '{joint.name}' has no {role} link")
            if link not in known:
                raise UrdfError(
                    path,
                    f"joint '{joint.name}' names the {role} link '{link}', which is not defined",
                )
        if joint.child in parent_of:
            raise UrdfError(
                path,
                f"link '{joint.child}' has two parent joints ('{parent_of[joint.child]}' and "
                f"'{joint.name}'): a kinematic loop; excit needs a tree",
            )
        parent_of[joint.child] = joint.name
        children.setdefault(joint.parent, []).append(joint.child)
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        listed = ", ".join(f"'{r}'" for r in roots[:3]) + (", ..." if len(roots) > 3 else "")
        what = f"{len(roots)} root links ({listed})" if roots else "no root link"
        raise UrdfError(path, f"the URDF has {what}; a robot is one tree with one root link")
    reached, stack = {roots[0]}, [roots[0]]
    while stack:
        for child in children.get(stack.pop(), []):
            reached.add(child)
            stack.append(child)
    lost = [name for name in links if name not in reached]
    if lost:
        raise UrdfError(
            path,
            f"link '{lost[0]}' is not connected to the root link '{roots[0]}': its joints form "
            "a kinematic loop; excit needs a tree",
        )


def _check_joint(path: Path, joint: Any) -> None:
    where = f"joint '{joint.name}'"
    if joint.origin is not None and not np.isfinite(joint.origin).all():
        raise UrdfError(path, f"{where} has a non-finite origin")
    if joint.type not in _MOVABLE:
        return
    axis = np.asarray(joint.axis, dtype=float)
    text = " ".join(f"{x:g}" for x in axis)
    if axis.shape != (3,) or not np.isfinite(axis).all():
        raise UrdfError(path, f"{where} has the axis '{text}'; expected three finite numbers")
    if not np.linalg.norm(axis) > 1e-12:
        raise UrdfError(path, f"{where} has a zero axis ({text}); the joint would not move")
    limit = joint.limit
    if limit is None:
        return
    unit = "m" if joint.type == "prismatic" else "rad"
    for key, rate in (("velocity", f"{unit}/s"), ("effort", "N" if unit == "m" else "N m")):
        value = getattr(limit, key, None)
        if value is not None and not value >= 0:
            raise UrdfError(path, f"{where} has a {key} limit of {value:g} {rate}")
    lo, hi = limit.lower, limit.upper
    if joint.type == "continuous" or lo is None or hi is None:
        return
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise UrdfError(path, f"{where} has non-finite position limits [{lo:g}, {hi:g}] {unit}")
    if lo > hi:
        raise UrdfError(
            path, f"{where} has its lower limit {lo:g} above its upper limit {hi:g} {unit}"
        )


def _check_mass(path: Path, link: Any) -> None:
    inertial = link.inertial
    if inertial is None:
        return
    where = f"link '{link.name}'"
    mass = inertial.mass
    if mass is not None:
        if not math.isfinite(mass):
            raise UrdfError(path, f"{where} has a non-finite mass ({mass:g} kg)")
        if mass < 0:
            raise UrdfError(path, f"{where} has a negative mass ({mass:g} kg)")
    if inertial.origin is not None and not np.isfinite(inertial.origin).all():
        raise UrdfError(path, f"{where} has a non-finite inertial origin")
    inertia = inertial.inertia
    if inertia is not None and not np.isfinite(inertia).all():
        i, j = np.argwhere(~np.isfinite(inertia))[0]
        raise UrdfError(
            path, f"{where} has a non-finite inertia ({_INERTIA_NAMES[i][j]}={inertia[i, j]:g})"
        )


def _inertia_problem(inertia: Any) -> str:
    """Why a (3, 3) inertia about the centre of mass is not physical ('' if it is)."""
    if inertia is None:
        return ""
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    tol = _REL_TOL * float(np.abs(moments).sum()) + _ABS_TOL
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] < -tol:
        return f"not positive semidefinite: principal moments {shown} kg m^2"
    if moments[0] + moments[1] < moments[2] - tol:
        return f"principal moments {shown} kg m^2 break the triangle inequality"
    return ""


def _moving_links(robot: Any) -> set[str]:
    """Links below at least one movable joint (the URDF is a tree: checked first)."""
    below: dict[str, list[Any]] = {}
    for joint in robot.joints:
        below.setdefault(joint.parent, []).append(joint)
    children = {joint.child for joint in robot.joints}
    stack = [(str(link.name), False) for link in robot.links if link.name not in children]
    moving: set[str] = set()
    while stack:
        name, moves = stack.pop()
        if moves:
            moving.add(name)
        for joint in below.get(name, []):
            stack.append((joint.child, moves or joint.type in _MOVABLE))
    return moving
