"""The benchmark: baselines honestly implemented, one checker, the paper's table."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.benchmarks.comparison.baselines import (
    PER_SAMPLE,
    HybridTrajectory,
    _bound_constraints,
    run_baseline,
)
from excit_cli.benchmarks.comparison.judge import SAMPLED_TOL, continuous_margins, worst_violation
from excit_cli.benchmarks.comparison.paper import PAPER
from excit_cli.benchmarks.comparison.tables import (
    QUICK,
    _problem,
    compare_methods,
    table_rows,
)
from excit_cli.cli.app import app
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.trajectory.constraints import margins

runner = CliRunner()


@pytest.fixture(scope="module")
def problem():
    return _problem(QUICK)


def test_the_common_checker_equals_the_exact_extrema_on_a_fourier_trajectory(problem):
    """continuous_margins (grid + Newton) agrees with the root-based margins to 1e-9."""
    coeffs = solve(problem, TLBOSettings(2, 1), seed=4).coefficients
    exact, common = margins(coeffs, problem.limits), continuous_margins(coeffs, problem.limits)
    for name in ("pos_um", "pos_lm", "vel_um", "vel_lm", "acc_um", "acc_lm"):
        np.testing.assert_allclose(
            getattr(common, name),
            getattr(exact, name),
            rtol=0,
            atol=1e-9 * np.abs(getattr(exact, name)).max() + 1e-12,
        )


def test_hybrid_trajectory_starts_at_rest_and_its_derivatives_are_consistent():
    """Eq. 4-7: qd(0) = qdd(0) = 0 for any coefficients; derivatives match differences."""
    rng = np.random.default_rng(1)
    traj = HybridTrajectory(
        rng.normal(size=(2, 4)), rng.normal(size=(2, 4)), np.zeros(2), 6.0, np.array([True, True])
    )
    _, qd, qdd = traj.derivatives(np.array([0.0]), 2)
    np.testing.assert_allclose(qd[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(qdd[:, 0], 0.0, atol=1e-12)
    t, h = np.linspace(0.5, 5.5, 50), 1e-6
    values = traj.derivatives(t, 3)
    for k in range(3):
        fd = (traj.derivatives(t + h, k)[k] - traj.derivatives(t - h, k)[k]) / (2 * h)
        np.testing.assert_allclose(values[k + 1], fd, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("method", ["A1", "A2", "B1", "B2", "C1", "C2"])
def test_baselines_count_every_call_and_stop_at_the_first_iteration_after_the_budget(
    problem, method
):
    """A budget of 4 calls ends after the first finite-difference gradient, as in fmincon."""
    run = run_baseline(problem, method, seed=0, max_evaluations=4)
    n_vars = len(run.x)
    assert n_vars + 1 <= run.evaluations <= 3 * (n_vars + 1)
    assert run.wall_time_s > 0 and np.isfinite(run.cond)


def test_quick_benchmark_runs_every_method_and_ours_always_succeeds(tmp_path):
    """--quick: the table has all eight methods; ours and CMA-ES succeed 100 % at ours' budget."""
    result = runner.invoke(app, ["benchmark", "--quick", "--out", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    rows = {r["method"]: r for r in doc["methods"]}
    assert list(rows) == ["ours", "cma-es", "A1", "A2", "B1", "B2", "C1", "C2"]
    assert rows["ours"]["success_rate"] == 1.0 and rows["ours"]["runs"] == 2
    assert rows["cma-es"]["success_rate"] == 1.0
    assert rows["cma-es"]["evaluations_max"] == rows["ours"]["evaluations_max"] == 6
    names = {p.name for p in tmp_path.iterdir()}
    assert {
        "benchmark.md",
        "benchmark.csv",
        "benchmark.png",
        "margins_ours.csv",
        "margins_C2.csv",
    } <= names
    assert "| succ.rate (sampled) [%] | 100 |" in (tmp_path / "benchmark.md").read_text()


def test_the_json_printed_is_the_benchmark_json_written(tmp_path):
    """--json prints benchmark.json's document, serialised from the same outcome."""
    args = ["benchmark", "--quick", "--methods", "ours", "--runs", "1", "--json"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path)])
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout) == json.loads((tmp_path / "benchmark.json").read_text())


def test_unknown_scenario_and_method_are_refused():
    """Bad --scenario / --methods exit 2 with the valid choices."""
    bad = runner.invoke(app, ["benchmark", "--scenario", "single"])
    assert bad.exit_code == 2
    assert bad.stderr.strip() == (
        "error: unknown scenario 'single' (did you mean "
        "'single-step'?); valid: multistep, payload-1s, payload-20s, "
        "payload-20s-wall, payload-5s, quick, single-step"
    )
    bad = runner.invoke(app, ["benchmark", "--quick", "--methods", "ours,D1"])
    assert bad.exit_code == 2
    assert bad.stderr.strip().startswith("error: unknown method 'D1'")


def test_run_benchmark_reports_the_real_evaluation_counts():
    """Our evaluations are N_pop (1 + 2 N_iter); baselines report what they really used."""
    result = compare_methods("quick", 1, ("ours", "B1"))
    ours, b1 = result.methods
    assert ours.evaluations.tolist() == [QUICK.population * (1 + 2 * QUICK.iterations)]
    assert b1.evaluations[0] > QUICK.evaluations


@pytest.fixture(scope="module")
def ours(problem):
    return solve(problem, TLBOSettings(2, 1), seed=4).coefficients


def _scaled(coeffs, factor):
    """Velocity and acceleration (and the position excursion) times ``factor``."""
    return dataclasses.replace(
        coeffs,
        a=coeffs.a * factor,
        b=coeffs.b * factor,
        qd0=coeffs.qd0 * factor,
        qdd0=coeffs.qdd0 * factor,
    )


def test_a_trajectory_1e_7_beyond_its_velocity_bound_fails_only_the_continuous_judge(problem, ours):
    """Our result scaled by 1 + 1e-7: joint4 at 4.561 s misses by 1e-7 of its bound."""
    scaled = _scaled(ours, 1 + 1e-7)
    anywhere = worst_violation(scaled, problem.limits)
    at_samples = worst_violation(scaled, problem.limits, problem.times)
    assert not continuous_margins(scaled, problem.limits).feasible
    assert (anywhere.joint, anywhere.quantity, anywhere.unit) == (
        "joint4",
        "velocity upper",
        "rad/s",
    )
    assert anywhere.relative == pytest.approx(1e-7, rel=1e-6)
    assert anywhere.time_s == pytest.approx(4.561, abs=ours.period / 6000)
    assert at_samples.amount <= SAMPLED_TOL


def test_the_sampled_worst_violation_is_the_value_at_its_sample(problem, ours):
    """Scaled by 1.01, the worst sample is joint4's velocity at t = 4.55 s, to round-off."""
    scaled = _scaled(ours, 1.01)
    worst = worst_violation(scaled, problem.limits, problem.times)
    assert (worst.joint, worst.quantity, worst.time_s) == ("joint4", "velocity upper", 4.55)
    _, qd, _ = scaled.evaluate(np.array([4.55]))
    joint = problem.limits.joint_names.index("joint4")
    assert worst.amount == pytest.approx(qd[joint, 0] - problem.limits.qd_max[joint], rel=1e-12)
    assert worst.amount > SAMPLED_TOL


def test_benchmark_json_tells_where_every_failing_run_fails(tmp_path):
    """Each run has both verdicts; a failing one its worst violation under each judge."""
    result = runner.invoke(
        app, ["benchmark", "--quick", "--methods", "ours,B2", "--out", str(tmp_path), "--json"]
    )
    assert result.exit_code == 0, result.stderr
    ours_row, b2_row = json.loads(result.stdout)["methods"]
    assert [r["worst_violation"] for r in ours_row["runs_detail"]] == [None, None]
    for run in b2_row["runs_detail"]:
        assert not run["success_sampled"] and not run["success_continuous"]
        assert set(run["worst_violation"]) == {"continuous", "sampled"}
        assert run["worst_violation"]["sampled"]["amount"] > SAMPLED_TOL
    header = (tmp_path / "benchmark.csv").read_text().splitlines()[0].split(",")
    assert header[2:4] == ["success_rate", "success_rate_sampled"]


def test_every_paper_figure_sits_in_a_row_of_our_table():
    """PAPER's row names are our table's, so no figure is silently dropped."""
    result = compare_methods("quick", 1, ("ours",))
    ours_rows = {name for name, _ in table_rows(result, paper=True)}
    for figures in PAPER.values():
        assert set(figures.rows) <= ours_rows
        assert all(len(cells) == 7 for cells in figures.rows.values())


def test_paper_cells_read_ours_then_the_paper():
    """--paper: B2 on Table XI reads "0 / 55"; rows the paper lacks show ours alone."""
    result = dataclasses.replace(compare_methods("quick", 1, ("ours", "B2")), scenario="multistep")
    rows = dict(table_rows(result, paper=True))
    assert rows["succ.rate (sampled) [%]"] == ["100 / 100", "0 / 55"]
    assert rows["succ.rate (continuous) [%]"] == ["100", "0"]
    assert rows["min.cond"][1] == "- / 110.39"
    assert rows["func.eval max"] == [str(m.evaluations.max()) for m in result.methods]


def test_paper_flag_prints_the_table_with_its_caption(tmp_path):
    """--paper on a scenario without a paper table: ours alone, the cond caption below."""
    result = runner.invoke(
        app, ["benchmark", "--quick", "--methods", "ours", "--paper", "--out", str(tmp_path)]
    )
    assert result.exit_code == 0, result.stderr
    words = " ".join(result.stdout.split())
    assert "│ succ.rate (sampled) [%] │ 100 │" in words
    assert "cond: over the runs that pass the sampled judge." in words


@pytest.mark.slow  # the quick benchmark twice over, end to end: CI's profile
def test_two_processes_give_the_same_results_as_one_on_the_quick_scenario():
    """--processes 2: conds, verdicts, evaluations and violations equal those of one process."""
    one, two = (compare_methods("quick", 2, processes=n) for n in (1, 2))
    for a, b in zip(one.methods, two.methods, strict=True):
        assert a.method == b.method
        assert a.conds.tolist() == b.conds.tolist()
        assert a.feasible.tolist() == b.feasible.tolist()
        assert a.sampled.tolist() == b.sampled.tolist()
        assert a.evaluations.tolist() == b.evaluations.tolist()
        assert a.worst == b.worst
    assert (one.processes, two.processes) == (1, 2)


def test_every_run_records_its_cpu_time_beside_its_wall_time(tmp_path):
    """benchmark.json: cpu_s and cost_s per run, not the csv (seeds only); the table: CPU."""
    result = runner.invoke(
        app,
        [
            "benchmark",
            "--quick",
            "--methods",
            "ours,B2",
            "--processes",
            "2",
            "--out",
            str(tmp_path),
        ],
    )
    assert result.exit_code == 0, result.stderr
    doc = json.loads((tmp_path / "benchmark.json").read_text())
    assert doc["processes"] == 2
    for method in doc["methods"]:
        assert method["max_cpu_s"] == max(r["cpu_s"] for r in method["runs_detail"])
        assert all(r["cpu_s"] > 0 and r["cost_s"] > 0 for r in method["runs_detail"])
    header = (tmp_path / "benchmark.csv").read_text().splitlines()[0].split(",")
    assert "max_cpu_s" not in header and "max_cost_s" not in header
    assert "| opti.cost max (CPU) [s] |" in (tmp_path / "benchmark.md").read_text()


def test_zero_processes_are_refused_before_any_run(tmp_path):
    """--processes 0 exits 2 with one line and writes nothing."""
    out = tmp_path / "out"
    bad = runner.invoke(app, ["benchmark", "--quick", "--processes", "0", "--out", str(out)])
    assert bad.exit_code == 2
    assert bad.stderr.strip() == "error: --processes must be at least 1, got 0"
    assert not out.exists()


def test_slsqp_sees_one_constraint_per_joint_bound_and_sample_whose_minima_are_the_extrema(
    problem, ours
):
    """Per sample: 4 x moving joints x samples values; each bound's minimum is its extremum."""
    states = ours.evaluate(problem.times)
    each = _bound_constraints(problem, states, per_sample=True)
    extrema = _bound_constraints(problem, states)
    n_moving, n_samples = problem.n_moving, len(problem.times)
    assert each.shape == (4 * n_moving * n_samples,)
    np.testing.assert_allclose(
        each.reshape(4, n_moving, n_samples).min(axis=2).ravel(), extrema, rtol=0, atol=1e-12
    )
    assert PER_SAMPLE == {"SLSQP": True, "trust-constr": False}


def test_slsqp_with_constraints_per_sample_ends_within_the_sampled_tolerance_on_quick(problem):
    """A1 seed 0 on the quick scenario passes the sampled judge (it did not on the extrema)."""
    run = run_baseline(problem, "A1", seed=0, max_evaluations=4)
    worst = worst_violation(run.trajectory, problem.limits, problem.times)
    assert worst.amount <= SAMPLED_TOL
