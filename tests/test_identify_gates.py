"""Issue 14 items 3-7: the prior, the smoothed Coulomb sign, gates, honest std, the plots."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.simulate import SimulationSettings, simulate_log
from excit_cli.dynamics.drives import load_drives
from excit_cli.dynamics.regressor import DriveModel, coulomb_sign, standard_parameters
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.files.parameters import meaningful_rel_std, prior_set
from excit_cli.formats.log_reader import read_log
from excit_cli.identification.estimators import PRIOR_WEIGHT, identify_body, relative_error
from excit_cli.identification.friction import position_noise_std, velocity_noise
from excit_cli.identification.gates import FitQuality, quality_warnings
from excit_cli.identification.lmi import prior_scale
from excit_cli.identification.preprocess import process_periodic
from excit_cli.inputs import resolve_inputs
from tests.conftest import ROOT

runner = CliRunner()
DRIVES = ROOT / "robots" / "co605.drives.yaml"
NOISE = SimulationSettings(rate=125.0, periods=3, position_noise=1e-4, torque_noise=0.01)


@pytest.fixture(scope="module")
def co605_logs(tmp_path_factory) -> Path:
    """co605: one trajectory (seed 0), logs of seeds 1 and 2 at 125 Hz, 1 % torque noise."""
    folder = tmp_path_factory.mktemp("co605")
    robot, limits = resolve_inputs("co605", None, None)
    problem = build_problem(robot, limits, ExcitationSettings())
    coeffs = solve(problem, TLBOSettings(2, 1), seed=0).coefficients
    (folder / "c.yaml").write_text(coefficients_yaml(coeffs, limits))
    drives = load_drives(DRIVES, robot.joint_names)
    for seed in (1, 2):
        settings = dataclasses.replace(NOISE, seed=seed)
        sim = simulate_log(robot, coeffs, drives, settings, folder / f"s{seed}.csv")
        used = slice(sim.t.size // NOISE.periods, None)  # after the settling period
        noise = np.linalg.norm((sim.tau - sim.tau_true)[used], axis=0)
        np.save(folder / f"floor{seed}.npy", noise / np.linalg.norm(sim.tau[used], axis=0))
    return folder


def _processed(folder: Path, log: str):
    from excit_cli.files.outputs import read_coefficients

    robot, _ = resolve_inputs("co605", None, None)
    coeffs = read_coefficients(folder / "c.yaml", robot.joint_names)
    read = read_log(folder / log, robot.joint_names, prismatic=[False] * 6)
    return robot, read, process_periodic(read, coeffs.period, coeffs.harmonics), coeffs


def _base_error(robot, body) -> float:
    truth = standard_parameters(
        robot, body.drives, load_drives(DRIVES, robot.joint_names).as_standard()
    )
    expected = body.base.regroup @ truth
    return float(np.linalg.norm(body.fit.values - expected) / np.linalg.norm(expected))


def test_prior_scale_follows_the_weakest_seen_direction_not_units_or_samples():
    """w s_min^2 of the seen directions: doubling the rows doubles it, a null column is skipped."""
    a = np.array([[10.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    assert prior_scale(a, 0.5) == pytest.approx(0.5 * 4.0, rel=1e-12)
    assert prior_scale(np.vstack([a, a]), 0.5) == pytest.approx(2 * prior_scale(a, 0.5))
    assert prior_scale(1e3 * a, 0.5) == pytest.approx(1e6 * prior_scale(a, 0.5))
    assert prior_scale(a, 0.0) == 0.0


def test_lmi_base_parameter_error_is_within_1_2x_that_of_wls_on_co605(co605_logs):
    """co605, 1 % noise, seed 1: the prior (weight 1e-3) costs lmi at most 20 % of wls's error."""
    robot, _, data, _ = _processed(co605_logs, "s1.csv")
    prior = load_drives(DRIVES, robot.joint_names)
    lmi = _base_error(robot, identify_body(robot, [data], "lmi", prior))
    wls = _base_error(robot, identify_body(robot, [data], "wls", prior))
    assert lmi <= 1.2 * wls, (lmi, wls)
    assert PRIOR_WEIGHT == 1e-3


def test_coulomb_sign_without_a_width_keeps_the_dead_zone_and_with_one_is_erf():
    """No width: optimize's exact sign; width w: 0 at rest, erf(1/sqrt 2) at w, ~1 past 3 w."""
    v = np.array([[-1.0, 0.0], [5e-10, 2.0]])
    np.testing.assert_array_equal(coulomb_sign(v), [[-1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_array_equal(coulomb_sign(v, ()), coulomb_sign(v))
    w = (1e-3, 1e-3)
    got = coulomb_sign(np.array([[0.0, 1e-3], [-3e-3, 1.0]]), w)
    np.testing.assert_allclose(got, [[0.0, 0.6826894921], [-0.9973002039, 1.0]], atol=1e-9)


def test_position_noise_is_estimated_from_third_differences():
    """White noise 1e-4 rad on a smooth 1 kHz trajectory: the estimate is within 3 %."""
    rng = np.random.default_rng(7)
    t = np.arange(20_000) / 1000.0
    q = np.sin(t)[:, None] + 1e-4 * rng.standard_normal((t.size, 1))
    assert position_noise_std(q)[0] == pytest.approx(1e-4, rel=0.03)


def test_velocity_noise_predicts_the_processed_velocity_error():
    """sigma_v of the formula vs the processed qd's error, pooled over 20 seeds x 6 joints: 8 %."""
    from excit_cli.domain.logs import JointLog

    period, harmonics, rate, periods = 2.0, 4, 250.0, 5
    t = np.arange(int(period * rate) * periods) / rate
    truth = np.sin(2 * np.pi * t / period)[:, None] * np.ones(6)
    predicted, errors = [], []
    for seed in range(20):
        rng = np.random.default_rng(seed)
        q = truth + 1e-4 * rng.standard_normal(truth.shape)
        log = JointLog(Path("x.csv"), tuple(f"j{k}" for k in range(6)), t, q, np.ones_like(q))
        data = process_periodic(log, period, harmonics)
        predicted.append(velocity_noise(log, data, period, harmonics, 10.0))
        exact = (2 * np.pi / period) * np.cos(2 * np.pi * data.t / period)
        errors.append(data.qd - exact[:, None])
    rms = float(np.sqrt(np.mean(np.concatenate(errors) ** 2)))
    assert float(np.sqrt(np.mean(np.square(predicted)))) == pytest.approx(rms, rel=0.08)


REST_A, REST_B = np.array([1.0, -0.5, 0.0, 0.0]), np.array([0.4, -0.1, 0.0, 0.0])
# sum_k k a_k = 0 and sum_k k^2 b_k = 0: qd(0) = qdd(0) = 0 (an excit trajectory's start)


def _rest_velocity(t: np.ndarray, shift: float, period: float) -> np.ndarray:
    """(len(t), 3) exact qd of _rest_log's resting joints."""
    w, k = 2 * np.pi / period, np.arange(1, 5)
    x = np.outer(w * (t + shift), k)
    qd = [
        w * ((1 + 0.2 * j) * (np.cos(x) * k) @ REST_A - (1 - 0.1 * j) * (np.sin(x) * k) @ REST_B)
        for j in range(3)
    ]
    return np.array(qd).T


def _rest_log(seed: int, shift: float, rests: bool = True):
    """5 periods (T 2 s, L 4, 250 Hz, 1e-4 rad noise) of 3 joints, at rest at t = -shift or not."""
    from excit_cli.domain.logs import JointLog

    period, rate = 2.0, 250.0
    t = np.arange(int(period * rate) * 5) / rate
    w, k = 2 * np.pi / period, np.arange(1, 5)
    x = np.outer(w * (t + shift), k)
    if rests:
        truth = np.array(
            [
                (1 + 0.2 * j) * np.sin(x) @ REST_A + (1 - 0.1 * j) * np.cos(x) @ REST_B
                for j in range(3)
            ]
        ).T
    else:
        truth = np.array([np.sin(w * t + 1.1 * j) for j in range(3)]).T
    rng = np.random.default_rng(seed)
    q = truth + 1e-4 * rng.standard_normal(truth.shape)
    log = JointLog(Path("x.csv"), ("j1", "j2", "j3"), t, q, np.ones_like(q))
    return log, process_periodic(log, period, 4), period


def test_rest_conditioning_removes_the_velocity_error_at_a_rest_between_samples():
    """Rest 0.37 dt before a sample: the nearest two samples' qd error is below 2 % of sigma_v."""
    from excit_cli.identification.friction import rest_conditioned

    shift = 0.37 / 250.0
    log, data, period = _rest_log(3, shift)
    sigma_v = velocity_noise(log, data, period, 4, 10.0)
    rested = rest_conditioned(data, np.ones(3, dtype=bool), sigma_v, 4)
    assert rested is not None
    truth = _rest_velocity(data.t, shift, period)
    near = np.argsort(np.abs((data.t + shift + period / 2) % period - period / 2))[:2]
    before = np.abs(data.qd[near] - truth[near]) / sigma_v
    after = np.abs(rested.qd[near] - truth[near]) / sigma_v
    assert np.all(after < 0.02), (before, after)


def test_rest_conditioning_refuses_a_log_that_never_rests():
    """Three sines of different phases never have qd = qdd = 0 together: no conditioning."""
    from excit_cli.identification.friction import rest_conditioned

    log, data, period = _rest_log(3, 0.0, rests=False)
    sigma_v = velocity_noise(log, data, period, 4, 10.0)
    assert rest_conditioned(data, np.ones(3, dtype=bool), sigma_v, 4) is None


def test_smoothed_coulomb_sign_lowers_the_worst_joint_eps_r_on_the_identification_log(
    co605_logs,
):
    """The same wls fit with the plain sign and with the smoothed one: the worst joint gains."""
    robot, log, data, coeffs = _processed(co605_logs, "s1.csv")
    width = tuple(velocity_noise(log, data, coeffs.period, coeffs.harmonics, 10.0))
    worst = []
    for drives in (DriveModel(), DriveModel(coulomb_width=width)):
        body = identify_body(robot, [data], "wls", drives=drives)
        worst.append(relative_error(data.raw_tau, body.predict(robot, data)[data.raw_index])[1])
    assert worst[1].max() < worst[0].max(), worst


def test_every_joint_fits_within_1_3x_its_noise_floor_on_co605s_identification_log(co605_logs):
    """Rest-conditioned velocities and the Coulomb sign: per-joint eps_r <= 1.3x the floor."""
    from excit_cli.identification.friction import coulomb_smoothing

    robot, log, data, coeffs = _processed(co605_logs, "s1.csv")
    data, width = coulomb_smoothing(log, data, coeffs.period, coeffs.harmonics, 10.0, None)
    assert np.all(width == 0.0)  # the rest was found
    drives = DriveModel(coulomb_width=tuple(width))
    prior = load_drives(DRIVES, robot.joint_names)
    body = identify_body(robot, [data], "lmi", prior, drives)
    eps = relative_error(data.raw_tau, body.predict(robot, data)[data.raw_index])[1]
    floor = np.load(co605_logs / "floor1.npy")
    assert np.all(eps <= 1.3 * floor), eps / floor


def test_quality_warnings_name_high_eps_r_an_outlier_joint_and_a_high_cond():
    """eps_r 12 %, one joint 6x the others' median, cond 2e3: three exact warnings."""
    quality = FitQuality(
        eps_r=0.12, eps_r_per_joint={"j1": 0.01, "j2": 0.012, "j3": 0.07}, cond=2000.0
    )
    assert quality_warnings(quality) == [
        "eps_r of the identification data is 12.0 %, above 10 %: the model does not explain "
        "the torques (units, torque scale, drives, period?)",
        "j3: eps_r of the identification data is 7.00 %, more than 5x the other joints' "
        "median (1.10 %)",
        "cond of the data's H_b is 2e+03, above 1e+03: some parameters are barely excited "
        "(their std says which); optimise the trajectory for them",
    ]


def test_relative_std_of_a_value_within_3_std_of_zero_is_not_shown():
    """UR10's fc1 case (value ~1e-17, std 1e-3): no 6e15 %, None; a clear value keeps its %."""
    assert meaningful_rel_std(np.array([1e-17, 2.0]), np.array([1e-3, 0.02])) == [None, 1.0]


def test_prior_set_marks_the_standard_parameters_the_base_set_only_combines():
    """base = [x0 + x1, x2]: x0 and x1 come from the prior, x2 from the data."""
    assert prior_set(np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])).tolist() == [True, True, False]


def _identify(folder: Path, *extra: str) -> tuple[int, str, str]:
    args = ["identify", str(folder / "s1.csv"), "--robot", "co605"]
    args += ["--coefficients", str(folder / "c.yaml"), "--out", str(folder / "cli"), *extra]
    result = runner.invoke(app, args)
    return result.exit_code, result.stdout, result.stderr


def test_identify_shows_std_marks_prior_values_and_draws_its_plots(co605_logs):
    """Terminal: std column, '-' for zero-within-3-std; parameters.yaml: std, set_by_prior."""
    code, out, _ = _identify(co605_logs, "--validate", str(co605_logs / "s2.csv"))
    assert code == 0
    assert "│ std │" in out.replace("  ", "").replace("┃", "│") or " std " in out
    assert "joint1: mass, com, inertia, armature" in out
    assert "a force/torque sensor under the base" in out
    doc = yaml.safe_load((co605_logs / "cli" / "parameters.yaml").read_text())
    for entry in doc["base"].values():
        shown = abs(entry["value"]) > 3 * entry["std"]
        assert (entry["rel_std_percent"] is not None) == shown
    assert doc["links"]["joint1"]["set_by_prior"] == ["mass", "com", "inertia", "armature"]
    assert "joint torques alone cannot separate them" in doc["set_by_prior"]
    for name in ("torques.png", "torques_validation.png", "parameters.png"):
        assert (co605_logs / "cli" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_wrong_units_warn_naming_units_and_fail_the_eps_r_gate_with_exit_3(co605_logs):
    """A rad log read with --units deg: exit 0 with a --units warning; --max-eps-r 0.1: exit 3."""
    code, _, err = _identify(
        co605_logs, "--units", "deg", "--estimator", "wls", "--json", "--no-plots"
    )
    assert code == 0
    report = json.loads((co605_logs / "cli" / "report.json").read_text())
    hint = report["warnings"][0]
    assert hint.startswith("--units deg looks wrong: read in rad, the same log fits with eps_r ")
    assert hint.endswith("; try --units rad")
    assert f"warning: {hint}" in " ".join(err.split())
    code, _, err = _identify(
        co605_logs, "--units", "deg", "--estimator", "wls", "--max-eps-r", "0.1", "--no-plots"
    )
    assert code == 3
    assert "is above --max-eps-r 0.1 (files written to" in " ".join(err.split())
    assert (co605_logs / "cli" / "report.json").is_file()


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--prior-weight", "-1", "--prior-weight must be between 0 and 1000, got -1"),
        ("--max-eps-r", "0", "--max-eps-r must be a positive fraction (e.g. 0.05), got 0"),
    ],
)
def test_bad_gate_options_exit_2_with_one_line(co605_logs, option, value, message):
    """A negative prior weight or a zero eps_r gate is bad input: exit 2, the message, no folder."""
    code, _, err = _identify(co605_logs, option, value)
    assert code == 2
    assert message in " ".join(err.split())
