"""The two orders of a symmetric 3 x 3 inertia as 6 numbers, and the matrix of each.

Pinocchio (and so the regressor's parameters) lists [Ixx, Ixy, Iyy, Ixz, Iyz, Izz]; URDF, the
``--payload-inertia`` option and every file excit writes list [ixx, ixy, ixz, iyy, iyz, izz].
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

# The names of the file order, as written in URDF, outputs and messages.
URDF_NAMES = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")

T = TypeVar("T")


def pinocchio_rows(v: Sequence[T]) -> list[list[T]]:
    """[xx, xy, yy, xz, yz, zz] to the three rows of the matrix (any entries, symbolic too)."""
    xx, xy, yy, xz, yz, zz = v
    return [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]


def matrix_from_pinocchio(v: Sequence[float] | NDArray[np.float64]) -> NDArray[np.float64]:
    """(6,) in pinocchio's order [xx, xy, yy, xz, yz, zz] to the (3, 3) matrix."""
    return np.array(pinocchio_rows(list(v)))


def pinocchio_from_matrix(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) symmetric to (6,) in pinocchio's order [xx, xy, yy, xz, yz, zz]."""
    return np.array([m[0, 0], m[0, 1], m[1, 1], m[0, 2], m[1, 2], m[2, 2]])


def urdf_rows(v: Sequence[T]) -> list[list[T]]:
    """[ixx, ixy, ixz, iyy, iyz, izz] to the three rows of the matrix (any entries, names too)."""
    ixx, ixy, ixz, iyy, iyz, izz = v
    return [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]


def matrix_from_urdf(v: Sequence[float] | NDArray[np.float64]) -> NDArray[np.float64]:
    """(6,) in URDF's order [ixx, ixy, ixz, iyy, iyz, izz] to the (3, 3) matrix."""
    return np.array(urdf_rows(list(v)))


def urdf_from_matrix(m: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) symmetric to (6,) in URDF's order [ixx, ixy, ixz, iyy, iyz, izz]."""
    return np.array([m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2]])


def inertia_about_com(pi: NDArray[np.float64]) -> NDArray[np.float64]:
    """A body's (3, 3) inertia about its centre of mass [kg m^2] (parallel-axis theorem).

    Args:
        pi: (10,) standard parameters [m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (pinocchio's
            order, inertia about the frame origin), with m > 0.
    """
    m, h = pi[0], pi[1:4]
    c = h / m
    origin = matrix_from_pinocchio(pi[4:10])
    return np.asarray(origin - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c)), dtype=np.float64)
