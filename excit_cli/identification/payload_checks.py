"""Is a fitted payload a body that could be mounted there? Checks of the payload fits.

Refusals (:class:`~excit_cli.errors.TorqueSignError`, docs/design.md "Torques that point the
wrong way"): a payload torque that points the wrong way in the data, which a fit explains as
well as the right one with its sign turned (a negative gain, a negative mass), so that no
residual shows it:

- ``excit calibrate``: a gain factor k / nominal below 0 by more than :data:`SIGN_SIGMAS` std;
  every such gain: the loaded and unloaded logs swapped; some: those joints' torque columns
  logged with the opposite sign.
- the payload fit on the body model (``identify --model payload`` without
  ``--unloaded-log``): a mass below 0 by more than :data:`SIGN_SIGMAS` std (the log has less
  torque than the body model alone: torques of the opposite sign or scaled too small, a run
  without the payload, a body model too heavy), or above the robot's own mass by as much (no
  arm carries its own mass: torques scaled too large, a body model too light); unconstrained
  least squares, as below;
- the payload difference fit (``identify --unloaded-log``): a mass below 0 by more than
  :data:`SIGN_SIGMAS` std in the least-squares fit without the consistency constraint (LMI
  keeps the mass >= 0 and would fit a swap with a mass near 0); then, joint by joint, a
  difference torque pointing against the fitted payload's torque (cosine below
  :data:`AGAINST_COSINE`): that joint's column logged with the opposite sign.

Two warnings of the 10 payload parameters [M, MX, MY, MZ, XX, XY, YY, XZ, YZ, ZZ] (inertia
about the payload frame's origin), each a warning (docs/design.md, "Checks of the
calibration's payload"):

- **Physical consistency**: the pseudo-inertia J is positive semidefinite (to rounding: a
  body on the boundary, a point mass, a rod or a plate, passes). By its Schur
  complement (M > 0) J >= 0 is exactly the second moment of the mass about the com >= 0,
  whose eigenvalues are (I_a + I_b - I_c) / 2 for the principal moments I about the com: so
  the test that fails is named, in this order, a mass not above 0, a principal moment below 0,
  a triangle inequality I_a + I_b >= I_c broken.
- **Reach**: the com within :func:`com_reach` of the frame's origin, where the payload is
  mounted: by default the radius of a ball of the payload's mass at a mean density of
  :data:`MIN_MEAN_DENSITY`. A payload touching the flange has its com within its own extent;
  a com farther out means a body that light-weight for its size, or a fit that is wrong.
"""

from __future__ import annotations

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.dynamics.inertia import matrix_from_pinocchio
from excit_cli.errors import TorqueSignError
from excit_cli.identification.lmi import pseudo_inertia

# [kg/m^3] the lowest mean density, over the ball the payload fits in, that the reach rule
# assumes: a tenth of water's. Metal and plastic tools and weights, air gaps included, are
# denser; only foam (30-100 kg/m^3) or a small mass on a long bracket is lighter, and those
# set --max-com-distance.
MIN_MEAN_DENSITY = 100.0
# [-] a gain factor or a mass this many std below 0 is negative, not noise (a gain the data
# barely see may come out slightly negative: it is kept nominal, not refused)
SIGN_SIGMAS = 3.0
# [-] a joint's difference torque d and the fitted payload's torque p with
# <d, p> / (|d| |p|) below this point against each other: a torque of the wrong sign gives
# about -1, a joint whose difference is mostly friction or noise about 0
AGAINST_COSINE = -0.5
SWAPPED = (
    "the loaded and unloaded logs look swapped (the log with the payload comes first, the one "
    "without it goes to --unloaded-log)"
)
# [-] J's eigenvalues this close to 0 (relative to its largest) are 0: a fit's last digits
ROUNDING = 1e-9


def consistency_problem(parameters: FloatArray) -> str:
    """Why the 10 payload parameters are not a physical body ('' if they are: J positive
    semidefinite within :data:`ROUNDING` of its largest eigenvalue, so that a point mass, J of
    rank 1, fitted exactly from noiseless torques, passes).

    Args:
        parameters: (10,) [M, MX, MY, MZ, XX, XY, YY, XZ, YZ, ZZ] [kg, kg m, kg m^2], the
            inertia about the frame's origin.
    """
    eigenvalues = np.linalg.eigvalsh(pseudo_inertia(parameters))
    if eigenvalues[0] >= -ROUNDING * float(np.max(np.abs(eigenvalues))):
        return ""
    mass = float(parameters[0])
    if not mass > 0:
        return f"its mass is {mass:.4g} kg, not above 0"
    com = np.asarray(parameters[1:4], dtype=float) / mass
    about_origin = matrix_from_pinocchio(parameters[4:10])
    # parallel axis theorem: I_o = I_c + M (|c|^2 1 - c c^T)
    about_com = about_origin - mass * (float(com @ com) * np.eye(3) - np.outer(com, com))
    moments = np.linalg.eigvalsh(0.5 * (about_com + about_com.T))
    shown = ", ".join(f"{m:.3g}" for m in moments)
    if moments[0] < 0:
        return f"a principal moment of inertia about its com is negative ({shown} kg m^2)"
    # J not positive semidefinite with every moment >= 0: a triangle inequality fails
    return (
        f"its principal moments about its com ({shown} kg m^2) break the triangle "
        "inequality (the two smallest must sum to at least the largest)"
    )


def com_reach(mass: float, max_distance: float | None = None) -> float:
    """The farthest [m] a payload of ``mass`` [kg] has its com from where it is mounted.

    ``max_distance`` if given, else the radius of a ball of that mass at
    :data:`MIN_MEAN_DENSITY`: (3 M / (4 pi rho))^(1/3) (0.188 m for 2.8 kg, 0.134 m for 1 kg).
    """
    if max_distance is not None:
        return float(max_distance)
    return float((3.0 * mass / (4.0 * np.pi * MIN_MEAN_DENSITY)) ** (1.0 / 3.0))


def payload_check_warnings(
    parameters: FloatArray, frame: str, reach: float, com_given: bool
) -> list[str]:
    """The warnings of a fitted payload: not physically consistent, com beyond ``reach``.

    Args:
        parameters: (10,) the fitted payload [kg, kg m, kg m^2].
        frame: the payload frame's name (the warnings say from where the com is measured).
        reach: :func:`com_reach` [m].
        com_given: the com was given, not fitted (no reach warning: it is the user's).
    """
    out = []
    problem = consistency_problem(parameters)
    if problem:
        out.append(
            f"the fitted payload is not physically consistent: {problem}; the gains fitted "
            "with it are suspect (check the payload mass, --payload-frame, that the loaded "
            "and unloaded logs are not swapped, or give --payload-com)"
        )
    distance = float(np.linalg.norm(parameters[1:4] / parameters[0]))
    if not com_given and distance > reach:
        out.append(
            f"the fitted payload's com is {1000 * distance:.0f} mm from the origin of {frame}, "
            f"beyond the {1000 * reach:.0f} mm a payload of {parameters[0]:.3g} kg plausibly "
            "reaches (docs/design.md; --max-com-distance sets it): check --payload-frame, or "
            "give --payload-com"
        )
    return out


def _turned(joints: list[str]) -> str:
    """The likely cause when some joints' torques, not all, point the wrong way."""
    which = ", ".join(joints)
    return (
        f"the torque column of {which} looks logged with the opposite sign (a drive's sign "
        "convention): negate it in both logs (--torque-scale takes positive gains only)"
    )


def check_gain_signs(factor: FloatArray, factor_std: FloatArray, names: tuple[str, ...]) -> None:
    """Refuse gain factors k / nominal below 0 by more than :data:`SIGN_SIGMAS` std.

    Args:
        factor, factor_std: (n,) the fitted factors and their std [-] (NaN / inf: not fitted).

    Raises:
        TorqueSignError: every such factor negative (the logs swapped), or some (those joints'
            torque columns of the opposite sign).
    """
    with np.errstate(invalid="ignore"):
        seen = np.isfinite(factor) & (np.abs(factor) > SIGN_SIGMAS * factor_std)
    negative = seen & (factor < 0)
    if not negative.any():
        return
    joints = [names[k] for k in np.flatnonzero(negative)]
    cause = SWAPPED if np.array_equal(negative, seen) else _turned(joints)
    shown = ", ".join(
        f"{names[k]} ({factor[k]:.3g}, std {factor_std[k]:.2g})" for k in np.flatnonzero(negative)
    )
    raise TorqueSignError(
        f"the fitted gain factor k / nominal is negative for {shown}: {cause}",
        joints,
        [float(factor[k]) for k in np.flatnonzero(negative)],
        cause,
    )


def _cosines(measured: FloatArray, payload: FloatArray) -> FloatArray:
    """(r,) <d_j, p_j> / (|d_j| |p_j|) per column (NaN where either is 0)."""
    norms = np.linalg.norm(measured, axis=0) * np.linalg.norm(payload, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.asarray(np.sum(measured * payload, axis=0) / norms)


def check_mass_sign(mass: float, std: float, names: tuple[str, ...]) -> None:
    """Refuse a difference fit's unconstrained mass below 0 by more than :data:`SIGN_SIGMAS` std.

    Args:
        mass, std: the mass of the least-squares fit without the consistency constraint and
            its std [kg]. names: the fitted (moving) joints.

    Raises:
        TorqueSignError: the difference torques are a payload's with their sign turned: the
            logs swapped, or the torques of the joints that carry most of it logged with the
            opposite sign (a single joint's, when the others outweigh it, is
            :func:`check_difference_directions`'s).
    """
    if not mass + SIGN_SIGMAS * std < 0:
        return
    cause = (
        f"{SWAPPED}, or torques logged with the opposite sign (every one, or those of the joints "
        "carrying most of the payload's torque)"
    )
    raise TorqueSignError(
        f"the payload difference fit gives a negative mass ({mass:.4g} kg, std {std:.2g} kg, "
        f"least squares without the consistency constraint): {cause}",
        names,
        [mass] * len(names),
        cause,
    )


def check_model_mass(mass: float, std: float, names: tuple[str, ...], robot_mass: float) -> None:
    """Refuse a payload mass fitted on the body model that no payload can have.

    Args:
        mass, std: the mass of the least-squares fit without the consistency constraint and
            its std [kg]. names: the fitted (moving) joints.
        robot_mass: the robot's own mass, its URDF's links [kg].

    Raises:
        TorqueSignError: a mass below 0, or above ``robot_mass``, by more than
            :data:`SIGN_SIGMAS` std; the message names the likely causes.
    """
    fitted = f"{mass:.4g} kg, std {std:.2g} kg, least squares without the consistency constraint"
    if mass + SIGN_SIGMAS * std < 0:
        cause = (
            "the log has less torque than the body model alone: torques logged with the "
            "opposite sign or scaled too small (--torque-scale), a run without the payload, or a "
            "body model heavier than the robot (the URDF, --body-parameters)"
        )
        message = f"the payload fit on the body model gives a negative mass ({fitted}): {cause}"
    elif mass - SIGN_SIGMAS * std > robot_mass:
        cause = (
            "torques scaled too large (a log in mN m or mA read as N m: --torque-scale), or a "
            "body model lighter than the robot (the URDF, --body-parameters)"
        )
        message = (
            f"the payload fit on the body model gives a mass of {fitted}, more than the robot's "
            f"own {robot_mass:.4g} kg (its URDF's links; no arm carries its own mass): {cause}"
        )
    else:
        return
    raise TorqueSignError(message, names, [mass] * len(names), cause)


def check_difference_directions(
    measured: FloatArray, payload: FloatArray, names: tuple[str, ...]
) -> None:
    """Refuse joints whose difference torque points against the fitted payload's torque.

    Args:
        measured: (K, r) the loaded-minus-unloaded torques of the fitted joints [N m or N].
        payload: (K, r) the fitted payload's torques on them (its regressor times its 10
            parameters, without the friction and offset columns) [N m or N].
        names: (r,) the joints.

    Raises:
        TorqueSignError: a cosine below :data:`AGAINST_COSINE`, naming each such joint.
    """
    cosine = _cosines(measured, payload)
    against = np.flatnonzero(np.isfinite(cosine) & (cosine < AGAINST_COSINE))
    if not len(against):
        return
    joints = [names[k] for k in against]
    cause = _turned(joints)
    shown = ", ".join(f"{names[k]} ({cosine[k]:.2f})" for k in against)
    raise TorqueSignError(
        "the loaded-minus-unloaded torques point against the fitted payload's torque on "
        f"{shown} (cosine below {AGAINST_COSINE:g}): {cause}",
        joints,
        [float(cosine[k]) for k in against],
        cause,
    )
