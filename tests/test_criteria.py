"""Optimality criteria of H_b."""

from __future__ import annotations

from typing import get_args

import numpy as np
import pytest

from excit_cli.choices import Criterion
from excit_cli.errors import UnknownChoiceError
from excit_cli.excitation.criteria import (
    CRITERIA,
    condition_number,
    condition_number_qr,
    get_criterion,
    hadamard,
)


def _matrix_with_cond(cond: float, seed: int, rows: int = 4500, cols: int = 52) -> np.ndarray:
    rng = np.random.default_rng(seed)
    u, _ = np.linalg.qr(rng.normal(size=(rows, cols)))
    v, _ = np.linalg.qr(rng.normal(size=(cols, cols)))
    return (u * np.geomspace(cond, 1.0, cols)) @ v.T * 7.0


@pytest.mark.parametrize("cond", [1.0, 3.0, 50.0, 999.0, 1001.0, 1e4])
def test_fast_cond_agrees_with_numpy_to_1e_8_up_to_1e4(cond):
    """The Gram route (with its QR fallback above 1e3) equals numpy's SVD cond to 1e-8."""
    for seed in range(3):
        h = _matrix_with_cond(cond, seed)
        reference = np.linalg.cond(h)
        assert condition_number(h) == pytest.approx(reference, rel=1e-8)
        assert condition_number_qr(h) == pytest.approx(reference, rel=1e-8)


def test_rank_deficient_or_non_finite_matrices_are_never_preferred():
    """A zero column gives a numerically singular cond; a NaN gives inf; never an exception."""
    h = _matrix_with_cond(10.0, 0, rows=200, cols=5)
    h[:, 2] = 0.0
    assert condition_number(h) > 1e15
    h[0, 0] = np.nan
    assert condition_number(h) == float("inf")
    assert hadamard(h) == float("inf")


def test_hadamard_log_form_equals_minus_log_of_the_column_norm_product():
    """J_2 of eq. 10 in log form, computed where the product itself is representable."""
    h = _matrix_with_cond(5.0, 1, rows=50, cols=4)
    expected = -np.log(np.prod(np.sum(h**2, axis=0)))
    assert hadamard(h) == pytest.approx(expected, rel=1e-12)


def test_unknown_criterion_lists_the_valid_ones():
    """The error names the valid criteria."""
    with pytest.raises(
        UnknownChoiceError,
        match="unknown criterion 'kond' \\(did you mean "
        "'cond'\\?\\); valid: cond, hadamard, logdet",
    ):
        get_criterion("kond")


@pytest.mark.parametrize("model", ["body", "payload"])
def test_the_objective_equals_numpys_cond_of_the_pinocchio_observation_matrix(co605, model):
    """Batched regressor + leading-block Gram + eigenvalue cond = numpy cond to 1e-8."""
    from excit_cli.dynamics.payload import PayloadPlan
    from excit_cli.dynamics.regressor import inertial_regressor
    from excit_cli.excitation.problem import ExcitationSettings, build_problem
    from excit_cli.inputs import resolve_inputs

    robot, limits = resolve_inputs("co605", None, None, model)
    problem = build_problem(robot, limits, ExcitationSettings(model=model))
    rng = np.random.default_rng(30)
    for _ in range(10):
        x = problem.correct(rng.uniform(-3, 3, problem.n_vars))
        q, qd, qdd = problem.decode(x).evaluate(problem.times)
        y = inertial_regressor(robot, q.T, qd.T, qdd.T)[:, limits.moving]
        if isinstance(problem.plan, PayloadPlan):
            j = problem.plan.frame.joint
            h = (y[:, :, 10 * j : 10 * j + 10] @ problem.plan.frame.transform).reshape(-1, 10)
        else:
            width = problem.settings.drives.per_joint()  # 10 inertial + drive columns
            h = problem.plan(q.T, qd.T, qdd.T)  # drive columns as the plan fills them
            inertial = [k for k, c in enumerate(problem.base.columns) if c % width < 10]
            cols = [10 * (c // width) + c % width for c in problem.base.columns if c % width < 10]
            h[:, inertial] = y[:, :, cols].reshape(-1, len(cols))
        assert problem.objective(x) == pytest.approx(np.linalg.cond(h), rel=1e-8)


def test_the_criterion_type_names_exactly_the_criteria_there_are():
    """choices.Criterion and the CRITERIA table list the same names, in the same order."""
    assert get_args(Criterion) == tuple(CRITERIA)
