"""The registry of optimisers (--optimizer chooses among the registered ones) and random search."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from excit_cli.commands.check import check_file
from excit_cli.errors import UnknownChoiceError
from excit_cli.excitation import search, tlbo
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.random_search import RandomSettings, random_search
from excit_cli.excitation.search import register, run_search, search_settings
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.registry import Registry


class _Teaching(type(tlbo.OPTIMIZER)):
    """TLBO registered under a second name."""

    name = "teaching"


def _only_tlbo() -> Registry[Any]:
    """A registry of TLBO alone, in place of the shipped one."""
    registry: Registry[Any] = Registry("optimizer")
    registry.register(tlbo.OPTIMIZER)
    return registry


def test_an_unknown_optimizer_lists_every_registered_one(monkeypatch):
    """A registry of 'tlbo' and 'teaching': a misspelt name is shown both, the closest first."""
    monkeypatch.setattr(search, "OPTIMIZERS", _only_tlbo())
    register(_Teaching())
    with pytest.raises(UnknownChoiceError) as caught:
        search_settings("teachin", None, None, None)
    assert str(caught.value) == (
        "unknown optimizer 'teachin' (did you mean 'teaching'?); valid: teaching, tlbo"
    )


def test_a_name_is_registered_once(monkeypatch):
    """Registering a second optimiser under 'tlbo' is refused; the first one stays."""
    monkeypatch.setattr(search, "OPTIMIZERS", _only_tlbo())
    with pytest.raises(ValueError, match="'tlbo' is already registered"):
        register(type(tlbo.OPTIMIZER)())
    assert search.OPTIMIZERS["tlbo"] is tlbo.OPTIMIZER


def _sphere_batch(raws: list[np.ndarray]) -> list[tuple[np.ndarray, float]]:
    """Each candidate clipped to [-2, 2] (the correction), scored by its distance to 1."""
    return [
        (np.clip(r, -2.0, 2.0), float(np.sum((np.clip(r, -2.0, 2.0) - 1.0) ** 2))) for r in raws
    ]


def test_random_search_spends_its_budget_exactly_whatever_the_batch():
    """20 evaluations in batches of 1, 4 or 7: the same answer, a history entry per batch."""
    runs = [
        random_search(_sphere_batch, 3, RandomSettings(20, size), np.random.default_rng(5))
        for size in (1, 4, 7)
    ]
    for run in runs:
        assert run.evaluations == 20 and not run.stopped_early
        np.testing.assert_array_equal(run.x, runs[0].x)
        assert run.f == runs[0].f == run.history[-1]
    np.testing.assert_array_equal(runs[2].history_evaluations, [7, 14, 20])


def test_random_search_trajectories_pass_the_continuous_time_check(co605, tmp_path):
    """co605 body, seeds 0-2: every coefficients.yaml passes excit check's continuous test."""
    robot, limits = co605
    problem = build_problem(robot, limits, ExcitationSettings(sample_period=0.05))
    search = search_settings("random", 4, None, 8)
    conds = []
    for seed in range(3):
        result = run_search(problem, search, seed, processes=1)
        path = tmp_path / f"coefficients_{seed}.yaml"
        path.write_text(coefficients_yaml(result.coefficients, limits))
        checked = check_file(path, limits)
        assert checked.continuous and checked.ok, checked.violations()
        assert (result.optimizer, result.evaluations) == ("random", 8)
        conds.append(result.cond)
    assert len(set(conds)) == 3  # each seed its own draws
