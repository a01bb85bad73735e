"""Identification where it used to break: a noise-free UR10 log (LMI) and a held gripper (Z1)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from excit_cli.benchmarks.study import Z1_LIMITS
from excit_cli.cli.app import app
from excit_cli.commands.identify import IdentifyRequest, run_identify
from excit_cli.commands.reading import RunSetup
from excit_cli.domain.logs import JointLog
from excit_cli.errors import SettingsError
from excit_cli.files.resources import _package_share
from excit_cli.identification.least_squares import floored_variance, weighted_regression
from excit_cli.identification.preprocess import process_nonperiodic
from tests.conftest import ROOT

runner = CliRunner()
SHORT = (
    "--population",
    "2",
    "--iterations",
    "1",
    "--json",
    "--no-plots",
)  # the paper's single-step run
SHARE = _package_share("example-robot-data")
assert SHARE is not None, "the tests need example-robot-data (pip install -e '.[dev]')"
UR10 = SHARE / "robots" / "ur_description" / "urdf" / "ur10_robot.urdf"
Z1 = SHARE / "robots" / "z1_description" / "urdf" / "z1.urdf"


def _ok(args: list[str]) -> str:
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.stderr
    return result.stdout


def _optimize(tmp_path: Path, urdf: Path, limits: Path) -> dict:
    out = tmp_path / "opt"
    report = _ok(
        ["optimize", "--urdf", str(urdf), "--limits", str(limits), "--out", str(out), *SHORT]
    )
    return json.loads(report)


@pytest.fixture(scope="module")
def z1_plan(tmp_path_factory) -> tuple[Path, dict]:
    """Z1 with its gripper held, optimised once: (the folder holding opt/, optimize's report)."""
    folder = tmp_path_factory.mktemp("z1")
    (folder / "z1.yaml").write_text(Z1_LIMITS)
    return folder, _optimize(folder, Z1, folder / "z1.yaml")


def _simulate(
    tmp_path: Path, urdf: Path, rate: str, noise: list[str], plan: Path | None = None
) -> Path:
    log = tmp_path / "log.csv"
    coefficients = str((plan or tmp_path) / "opt" / "coefficients.yaml")
    _ok(
        [
            "simulate",
            "--coefficients",
            coefficients,
            "--urdf",
            str(urdf),
            "--out",
            str(log),
            "--rate",
            rate,
            "--periods",
            "3",
            *noise,
        ]
    )
    return log


def _identify(
    tmp_path: Path,
    urdf: Path,
    log: Path,
    estimator: str,
    plan: Path | None = None,
    extra: tuple[str, ...] = (),
) -> dict:
    coefficients = str((plan or tmp_path) / "opt" / "coefficients.yaml")
    out = str(tmp_path / "id")
    report = _ok(
        [
            "identify",
            str(log),
            "--urdf",
            str(urdf),
            "--coefficients",
            coefficients,
            "--estimator",
            estimator,
            "--out",
            out,
            "--json",
            "--no-plots",
            *extra,
        ]
    )
    return json.loads(report)


def test_weights_are_floored_relative_to_the_noisiest_joint_and_absolutely():
    """A 1e-9 variance ratio is raised to 1e-8; round-off variances to (1e-6 N m)^2."""
    np.testing.assert_allclose(floored_variance(np.array([0.88, 9e-10])), [0.88, 8.8e-9])
    np.testing.assert_allclose(floored_variance(np.array([1e-27, 1e-34])), [1e-12, 1e-12])


def test_a_single_run_filtered_upstream_is_weighted_by_its_ols_residual_per_joint():
    """Torques already low-passed leave the filter nothing: the weights are 1 / residual RMS."""
    t = np.arange(2000) * 5e-3
    q = np.column_stack([np.sin(t), np.cos(0.7 * t)])
    error = np.column_stack([0.02 * np.sin(0.3 * t), 0.2 * np.cos(0.2 * t)])  # in band
    tau = 2.0 * q + error
    data = process_nonperiodic(JointLog(Path("run.csv"), ("j1", "j2"), t, q, tau), cutoff=10.0)
    rows = np.array([0, 1])
    # one gain per joint, tau_j = k_j q_j, rows sample-major as identify stacks them
    design = (data.q[:, :, None] * np.eye(2)[None]).reshape(-1, 2)
    reg, x_ols = weighted_regression([data], rows, [design], [data.tau.ravel()], "wls", 2)
    rms = np.sqrt(np.mean((data.tau - data.q * x_ols) ** 2, axis=0))
    np.testing.assert_allclose(reg.weights[:2], 1.0 / rms, rtol=1e-9)


def test_lmi_identifies_a_noise_free_ur10_log_consistently(tmp_path):
    """The noise-free UR10 log that made Clarabel fail (weights ~1e14) now fits, recorded."""
    _optimize(tmp_path, UR10, ROOT / "configs" / "ur5_body.yaml")
    log = _simulate(tmp_path, UR10, "250", [])
    report = _identify(tmp_path, UR10, log, "lmi")
    assert report["physically_consistent"] is True
    assert report["eps_r"] < 1e-3
    solver = report["solver"]
    assert solver["name"] == "clarabel"
    assert solver["status"] in ("optimal", "optimal_inaccurate")
    assert solver["iterations"] > 0
    assert solver["attempts"][-1]["status"] == solver["status"]
    assert solver["retried"] == (len(solver["attempts"]) > 1)


def test_identify_chooses_optimizes_base_set_and_cond_with_a_held_gripper(tmp_path, z1_plan):
    """Z1 with its gripper held: the base names equal optimize's, cond within 0.5 % (without
    the offsets, optimize's model)."""
    plan, planned = z1_plan
    # 125 Hz is optimize's own sample period; the position noise used to shift the held value.
    log = _simulate(tmp_path, Z1, "125", ["--position-noise", "1e-4", "--seed", "1"], plan)
    report = _identify(tmp_path, Z1, log, "wls", plan, ("--no-offsets",))
    names = list(yaml.safe_load((tmp_path / "id" / "parameters.yaml").read_text())["base"])
    assert names == planned["base_parameters"]
    assert report["held_fixed"] == ["jointGripper"]
    assert abs(report["cond"] / planned["cond"] - 1.0) < 5e-3


def test_hold_gives_a_log_without_coefficients_the_held_joint_and_its_value(tmp_path, z1_plan):
    """--hold jointGripper=0 with --period: the same base set as optimize's, as with the file
    (without the offsets, optimize's model)."""
    plan, planned = z1_plan
    log = _simulate(tmp_path, Z1, "125", ["--position-noise", "1e-4", "--seed", "1"], plan)
    outcome = run_identify(
        IdentifyRequest(
            logs=(log,),
            setup=RunSetup(urdf=Z1, period=6.0, hold="jointGripper=0", plots=False),
            estimator="ols",
            out=tmp_path / "id",
            offsets=False,
        )
    )
    assert outcome.body is not None
    assert list(outcome.body.base.names) == planned["base_parameters"]


def test_hold_is_refused_beside_a_coefficients_file(tmp_path, z1_plan):
    """The coefficients file already says which joints are held; --hold beside it is refused."""
    plan, _ = z1_plan
    log = _simulate(tmp_path, Z1, "125", [], plan)
    request = IdentifyRequest(
        logs=(log,),
        setup=RunSetup(
            urdf=Z1, coefficients=plan / "opt" / "coefficients.yaml", hold="jointGripper=0"
        ),
    )
    with pytest.raises(SettingsError) as error:
        run_identify(request)
    assert str(error.value) == (
        "--hold: the coefficients file holds jointGripper; --hold is for the joints of a log "
        "without one (--period or --non-periodic)"
    )


def test_identify_takes_hold_on_the_command_line_and_refuses_it_beside_coefficients(
    tmp_path, z1_plan
):
    """`excit identify --hold` reaches the request: beside a coefficients file, one line, exit 2."""
    plan, _ = z1_plan
    log = _simulate(tmp_path, Z1, "125", [], plan)
    coefficients = str(plan / "opt" / "coefficients.yaml")
    args = ["identify", str(log), "--urdf", str(Z1), "--coefficients", coefficients]
    result = CliRunner().invoke(app, [*args, "--hold", "jointGripper=0", "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: --hold: the coefficients file holds jointGripper; --hold is for the joints of a "
        "log without one (--period or --non-periodic)"
    )
