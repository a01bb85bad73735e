"""The classical base-parameter set (docs/design.md, "Observation matrix and base parameters")."""

from __future__ import annotations

import numpy as np

from excit_cli.dynamics.base_params import random_task_states, select_base_parameters
from excit_cli.dynamics.regressor import DriveModel, body_regressor

PAPER_52 = [
    "ZZ1R",
    "fv1",
    "fc1",
    "XX2R",
    "XY2",
    "XZ2R",
    "YZ2",
    "ZZ2R",
    "MX2R",
    "MY2",
    "fv2",
    "fc2",
] + [
    f"{p}{j}"
    for j in (3, 4, 5, 6)
    for p in ("XX", "XY", "XZ", "YZ", "ZZ", "MX", "MY", "Ia", "fv", "fc")
]


def _strip(name: str) -> str:
    return name[:-1] if name.endswith("R") else name


def test_co605_has_the_papers_52_base_parameters_with_khalils_grouping(co605):
    """36 inertial + 4 armature + 12 friction, joint by joint as docs/design.md lists."""
    robot, limits = co605
    base = select_base_parameters(robot, limits, DriveModel())
    assert base.n_base == 52
    assert [_strip(n) for n in base.names] == [_strip(n) for n in PAPER_52]
    assert base.names[0] == "ZZ1R"
    assert sum(n.startswith("Ia") for n in base.names) == 4
    assert sum(n.startswith(("fv", "fc")) for n in base.names) == 12


def test_base_set_is_deterministic(co605):
    """Two selections of the same task give the same columns and regrouping."""
    robot, limits = co605
    first = select_base_parameters(robot, limits, DriveModel())
    second = select_base_parameters(robot, limits, DriveModel())
    np.testing.assert_array_equal(first.columns, second.columns)
    np.testing.assert_array_equal(first.regroup, second.regroup)


def test_base_columns_reproduce_the_full_regressor_through_the_regrouping(co605):
    """Y @ x = Y[:, base] @ (K @ x) on fresh random states, for any x."""
    robot, limits = co605
    drives = DriveModel()
    base = select_base_parameters(robot, limits, drives)
    rng = np.random.default_rng(11)
    q, qd, qdd = random_task_states(limits, 30, rng)
    y = body_regressor(robot, q, qd, qdd, drives).reshape(-1, len(base.standard_names))
    x = rng.normal(size=len(base.standard_names))
    np.testing.assert_allclose(
        y @ x, y[:, base.columns] @ (base.regroup @ x), rtol=0, atol=1e-8 * np.abs(y @ x).max()
    )


def test_fixed_joints_shrink_the_base_set(co605):
    """Holding joints 1 and 2 still (Table XIII) removes their columns from the base set."""
    robot, limits = co605
    import dataclasses

    fixed = limits.fixed.copy()
    fixed[:2] = True
    values = limits.fixed_value.copy()
    values[:2] = np.radians([82.0, -107.0])
    held = dataclasses.replace(limits, fixed=fixed, fixed_value=values)
    base = select_base_parameters(robot, held, DriveModel())
    joints = {int(_strip(n).lstrip("MXYZIafvco")) for n in base.names}
    assert joints == {3, 4, 5, 6}
    assert base.n_base < 52
