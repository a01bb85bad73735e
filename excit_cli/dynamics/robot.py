"""Robot model: a URDF parsed by yourdfpy (structure, limits, mimic) and pinocchio (dynamics).

Joints are the URDF's movable joints in pinocchio's model order (the URDF tree order); joints
the URDF itself fixes are merged by pinocchio and are not joints here.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.urdf_check import check_urdf
from excit_cli.dynamics.urdf_rounding import snap_right_angles
from excit_cli.errors import UrdfError
from excit_cli.fdcapture import stderr_captured
from excit_cli.regular import require_regular

JointKind = Literal["revolute", "continuous", "prismatic"]

_SUPPORTED = {"revolute", "continuous", "prismatic"}


@dataclass(frozen=True)
class Robot:
    """A fixed-base robot with one-degree-of-freedom joints.

    Attributes:
        path: the URDF file.
        name: the URDF's robot name.
        model: the pinocchio model (gravity along -z of the base, 9.81 m/s^2).
        joint_names: (n,) movable joints in model order.
        kinds: (n,) "revolute", "continuous" or "prismatic".
        lower, upper: (n,) URDF position limits [rad or m]; -inf / +inf where absent;
            lower == upper for a joint the URDF locks (it must be held at that value).
        velocity_limit: (n,) URDF velocity limits [rad/s or m/s]; +inf where absent or zero.
        effort_limit: (n,) URDF effort limits [N m or N]; +inf where absent or zero.
        mimic: joint name -> (the joint it mimics, multiplier, offset) for URDF mimic joints:
            q = multiplier * q_master + offset.
        warnings: one-line notes about the URDF (inconsistent inertias, rounded right angles
            read as exact), for the user.
    """

    path: Path
    name: str
    model: Any
    joint_names: tuple[str, ...]
    kinds: tuple[JointKind, ...]
    lower: FloatArray
    upper: FloatArray
    velocity_limit: FloatArray
    effort_limit: FloatArray
    mimic: dict[str, tuple[str, float, float]] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def is_locked(self) -> NDArray[np.bool_]:
        """(n,) True for joints whose URDF limits are one value (lower == upper)."""
        return np.asarray(self.lower == self.upper)

    def index(self, joint: str) -> int:
        return self.joint_names.index(joint)

    def total_mass(self) -> float:
        """The sum of its links' masses [kg], as the URDF gives them (the base's excluded)."""
        return float(sum(self.model.inertias[j].mass for j in range(1, self.model.njoints)))

    def is_prismatic(self) -> NDArray[np.bool_]:
        """(n,) True for prismatic joints (always in metres)."""
        return np.array([k == "prismatic" for k in self.kinds])

    def sha256(self) -> str:
        from excit_cli.regular import file_sha256  # files build on dynamics

        return file_sha256(self.path)

    def pin_configuration(self, q: FloatArray) -> FloatArray:
        """Joint angles/positions to pinocchio's configuration vector.

        Continuous joints are stored by pinocchio as (cos, sin) pairs.

        Args:
            q: (n,) or (n, N) joint positions [rad or m].

        Returns:
            (nq,) or (nq, N).
        """
        q = np.asarray(q, dtype=float)
        if self.model.nq == self.n_joints:
            return q
        out = np.empty((self.model.nq, *q.shape[1:]))
        for k, jid in enumerate(range(1, self.model.njoints)):
            iq = self.model.idx_qs[jid]
            if self.kinds[k] == "continuous":
                out[iq] = np.cos(q[k])
                out[iq + 1] = np.sin(q[k])
            else:
                out[iq] = q[k]
        return out


# URDFs of arms are tens of kilobytes and a humanoid's a few hundred (meshes are separate
# files); the parsers hold the whole tree in memory, many times the file's size.
MAX_URDF_BYTES = 32 * 2**20


def load_robot(path: str | Path) -> Robot:
    """Parse a URDF for dynamics.

    Meshes are never loaded (they do not matter for dynamics, and a missing mesh file must not
    stop an excitation run).

    Raises:
        UrdfError: missing or malformed file, a joint type excit does not support (floating,
            planar), a URDF that fails the checks of :mod:`excit_cli.dynamics.urdf_check`, or one
            pinocchio cannot read.

    Joint angles within 1e-4 rad of a right angle are read as exact right angles, with a
    warning (:mod:`excit_cli.dynamics.urdf_rounding`).
    """
    path = Path(path)
    require_regular(path, UrdfError)
    if not path.is_file():
        raise UrdfError(path, "no such URDF file")
    size = path.stat().st_size
    if size > MAX_URDF_BYTES:
        raise UrdfError(
            path,
            f"the file is {size / 2**20:.0f} MiB, larger than {MAX_URDF_BYTES >> 20} MiB, the "
            "limit of excit's URDF reader (a robot's URDF without meshes is kilobytes)",
        )
    urdf = _parse_structure(path)
    notes = check_urdf(path, urdf.robot)
    snapped = snap_right_angles(path)
    model = _build_pinocchio(path, snapped.xml)

    joints = [_joint(path, model, urdf, jid) for jid in range(1, model.njoints)]
    return Robot(
        path=path,
        name=str(urdf.robot.name),
        model=model,
        joint_names=tuple(j.name for j in joints),
        kinds=tuple(j.kind for j in joints),
        lower=np.array([j.lower for j in joints]),
        upper=np.array([j.upper for j in joints]),
        velocity_limit=np.array([j.velocity for j in joints]),
        effort_limit=np.array([j.effort for j in joints]),
        mimic={j.name: j.mimic for j in joints if j.mimic is not None},
        warnings=(*notes, snapped.warning) if snapped.warning else notes,
    )


class _Joint(NamedTuple):
    """One URDF joint as the Robot holds it: limits [rad or m, per s; N m or N], mimic."""

    name: str
    kind: JointKind
    lower: float
    upper: float
    velocity: float
    effort: float
    mimic: tuple[str, float, float] | None


def _joint(path: Path, model: Any, urdf: Any, jid: int) -> _Joint:
    """Pinocchio joint ``jid`` with its URDF type, limits (inf where none) and mimic."""
    name = model.names[jid]
    joint = urdf.joint_map.get(name)
    if joint is None or joint.type not in _SUPPORTED:
        jtype = joint.type if joint is not None else model.joints[jid].shortname()
        raise UrdfError(
            path,
            f"joint '{name}' is of type '{jtype}'; excit supports revolute, continuous "
            "and prismatic joints on a fixed base",
        )
    if model.joints[jid].nv != 1:
        raise UrdfError(path, f"joint '{name}' has {model.joints[jid].nv} degrees of freedom")
    limit = joint.limit
    lo = getattr(limit, "lower", None)
    hi = getattr(limit, "upper", None)
    if joint.type == "continuous" or lo is None or hi is None:
        lo, hi = -np.inf, np.inf  # check_urdf made sure that lo <= hi otherwise
    v = getattr(limit, "velocity", None)
    e = getattr(limit, "effort", None)
    mimic = None
    if joint.mimic is not None:
        m = joint.mimic
        mimic = (
            str(m.joint),
            float(m.multiplier if m.multiplier is not None else 1.0),
            float(m.offset if m.offset is not None else 0.0),
        )
    vel, eff = float(v) if v else np.inf, float(e) if e else np.inf
    return _Joint(name, joint.type, float(lo), float(hi), vel, eff, mimic)


def _parse_structure(path: Path) -> Any:
    from excit_cli.dynamics.urdf_import import import_yourdfpy

    yourdfpy = import_yourdfpy()

    # yourdfpy logs (and warns) about meshes it cannot find; they do not matter here.
    logging.getLogger("yourdfpy").setLevel(logging.CRITICAL)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            urdf = yourdfpy.URDF.load(
                str(path),
                build_scene_graph=False,
                load_meshes=False,
                build_collision_scene_graph=False,
                load_collision_meshes=False,
            )
    except Exception as exc:  # lxml, ValueError, KeyError: all mean "not a usable URDF"
        raise UrdfError(path, f"not a valid URDF ({type(exc).__name__}: {exc})") from exc
    for joint in urdf.robot.joints:
        if joint.type in ("floating", "planar"):
            raise UrdfError(
                path,
                f"joint '{joint.name}' is {joint.type}; excit supports fixed-base robots with "
                "revolute, continuous and prismatic joints",
            )
    return urdf


def _build_pinocchio(path: Path, xml: str | None = None) -> Any:
    """The pinocchio model of the file, or of ``xml`` (its text with rounded angles made exact)."""
    import pinocchio as pin

    error: Exception | None = None
    with stderr_captured() as urdfdom:
        try:
            model = pin.buildModelFromUrdf(str(path)) if xml is None else pin.buildModelFromXML(xml)
        except Exception as exc:  # pinocchio raises ValueError/RuntimeError with C++ messages
            error = exc
    # urdfdom reports what it drops (an inertial it cannot read, say) on stderr and carries
    # on; a model missing part of the file is refused like one that failed.
    said = [line.strip()[len("Error:") :].strip() for line in urdfdom.lines() if "Error:" in line]
    if error is not None or said:
        because = f" (urdfdom: {said[0]})" if said else ""
        if error is not None:
            raise UrdfError(path, f"pinocchio cannot build a model ({error}){because}") from error
        raise UrdfError(path, f"pinocchio cannot read the whole URDF{because}")
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))
    return model
