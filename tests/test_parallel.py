"""Two processes evaluate a class's independent candidates: the result is the one-process one."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from excit_cli.errors import EXIT_INTERNAL, SettingsError, WorkerError
from excit_cli.excitation.parallel import Pool, available_cores, can_fork
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, _learner_groups, solve, tlbo

needs_two = pytest.mark.skipif(
    not can_fork() or available_cores() < 2, reason="needs fork and two cores"
)


def _sphere(x: np.ndarray) -> float:
    return float(np.sum((x - 1.0) ** 2))


def _clip(x: np.ndarray) -> np.ndarray:
    return np.clip(x, -2.0, 2.0)


def _one_by_one(raws: list[np.ndarray]) -> list[tuple[np.ndarray, float]]:
    return [(_clip(r), _sphere(_clip(r))) for r in raws]


@pytest.mark.parametrize("population", [2, 3, 7, 15])
def test_batched_tlbo_makes_the_same_moves_as_one_candidate_at_a_time(population):
    """Batching whole classes and independent learners changes no draw and no acceptance."""
    for seed in range(5):
        settings = TLBOSettings(population, 6)
        serial = tlbo(_sphere, _clip, 5, settings, np.random.default_rng(seed))
        batched = tlbo(_sphere, _clip, 5, settings, np.random.default_rng(seed), batch=_one_by_one)
        np.testing.assert_array_equal(batched.x, serial.x)
        np.testing.assert_array_equal(batched.history, serial.history)
        assert batched.evaluations == serial.evaluations


@given(st.lists(st.integers(0, 14), min_size=2, max_size=15), st.integers(1, 15))
def test_a_learner_group_never_holds_a_partner_that_comes_before_its_learner(partners, size):
    """Groups are consecutive, at most ``size`` long, and independent within."""
    partners = [s if s != d else (d + 1) % len(partners) for d, s in enumerate(partners)]
    groups = _learner_groups(partners, size)
    assert [d for g in groups for d in g] == list(range(len(partners)))
    for group in groups:
        assert len(group) <= size
        for position, d in enumerate(group):
            assert partners[d] not in group[:position]


@needs_two
def test_two_processes_find_byte_identical_trajectories_to_one(co605):
    """Same seed, same coefficients, history and cond on 1 and 2 processes (co605 body)."""
    robot, limits = co605
    problem = build_problem(robot, limits, ExcitationSettings())
    one = solve(problem, TLBOSettings(5, 3), seed=4, processes=1)
    two = solve(problem, TLBOSettings(5, 3), seed=4, processes=2)
    assert (one.processes, two.processes) == (1, 2)
    for name in ("a", "b", "q0", "qd0", "qdd0"):
        np.testing.assert_array_equal(
            getattr(two.coefficients, name), getattr(one.coefficients, name)
        )
    np.testing.assert_array_equal(two.history, one.history)
    assert two.cond == one.cond and two.evaluations == one.evaluations == 35


def test_short_runs_stay_in_one_process_and_long_ones_use_two_cores(co605):
    """The default: one process below 100 evaluations, two above where two cores are free."""
    robot, limits = co605
    problem = build_problem(robot, limits, ExcitationSettings())
    assert solve(problem, TLBOSettings(2, 1), seed=0).processes == 1
    long_run = solve(problem, TLBOSettings(4, 12), seed=0)  # 100 evaluations
    assert long_run.processes == (2 if can_fork() and available_cores() >= 2 else 1)


def test_fewer_than_one_process_is_refused(co605):
    """processes = 0 is a settings error with the value in the message."""
    robot, limits = co605
    problem = build_problem(robot, limits, ExcitationSettings())
    with pytest.raises(SettingsError) as caught:
        solve(problem, TLBOSettings(2, 1), seed=0, processes=0)
    assert str(caught.value) == "the number of processes must be at least 1, got 0"


@needs_two
def test_a_failing_worker_is_reported_as_an_internal_error():
    """An exception in a worker comes back as a WorkerError (exit code 1), in words."""
    parent = os.getpid()

    def work(xs: list[np.ndarray]) -> list[tuple[np.ndarray, float]]:
        if os.getpid() != parent:
            raise ValueError("boom")
        return [(x, 0.0) for x in xs]

    with Pool(work, 2) as pool, pytest.raises(WorkerError) as caught:
        pool([np.zeros(2), np.ones(2)])
    assert str(caught.value) == "a worker process failed: ValueError: boom"
    assert caught.value.exit_code == EXIT_INTERNAL


@needs_two
def test_a_worker_that_dies_is_reported_not_waited_for():
    """A worker process that exits mid-batch ends the call with a WorkerError, no hang."""
    parent = os.getpid()

    def work(xs: list[np.ndarray]) -> list[tuple[np.ndarray, float]]:
        if os.getpid() != parent:
            os._exit(3)
        return [(x, 0.0) for x in xs]

    with Pool(work, 2) as pool, pytest.raises(WorkerError) as caught:
        pool([np.zeros(2), np.ones(2)])
    assert str(caught.value) == "a worker process ended during an evaluation"


def test_the_default_run_finds_the_trajectory_it_found_before_the_speed_work(co605):
    """Seed 3, paper settings: cond 61.8893216126, as with the per-sample pinocchio objective."""
    robot, limits = co605
    problem = build_problem(robot, limits, ExcitationSettings())
    result = solve(problem, TLBOSettings(15, 10), seed=3)
    assert result.cond == pytest.approx(61.8893216126, rel=1e-10)
    assert result.evaluations == 315 and result.feasible


@needs_two
def test_a_worker_gone_between_batches_is_reported_in_words():
    """Sending to a worker that has exited raises a WorkerError, not a BrokenPipeError."""
    with Pool(lambda xs: [(x, 0.0) for x in xs], 2) as pool:
        process, _ = pool._workers[0]
        process.kill()
        process.join()
        with pytest.raises(WorkerError) as caught:
            for _ in range(3):  # the first send may still fit in the pipe's buffer
                pool([np.zeros(2), np.ones(2)])
    assert str(caught.value) in (
        "a worker process ended between evaluations",
        "a worker process ended during an evaluation",
    )


@needs_two
def test_a_refused_fork_leaves_a_pool_of_the_processes_it_has(monkeypatch):
    """If a worker cannot be started, the pool evaluates with one process, same results."""
    import multiprocessing.process

    def refuse(self):
        raise OSError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(multiprocessing.process.BaseProcess, "start", refuse)
    with Pool(lambda xs: [(x, float(x.sum())) for x in xs], 2) as pool:
        assert pool.processes == 1
        assert [v for _, v in pool([np.zeros(2), np.ones(2)])] == [0.0, 2.0]


@needs_two
def test_an_interrupt_while_workers_are_forked_ends_those_already_started(monkeypatch):
    """Ctrl-C raised at the second fork: the first worker is ended, not left to notice."""
    import multiprocessing.process

    start = multiprocessing.process.BaseProcess.start
    started = []

    def start_once(self):
        if started:
            raise KeyboardInterrupt
        start(self)
        started.append(self)

    monkeypatch.setattr(multiprocessing.process.BaseProcess, "start", start_once)
    with pytest.raises(KeyboardInterrupt), Pool(lambda xs: [(x, 0.0) for x in xs], 3):
        pytest.fail("the pool started")
    assert len(started) == 1 and not started[0].is_alive()


@needs_two
def test_workers_end_when_the_main_process_is_killed(tmp_path):
    """SIGKILL of the main process leaves no worker behind (they notice within a second)."""
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "main.py"
    script.write_text(
        "import os, sys, time\n"
        "import numpy as np\n"
        "from excit_cli.excitation.parallel import Pool\n"
        "with Pool(lambda xs: [(x, 0.0) for x in xs], 2) as pool:\n"
        "    print(pool._workers[0][0].pid, flush=True)\n"
        "    time.sleep(60)\n"
    )
    main = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    worker = int(main.stdout.readline())
    main.send_signal(signal.SIGKILL)
    main.wait()
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(worker, signal.SIGKILL)
        pytest.fail("the worker outlived its main process")


@needs_two
def test_ctrl_c_during_a_two_process_run_prints_no_worker_traceback(tmp_path):
    """SIGINT reaches both processes; the worker ignores it and exits quietly."""
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "main.py"
    script.write_text(
        "import time\n"
        "import numpy as np\n"
        "from excit_cli.excitation.parallel import Pool\n"
        "def work(xs):\n"
        "    time.sleep(0.05)\n"
        "    return [(x, 0.0) for x in xs]\n"
        "try:\n"
        "    with Pool(work, 2) as pool:\n"
        "        print('ready', flush=True)\n"
        "        while True:\n"
        "            pool([np.zeros(2)] * 4)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
    )
    main = subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    assert main.stdout.readline() == "ready\n"
    time.sleep(0.3)
    os.killpg(main.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    out, err = main.communicate(timeout=10)
    assert out == "interrupted\n"
    assert "Traceback" not in err


@pytest.mark.parametrize("model", ["body", "payload"])
def test_algorithm1_on_a_batch_gives_each_candidate_the_bits_it_gets_alone(model):
    """correct_many = correct, to the bit, whatever the batch: the basis of 1 = 2 processes."""
    from excit_cli.inputs import resolve_inputs

    robot, limits = resolve_inputs("co605", None, None, model)
    problem = build_problem(robot, limits, ExcitationSettings(model=model))
    rng = np.random.default_rng(40)
    for size in (1, 2, 3, 7, 8, 15):
        raws = [
            rng.uniform(-3, 3, problem.n_vars) * 10.0 ** rng.uniform(-3, 3) for _ in range(size)
        ]
        raws[0][: problem.n_vars // 2] = 0.0  # a degenerate candidate among ordinary ones
        together = problem.correct_many(raws)
        for raw, x in zip(raws, together, strict=True):
            np.testing.assert_array_equal(x, problem.correct(raw))
