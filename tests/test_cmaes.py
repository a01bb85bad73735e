"""CMA-ES over the feasible map, the evaluation budget both optimisers honour, --optimizer."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from rich.console import Console
from typer.testing import CliRunner

from excit_cli.cli import views
from excit_cli.cli.app import app
from excit_cli.errors import SettingsError, UnknownChoiceError
from excit_cli.excitation.cmaes import CMAESSettings, active_indices, cmaes, solve_cmaes
from excit_cli.excitation.parallel import available_cores, can_fork
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.search import get_optimizer, search_settings
from excit_cli.excitation.tlbo import TLBOSettings, tlbo
from excit_cli.plots.optimize import ConvergenceCurve, plot_convergence

runner = CliRunner()
needs_two = pytest.mark.skipif(
    not can_fork() or available_cores() < 2, reason="needs fork and two cores"
)
# Coarse samples keep the co605 runs short (T_f / dt = 120 > 2L).
COARSE = ExcitationSettings(sample_period=0.05)


def _sphere(x: np.ndarray) -> float:
    return float(np.sum((x - 1.0) ** 2))


def _clip(x: np.ndarray) -> np.ndarray:
    return np.clip(x, -2.0, 2.0)


def _counted(calls: list[int]):
    def evaluate(raws: list[np.ndarray]) -> list[tuple[np.ndarray, float]]:
        calls.append(len(raws))
        return [(_clip(r), _sphere(_clip(r))) for r in raws]

    return evaluate


def test_the_active_coefficients_are_every_moving_joints_a_and_b():
    """With L = 2 and two joints: a_1, a_2, b_1, b_2 of each, never q0, qd0, qdd0."""
    np.testing.assert_array_equal(active_indices(2, 2), [0, 1, 2, 3, 7, 8, 9, 10])


def test_cmaes_spends_its_budget_exactly_and_cuts_the_last_generation():
    """40 evaluations at lambda 6: six whole generations and one of 4."""
    calls: list[int] = []
    settings = CMAESSettings(evaluations=40, population=6)
    run = cmaes(_counted(calls), 6, np.arange(6), settings, np.random.default_rng(0))
    assert calls == [6] * 6 + [4]
    assert run.evaluations == 40 and not run.stopped_early
    np.testing.assert_array_equal(run.history_evaluations, [6, 12, 18, 24, 30, 36, 40])
    assert np.all(np.diff(run.history) <= 0) and run.f == run.history[-1]


def test_cmaes_of_one_seed_is_reproducible_and_leaves_numpys_generator_alone():
    """Same seed, same run; numpy's global generator is as it was before."""
    np.random.seed(5)
    expected = np.random.get_state()[1].copy()
    np.random.seed(5)
    runs = [
        cmaes(_counted([]), 4, np.arange(4), CMAESSettings(30), np.random.default_rng(7))
        for _ in range(2)
    ]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    np.testing.assert_array_equal(np.random.get_state()[1], expected)


def test_tlbo_under_a_budget_makes_the_full_runs_moves_until_it_is_spent():
    """Budget 40 at N_pop 5: 4 iterations, the last cut after its teacher phase."""
    settings = TLBOSettings.for_budget(40, 5, 3.0)
    assert (settings.iterations, settings.evaluations) == (4, 40)
    calls: list[int] = []

    def counted(x: np.ndarray) -> float:
        calls.append(1)
        return _sphere(x)

    cut = tlbo(counted, _clip, 5, settings, np.random.default_rng(1))
    full = tlbo(_sphere, _clip, 5, TLBOSettings(5, 4), np.random.default_rng(1))
    assert len(calls) == cut.evaluations == 40 and not cut.stopped_early
    np.testing.assert_array_equal(cut.history_evaluations, [5, 15, 25, 35, 40])
    np.testing.assert_array_equal(cut.history[:4], full.history[:4])


def test_tlbo_cuts_a_budget_inside_a_phase_at_the_exact_evaluation():
    """Budget 17 at N_pop 5, one candidate at a time: 17 evaluations, not 25."""
    settings = TLBOSettings.for_budget(17, 5, 3.0)
    run = tlbo(_sphere, _clip, 3, settings, np.random.default_rng(2))
    assert (settings.iterations, run.evaluations) == (2, 17)


@needs_two
def test_cmaes_finds_byte_identical_trajectories_on_one_and_two_processes(co605):
    """Same seed, same coefficients, history and cond on 1 and 2 processes (co605 body)."""
    problem = build_problem(*co605, COARSE)
    one = solve_cmaes(problem, CMAESSettings(24, 6), seed=3, processes=1)
    two = solve_cmaes(problem, CMAESSettings(24, 6), seed=3, processes=2)
    assert (one.processes, two.processes) == (1, 2)
    for name in ("a", "b", "q0", "qd0", "qdd0"):
        np.testing.assert_array_equal(
            getattr(two.coefficients, name), getattr(one.coefficients, name)
        )
    np.testing.assert_array_equal(two.history, one.history)
    assert two.cond == one.cond and two.evaluations == 24 and one.feasible


def test_a_time_budget_ends_cmaes_after_its_first_generation(co605):
    """1 microsecond: one generation, stopped early, still feasible."""
    problem = build_problem(*co605, COARSE)
    run = solve_cmaes(problem, CMAESSettings(100, 5), seed=0, time_budget=1e-6, processes=1)
    assert run.evaluations == 5 and run.stopped_early and run.feasible
    assert run.optimizer == "cma-es"


def test_the_population_follows_the_budget_up_to_cmas_default():
    """lambda = budget / 50, at least 4, at most 4 + 3 ln(n) (15 for co605's 48)."""
    assert [CMAESSettings(n).population_for(48) for n in (30, 315, 500, 3000)] == [4, 6, 10, 15]
    assert CMAESSettings(3000, population=9).population_for(48) == 9


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ("tlbo", None, 4, 100),
            "give --iterations or --evaluations, not both (TLBO sizes its iterations to "
            "--evaluations)",
        ),
        (
            ("cma-es", None, 4, None),
            "--iterations is TLBO's; give CMA-ES its budget with --evaluations",
        ),
        (
            ("tlbo", 15, None, 10),
            "--evaluations 10 must be at least the TLBO population 15 (the first class)",
        ),
        (("cma-es", None, None, 0), "--evaluations must be at least 1, got 0"),
    ],
)
def test_contradicting_search_options_are_refused_in_words(args, message):
    """Each conflict is one SettingsError naming the options."""
    with pytest.raises(SettingsError) as caught:
        search_settings(*args, 3.0)
    assert str(caught.value) == message


def test_an_unknown_optimizer_lists_the_valid_ones():
    """--optimizer cmaes: did you mean cma-es."""
    with pytest.raises(UnknownChoiceError) as caught:
        search_settings("cmaes", None, None, None, 3.0)
    assert str(caught.value) == (
        "unknown optimizer 'cmaes' (did you mean 'cma-es'?); valid: cma-es, random, tlbo"
    )


def test_optimize_with_cma_es_reports_the_optimizer_and_passes_check(tmp_path):
    """--optimizer cma-es --evaluations 14: report names it; excit check exits 0."""
    out = tmp_path / "run"
    result = runner.invoke(
        app,
        [
            *("optimize", "--optimizer", "cma-es", "--evaluations", "14"),
            *("--population", "4", "--sample-period", "0.05", "--out", str(out), "--json"),
        ],
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["optimizer"]["name"] == "cma-es" and report["optimizer"]["population"] == 4
    assert report["optimizer"]["budget"] == report["evaluations"] == 14
    assert report["history_evaluations"] == [4, 8, 12, 14]
    assert (out / "convergence.png").stat().st_size > 0
    check = runner.invoke(
        app, ["check", str(out / "coefficients.yaml"), "--limits", "configs/co605_body.yaml"]
    )
    assert check.exit_code == 0, check.output


def test_optimize_refuses_iterations_with_evaluations_in_one_line(tmp_path):
    """Exit 2, one line, nothing written."""
    out = tmp_path / "run"
    result = runner.invoke(
        app, ["optimize", "--iterations", "3", "--evaluations", "50", "--out", str(out)]
    )
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: give --iterations or --evaluations, not both (TLBO sizes its iterations to "
        "--evaluations)"
    )
    assert not out.exists()


def test_the_progress_bar_names_the_optimizer():
    """CMA-ES's bar reads CMA-ES, its evaluations and best value."""
    buffer = io.StringIO()
    console = Console(file=buffer, force_terminal=True, width=100)
    label = get_optimizer("cma-es").label
    with views.tlbo_progress(console, label=label) as advance:
        advance(4, 10, "best cond 61.5")
    assert "CMA-ES" in buffer.getvalue() and "cond 61.5" in buffer.getvalue()


def test_two_optimizers_share_one_convergence_plot(tmp_path):
    """Curves of different evaluation counts go on one evaluations axis."""
    path = tmp_path / "convergence.png"
    curves = [
        ConvergenceCurve("TLBO", np.array([15, 45, 75]), np.array([90.0, 70.0, 64.0])),
        ConvergenceCurve("CMA-ES", np.array([6, 12, 18, 24]), np.array([95.0, 60.0, 58.0, 55.0])),
    ]
    plot_convergence(curves, "cond", path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
