"""Shared fixtures: shipped robots, the example-robot-data URDFs, the hypothesis profiles."""

from __future__ import annotations

import os

# One BLAS thread per test process, set before numpy loads OpenBLAS (it reads this only then):
# make test runs one process per core, and OpenBLAS's threads on top of them only spin-wait
# for each other (measured on 2 cores: test_criteria's cond tests 9x the CPU time with them).
# Subprocesses the tests start inherit it. Set it yourself to test with more threads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import copy
import functools
from pathlib import Path

import numpy as np
import pytest
import typer.testing
from hypothesis import settings

from excit_cli import yamlio
from excit_cli.domain.limits import JointLimits
from excit_cli.dynamics.robot import Robot, load_robot
from excit_cli.files.limits import load_limits
from excit_cli.files.resources import find_robot
from excit_cli.trajectory.fourier import FourierCoefficients

# Typer's CliRunner.invoke builds the Click command from the app on every call (about 15 ms:
# it inspects every command's signature), and make test invokes the app about 550 times; the
# app never changes during a session, so it is built once.
if hasattr(typer.testing, "_get_command"):
    typer.testing._get_command = functools.cache(typer.testing._get_command)

_parse_yaml = yamlio.parse_yaml
_parsed: dict[tuple[str, int, int, int], object] = {}


def _parse_yaml_once(text: str, where: object) -> object:
    """yamlio.parse_yaml, each document parsed once per test process: every command a test
    runs reads its YAML files again, mostly the same few (a module's coefficients.yaml, the
    shipped limits and drives), and PyYAML in Python takes about 6 ms a document (a tenth of
    make test's CPU time). What it returned is handed out again as a deep copy (no caller sees
    another's changes), under the same limits only; a refusal is never kept, so every error
    is computed anew, and so is a document of more than 64 KiB."""
    key = (text, yamlio.MAX_BYTES, yamlio.MAX_DEPTH, yamlio.MAX_NODES)
    if key not in _parsed:
        data = _parse_yaml(text, where)
        if len(text) > 65536:
            return data
        _parsed[key] = copy.deepcopy(data)
    return copy.deepcopy(_parsed[key])


yamlio.parse_yaml = _parse_yaml_once

ROOT = Path(__file__).resolve().parents[1]
ASSETS = Path(__file__).parent / "assets"

# Two example budgets for the property tests, chosen by EXCIT_HYPOTHESIS_PROFILE (the Makefile
# passes HYPOTHESIS_PROFILE on): "dev" keeps `make test` a quick loop, "ci" is what `.ci/run`
# asks for, 10,000 examples for the property tests that take the profile's count. Both are
# derandomized, so a failure reproduces from the same run.
settings.register_profile("dev", derandomize=True, deadline=None, print_blob=True, max_examples=200)
settings.register_profile("ci", settings.get_profile("dev"), max_examples=10_000)
settings.load_profile(os.environ.get("EXCIT_HYPOTHESIS_PROFILE", "dev"))
LONG_RUNS = os.environ.get("EXCIT_HYPOTHESIS_PROFILE") == "ci"


def examples(quick: int, ci: int | None = None) -> int:
    """An expensive property test's example count: ``quick`` in make test, ``ci`` (default
    10x ``quick``) in CI."""
    if LONG_RUNS:
        return 10 * quick if ci is None else ci
    return quick


def random_coefficients(
    seed: int, n: int = 3, harmonics: int = 4, period: float = 6.0
) -> FourierCoefficients:
    """Unconstrained random coefficients (normal), for tests of the trajectory model."""
    rng = np.random.default_rng(seed)
    return FourierCoefficients(
        rng.normal(size=(n, harmonics)),
        rng.normal(size=(n, harmonics)),
        rng.normal(size=n),
        rng.normal(size=n),
        rng.normal(size=n),
        period,
    )


def robot_and_limits(name: str) -> tuple[Robot, JointLimits]:
    entry = find_robot(name)
    assert entry.urdf is not None and entry.body_config is not None
    robot = load_robot(entry.urdf)
    return robot, load_limits(entry.body_config, robot)


@pytest.fixture(scope="session", autouse=True)
def _matplotlib_loaded() -> None:
    """A command run in a test process draws its figures there, whichever test comes first:
    without matplotlib loaded it would start a child Python that imports it
    (excit_cli.plots.process), and each worker's first drawing tests paid that child.
    tests/test_plot_process.py tests the child itself. (A fixture, not an import at the top:
    xdist's controller process runs no test and needs no matplotlib.)"""
    import matplotlib  # noqa: F401


@pytest.fixture(scope="session")
def co605() -> tuple[Robot, JointLimits]:
    return robot_and_limits("co605")


@pytest.fixture(scope="session")
def scara4() -> tuple[Robot, JointLimits]:
    return robot_and_limits("scara4")


@pytest.fixture(scope="session", params=["co605", "scara4", "ur5", "panda"])
def any_robot(request: pytest.FixtureRequest) -> tuple[Robot, JointLimits]:
    return robot_and_limits(request.param)
