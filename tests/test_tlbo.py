"""TLBO (Sec. IV) on the excitation problem and on a plain test function."""

from __future__ import annotations

import numpy as np
import pytest

from excit_cli.errors import SettingsError
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve, tlbo


def _sphere(x: np.ndarray) -> float:
    return float(np.sum((x - 1.0) ** 2))


def test_tlbo_history_never_increases_and_ends_below_its_initial_best():
    """Greedy acceptance: the best value per iteration is non-increasing."""
    result = tlbo(_sphere, lambda x: x, 5, TLBOSettings(10, 100), np.random.default_rng(0))
    assert np.all(np.diff(result.history) <= 0)
    assert result.f < result.history[0]
    assert result.f == pytest.approx(0.0, abs=1e-4)


def test_tlbo_makes_the_papers_number_of_evaluations():
    """N_pop + 2 N_pop N_iter: 315 for 15/10, 6 for the single step 2/1."""
    for pop, it, expected in ((15, 10, 315), (2, 1, 6)):
        result = tlbo(_sphere, lambda x: x, 3, TLBOSettings(pop, it), np.random.default_rng(1))
        assert result.evaluations == expected


def test_every_evaluated_candidate_is_corrected_first():
    """The objective only ever sees vectors that went through the correction."""
    seen = []

    def correct(x):
        return np.clip(x, -0.5, 0.5)

    def objective(x):
        seen.append(x.copy())
        return _sphere(x)

    result = tlbo(objective, correct, 4, TLBOSettings(6, 3), np.random.default_rng(2))
    assert np.all(np.abs(np.array(seen)) <= 0.5)
    assert np.all(np.abs(result.x) <= 0.5)


def test_same_seed_same_result_different_seed_different_result():
    """TLBO draws all its randomness from the generator it is given."""

    def run(seed):
        return tlbo(_sphere, lambda x: x, 4, TLBOSettings(5, 3), np.random.default_rng(seed)).x

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_a_stop_request_returns_the_best_member_so_far():
    """should_stop ends the run early with the best member evaluated, even mid-class."""
    for polls in (3, 9):
        seen: list[float] = []
        calls: list[int] = []

        def objective(x, seen=seen):
            seen.append(_sphere(x))
            return seen[-1]

        def stop(calls=calls, polls=polls):
            calls.append(1)
            return len(calls) >= polls

        result = tlbo(
            objective,
            lambda x: x,
            3,
            TLBOSettings(6, 50),
            np.random.default_rng(5),
            should_stop=stop,
        )
        assert result.stopped_early and result.evaluations == polls
        assert result.f == min(seen) == _sphere(result.x)


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"population": 1}, "the population must be at least 2, got 1"),
        ({"iterations": -1}, "the iterations must be 0 or more, got -1"),
        ({"init_range": 0.0}, "the init range must be positive, got 0.0"),
    ],
)
def test_invalid_tlbo_settings_are_refused_with_the_value(settings, message):
    """Each setting says its valid range and the value received."""
    with pytest.raises(SettingsError, match=message):
        TLBOSettings(**settings)


def test_single_step_run_on_co605_is_feasible_and_improves_on_its_start(co605):
    """N_iter 1, N_pop 2: six evaluations, feasible in continuous time."""
    robot, limits = co605
    problem = build_problem(robot, limits, ExcitationSettings())
    result = solve(problem, TLBOSettings(2, 1), seed=0)
    assert result.feasible, result.margins.violations()
    assert result.evaluations == 6
    assert result.cond <= result.history[0]
    assert 1.0 < result.cond < 1e4
