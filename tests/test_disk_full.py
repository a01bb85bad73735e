"""A disk that fills up while the outputs are written (issue 26, item 12): one line, exit 2,
nothing half-written, the previous set kept.

The disk is made full for real: the soft file size limit (RLIMIT_FSIZE, ``ulimit -f``) of this
process is lowered around the command, so the kernel refuses every write past it with EFBIG as
a full file system refuses it with ENOSPC (Python ignores SIGXFSZ, the signal that would end
the process instead). It needs no privileges, unlike a small mounted file system.
"""

from __future__ import annotations

import resource
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.inputs import resolve_inputs

runner = CliRunner()
LIMIT = 100_000  # [bytes]: more than any input here, less than three periods of any export
ROOM = "the file size limit (ulimit -f) is 100 kB"


@cache
def _coefficients() -> str:
    """A feasible scara4 trajectory (Algorithm 1 on a seeded random vector), as its file."""
    robot, limits = resolve_inputs("scara4", None, None)
    problem = build_problem(robot, limits, ExcitationSettings())
    x = np.random.default_rng(3).uniform(-3, 3, problem.n_vars)
    return coefficients_yaml(problem.decode(problem.correct(x)), limits)


@contextmanager
def _full_disk() -> Iterator[None]:
    """Writes past :data:`LIMIT` bytes into any one file fail, as on a full disk."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))


def _export(tmp_path: Path, *args: str):
    (tmp_path / "c.yaml").write_text(_coefficients())
    with _full_disk():
        return runner.invoke(
            app,
            ["export", str(tmp_path / "c.yaml"), "--robot", "scara4", "--cycles", "3", *args],
        )


def _left(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.parametrize(
    ("storage", "reason"),
    [("sqlite3", "SQLite: disk I/O error"), ("mcap", "File too large")],
)
def test_a_bag_export_on_a_full_disk_is_one_line_and_leaves_no_bag(tmp_path, storage, reason):
    bag = tmp_path / "bag"
    result = _export(tmp_path, "--format", "ros2-bag", "--storage", storage, "--out", str(bag))
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == f"error: {bag}: cannot write the outputs ({reason}; {ROOM})"
    assert _left(tmp_path) == ["c.yaml"]  # no bag, no staging folder, no lock


def test_a_yaml_export_on_a_full_disk_keeps_the_previous_file(tmp_path):
    out = tmp_path / "trajectory.yaml"
    out.write_text("the previous export\n")
    result = _export(tmp_path, "--format", "ros2-yaml", "--out", str(out))
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == (
        f"error: {out}: cannot write the outputs (File too large; {ROOM})"
    )
    assert out.read_text() == "the previous export\n"
    assert _left(tmp_path) == ["c.yaml", "trajectory.yaml"]


def test_an_optimize_set_on_a_full_disk_keeps_the_previous_set(tmp_path):
    out = tmp_path / "opt"
    out.mkdir()
    (out / "trajectory.csv").write_text("the previous run\n")
    args = ["optimize", "--robot", "scara4", "--population", "2", "--iterations", "1"]
    with _full_disk():
        result = runner.invoke(app, [*args, "--cycles", "40", "--no-plots", "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == (
        f"error: {out}: cannot write the outputs (File too large; {ROOM})"
    )
    assert _left(out) == ["trajectory.csv"]
    assert (out / "trajectory.csv").read_text() == "the previous run\n"


def test_a_simulated_log_on_a_full_disk_leaves_no_log_and_no_temporary_file(tmp_path):
    (tmp_path / "c.yaml").write_text(_coefficients())
    log = tmp_path / "logs" / "run.csv"
    args = ["simulate", "--coefficients", str(tmp_path / "c.yaml"), "--robot", "scara4"]
    with _full_disk():
        result = runner.invoke(app, [*args, "--periods", "3", "--out", str(log)])
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == f"error: {log}: cannot write the log (File too large; {ROOM})"
    assert _left(tmp_path) == ["c.yaml"]  # the folder it made is removed too
