"""One bookkeeping for TLBO and CMA-ES runs, cma kept to its own calls, one entry point."""

from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.excitation.bookkeeping import SearchRun
from excit_cli.excitation.cmaes import CMAESSettings, cmaes

runner = CliRunner()


def _evaluate(raws: list[np.ndarray]) -> list[tuple[np.ndarray, float]]:
    """Clip to [-2, 2] (the correction), then the squared distance to 1 (inf beyond 12)."""
    results = []
    for raw in raws:
        x = np.clip(raw, -2.0, 2.0)
        value = float(np.sum((x - 1.0) ** 2))
        results.append((x, value if value <= 12.0 else float("inf")))
    return results


def test_a_search_run_cuts_the_batch_past_its_budget_and_keeps_the_first_best():
    """Limit 5, batches of 3: the second is cut to 2; of two equal values the first stays."""
    progress: list[tuple[int, float]] = []
    run = SearchRun(_evaluate, None, lambda n, best: progress.append((n, best)), 5)
    first = [np.full(2, 1.5), np.full(2, 0.5), np.full(2, 9.0)]
    assert len(run(first)) == 3
    run.record()
    second = [np.full(2, 1.5), np.full(2, 0.0), np.full(2, 1.0)]
    assert len(run(second)) == 2 and run.ended()
    run.record()
    assert progress == [(1, 0.5), (2, 0.5), (3, 0.5), (4, 0.5), (5, 0.5)]
    assert run.best_raw is first[0] and run.best_x is not None
    outcome = run.outcome(run.best_x, run.best)
    assert (outcome.f, outcome.evaluations, outcome.stopped_early) == (0.5, 5, False)
    np.testing.assert_array_equal(outcome.history, [0.5, 0.5])
    np.testing.assert_array_equal(outcome.history_evaluations, [3, 5])


def test_a_search_run_polls_its_stop_only_while_budget_is_left():
    """A stop that says yes on its second poll; no poll once the budget is spent."""
    polls: list[int] = []

    def should_stop() -> bool:
        polls.append(run.count)
        return len(polls) == 2

    run = SearchRun(_evaluate, should_stop, None, 4)
    run([np.zeros(2)])
    assert not run.stop()
    run([np.zeros(2)])
    assert run.stop() and run.timed_out and run.stop()
    assert polls == [1, 2]
    spent = SearchRun(_evaluate, should_stop, None, 1)
    spent([np.zeros(2)])
    assert spent.stop() and not spent.timed_out and polls == [1, 2]


def test_cmaes_draws_the_same_whatever_numpys_global_generator_does_between_its_calls():
    """A progress callback drawing from np.random changes neither the run nor cma's stream."""
    settings = CMAESSettings(evaluations=30, population=5)

    def draws(n: int, best: float) -> None:
        np.random.random(3)

    plain = cmaes(_evaluate, 6, np.arange(6), settings, np.random.default_rng(4))
    drawn = cmaes(_evaluate, 6, np.arange(6), settings, np.random.default_rng(4), None, draws)
    np.testing.assert_array_equal(drawn.x, plain.x)
    np.testing.assert_array_equal(drawn.history, plain.history)


def test_a_degenerate_cmaes_restarts_from_its_best_and_still_spends_its_budget():
    """sigma0 1e-300: cma's own tests fire every generation; 40 evaluations all the same."""
    settings = CMAESSettings(evaluations=40, population=4, sigma0=1e-300)
    runs = [cmaes(_evaluate, 6, np.arange(6), settings, np.random.default_rng(0)) for _ in "ab"]
    assert runs[0].evaluations == 40 and not runs[0].stopped_early
    np.testing.assert_array_equal(runs[0].history_evaluations, np.arange(4, 41, 4))
    np.testing.assert_array_equal(runs[1].x, runs[0].x)


def test_the_benchmarks_ours_and_cma_es_rows_are_the_runs_excit_optimize_makes(tmp_path):
    """--quick seed 1: cond and evaluations of each row equal optimize's at that budget."""
    bench = runner.invoke(
        app,
        [
            *("benchmark", "--quick", "--runs", "2", "--methods", "ours,cma-es"),
            *("--out", str(tmp_path / "bench"), "--json"),
        ],
    )
    assert bench.exit_code == 0, bench.output
    rows = {m["method"]: m["runs_detail"][1] for m in json.loads(bench.stdout)["methods"]}
    budgets = {"ours": ["--population", "2", "--iterations", "1"], "cma-es": ["--evaluations", "6"]}
    for method, optimizer in (("ours", "tlbo"), ("cma-es", "cma-es")):
        result = runner.invoke(
            app,
            [
                *("optimize", "--optimizer", optimizer, *budgets[method], "--model", "payload"),
                *("--sample-period", "0.05", "--seed", "1", "--processes", "1", "--no-plots"),
                *("--out", str(tmp_path / method), "--json"),
            ],
        )
        assert result.exit_code == 0, result.output
        report = json.loads(result.stdout)
        assert (rows[method]["cond"], rows[method]["evaluations"]) == (
            report["cond"],
            report["evaluations"],
        )
