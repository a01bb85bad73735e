"""excit calibrate on field logs built from simulation: gains 10 % off, recovered from 2.8 kg.

The logs (tests/field_logs.py) are 100 Hz with 2 ms jitter, positions quantised to 1e-4 rad,
torques logged as tau / k with the true gains k, nominal gains given to excit 10 % off,
Coulomb friction + 20 % under load, and loaded and unloaded onsets 3.7 s apart in clocks of
their own. Gains of joints 1 and 2 (held by the Table XIII trajectory) cannot be determined.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import typer
import yaml
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.calibrate import CalibrateRequest, run_calibrate
from excit_cli.commands.identify import IdentifyRequest, run_identify
from excit_cli.commands.reading import ReadingOptions, RunSetup
from excit_cli.commands.simulate import Payload
from excit_cli.files.calibration import read_torque_scale
from excit_cli.plots.process import draw_here
from tests.conftest import ROOT
from tests.field_logs import GAINS, NOMINAL, FieldRun, field_log

runner = CliRunner()
KNOWN = Payload(2.8, np.array([0.05, 0.04, 0.08]), np.diag([0.012, 0.010, 0.006]))
SECOND = Payload(2.6, np.array([0.03, -0.02, 0.06]), np.diag([0.011, 0.009, 0.007]))
NOMINAL_TEXT = ",".join(f"{k:.6g}" for k in NOMINAL)
# The runs' torques have no offset drift: identify's offset-difference columns are left out (they
# cost com precision over Table XIII's small motion; tests/test_offsets.py measures them).
READING = {"model": "payload", "offsets": False}
CO605 = RunSetup(robot="co605")
CO605_NO_PLOTS = RunSetup(robot="co605", plots=False)
SINGLE_RUN = {"non_periodic": True, "cutoff": 4.0}  # reading options of every run here


@cache
def _logs(folder: str) -> dict[str, Path]:
    """The field logs of the measurement (seeds 1-4; 'other' is another trajectory)."""
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    runs = {
        "cal_loaded": FieldRun(delay=1.0, clock=100.0, payload=KNOWN, seed=1),
        "cal_unloaded": FieldRun(delay=4.7, clock=7.0, seed=2),
        "loaded": FieldRun(delay=2.0, clock=50.0, payload=SECOND, seed=3),
        "unloaded": FieldRun(delay=5.7, clock=3.0, seed=4),
        "unloaded_shifted": FieldRun(delay=6.7, clock=3.0, seed=4),
        "other": FieldRun(delay=5.7, clock=3.0, seed=4, trajectory_seed=1),
    }
    return {name: field_log(d / f"{name}.csv", run) for name, run in runs.items()}


def calibrate_request(loaded: Path, unloaded: Path, out: Path) -> CalibrateRequest:
    """calibrate on 2.8 kg from the nominal gains, decimation 1 (the 100 Hz rate kept)."""
    reading = ReadingOptions(torque_scale=NOMINAL_TEXT, decimation=1, **SINGLE_RUN)
    return CalibrateRequest(loaded, unloaded, 2.8, reading=reading, setup=CO605, out=out)


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[str, Path]:
    return _logs(str(tmp_path_factory.mktemp("field")))


@pytest.fixture(scope="module")
def drawn():
    """The plot jobs the calibrated fixture's run handed over (drawn here, as they come)."""
    return []


@pytest.fixture(scope="module")
def calibrated(logs, tmp_path_factory, drawn):
    """calibrate on 2.8 kg (library, decimation 1: the 100 Hz rate kept)."""
    out = tmp_path_factory.mktemp("cal") / "cal"
    request = calibrate_request(logs["cal_loaded"], logs["cal_unloaded"], out)

    def recording(jobs):
        drawn.extend(jobs)
        return draw_here(jobs)

    return run_calibrate(request, plotter=recording)


@pytest.fixture(scope="module")
def reach(logs, tmp_path_factory):
    """excit calibrate with --max-com-distance 0.05 and --no-plots: (the result, its folder)."""
    out = tmp_path_factory.mktemp("reach") / "cal"
    result = runner.invoke(
        app,
        [
            "calibrate",
            str(logs["cal_loaded"]),
            "--unloaded-log",
            str(logs["cal_unloaded"]),
            "--payload-mass",
            "2.8",
            "--torque-scale",
            NOMINAL_TEXT,
            "--max-com-distance",
            "0.05",
            "--no-plots",
            "--out",
            str(out),
            *("--robot", "co605", "--non-periodic", "--cutoff", "4"),
        ],
    )
    return result, out


@pytest.fixture(scope="module")
def second(calibrated, logs, tmp_path_factory) -> dict:
    """identify 2.6 kg against another unloaded run with calibration.yaml (its report)."""
    out = tmp_path_factory.mktemp("id") / "id"
    return _identify(logs, "unloaded", str(calibrated.files[0]), out)


def _identify(logs, unloaded: str, scale: str, out: Path) -> dict:
    request = IdentifyRequest(
        (logs["loaded"],),
        CO605_NO_PLOTS,
        unloaded_logs=(logs[unloaded],),
        out=out,
        **READING,
        reading=ReadingOptions(torque_scale=scale, decimation=1, **SINGLE_RUN),
    )
    return run_identify(request).document()


def test_calibration_recovers_the_moving_joints_gains_within_two_percent(calibrated):
    """Nominal 10 % off: joints 3-6 within 2 % of the truth, joints 1-2 keep the nominal."""
    gains = np.array(calibrated.gains)
    np.testing.assert_allclose(gains[2:], GAINS[2:], rtol=0.02)
    np.testing.assert_allclose(gains[:2], NOMINAL[:2], rtol=1e-5)  # the nominal, as given
    assert calibrated.document()["kept_nominal"] == ["joint1", "joint2"]
    assert calibrated.document()["warnings"] == [
        "the data do not determine the gain of joint1, joint2 (std above 5 %, or the joint does "
        "not move or carry the payload): kept the nominal value"
    ]


def test_the_good_calibration_s_payload_is_consistent_and_within_reach(calibrated):
    """2.8 kg with its com 106 mm out: consistent, com within the 188 mm reach, no warning."""
    payload = calibrated.document()["payload"]
    assert payload["physically_consistent"]
    assert payload["com_distance"] == pytest.approx(np.linalg.norm(KNOWN.com), abs=0.01)
    assert payload["com_reach"] == pytest.approx((3 * 2.8 / (4 * np.pi * 100.0)) ** (1 / 3))
    assert payload["com_distance"] < payload["com_reach"]


def test_the_report_gives_each_fitted_joint_s_eps_r_and_rms_residual(calibrated):
    """Per joint: eps_r and RMS [N m] of the difference fit, null for the held joints 1-2."""
    report = calibrated.document()
    eps, rms = report["eps_r_per_joint"], report["rms_error_per_joint"]
    assert eps["joint1"] is None and rms["joint2"] is None
    assert all(0 < eps[f"joint{k}"] < 0.1 and 0 < rms[f"joint{k}"] < 1.0 for k in range(3, 7))
    diff = calibrated.calibration.difference
    moving = [2, 3, 4, 5]
    residual = diff.measured[:, moving] - diff.fitted[:, moving]
    assert np.linalg.norm(residual) / np.linalg.norm(diff.measured[:, moving]) == pytest.approx(
        report["eps_r"], rel=1e-9
    )


def test_the_torques_plot_shows_the_eps_r_per_joint_the_report_gives(calibrated, drawn):
    """torques.png's job: the per-joint eps_r of the report, the fit's difference labels."""
    (job,) = drawn
    assert job.args[-1].name == "torques.png"
    shown = [float(e) if np.isfinite(e) else None for e in job.args[6]]
    assert shown == list(calibrated.document()["eps_r_per_joint"].values())
    assert job.args[7] == ("loaded - unloaded", "fitted difference")
    assert (calibrated.files[0].parent / "torques.png").is_file()


def test_a_com_beyond_max_com_distance_is_warned_about(reach):
    """--max-com-distance 0.05 with the com 99 mm out: the reach warning, in mm."""
    result, out = reach
    report = json.loads((out / "report.json").read_text())
    assert report["payload"]["com_reach"] == 0.05
    assert (
        "the fitted payload's com is 99 mm from the origin of joint6, beyond the 50 mm a "
        "payload of 2.8 kg plausibly reaches (docs/design.md; --max-com-distance sets it): check "
        "--payload-frame, or give --payload-com"
    ) in report["warnings"]
    assert "warning: the fitted payload's com is 99 mm" in result.stderr


def test_a_payload_frame_before_the_payload_gives_both_payload_warnings(logs, tmp_path):
    """--payload-frame joint5 (the payload sits on link 6): com 279 mm out, negative moments;
    joint 6, beyond joint5's body, carries none of it and keeps its nominal gain."""
    request = dataclasses.replace(
        calibrate_request(logs["cal_loaded"], logs["cal_unloaded"], tmp_path / "cal"),
        setup=RunSetup(robot="co605", payload_frame="joint5", plots=False),
    )
    report = run_calibrate(request).document()
    assert report["payload"]["physically_consistent"] is False
    assert report["warnings"] == [
        "the fitted payload is not physically consistent: a principal moment of inertia about "
        "its com is negative (-0.103, -0.0272, 0.0774 kg m^2); the gains fitted with it are "
        "suspect (check the payload mass, --payload-frame, that the loaded and unloaded logs are "
        "not swapped, or give --payload-com)",
        "the fitted payload's com is 279 mm from the origin of joint5, beyond the 188 mm a "
        "payload of 2.8 kg plausibly reaches (docs/design.md; --max-com-distance sets it): check "
        "--payload-frame, or give --payload-com",
        "the data do not determine the gain of joint1, joint2, joint6 (std above 5 %, or the "
        "joint does not move or carry the payload): kept the nominal value",
    ]


def test_no_plots_writes_no_torques_png(reach):
    """calibrate --no-plots: calibration.yaml and report.json only."""
    _, out = reach
    assert sorted(p.name for p in out.iterdir()) == ["calibration.yaml", "report.json"]


def test_calibrate_and_the_paired_identify_count_every_log_s_rows_and_leave_none_out(
    calibrated, second
):
    """Loaded and unloaded runs: the same rows one for one, every one fitted and scored."""
    for report in (calibrated.document(), second):
        counts = report["preprocessing"]
        (loaded,), (unloaded,) = counts["rows"], counts["unloaded_rows"]
        assert loaded["rows"] == unloaded["rows"] == loaded["samples"] > 1000
        assert loaded["rows_left_out"] == unloaded["rows_left_out"] == 0


def test_calibration_yaml_is_read_back_by_torque_scale(calibrated):
    """calibration.yaml: schema, robot, gains keyed by joint, their std, eps_r and the lag."""
    doc = yaml.safe_load((calibrated.files[0]).read_text())
    assert doc["schema"] == "excit.calibration/2"
    urdf = ROOT / "robots" / "co605.urdf"
    assert doc["robot"] == {
        "name": "co605",
        "urdf_sha256": hashlib.sha256(urdf.read_bytes()).hexdigest(),
        "joints": [f"joint{k}" for k in range(1, 7)],
    }
    assert list(doc["torque_scale"].values()) == list(calibrated.gains)
    assert doc["torque_scale_std"]["joint1"] is None
    assert 0 < doc["torque_scale_std"]["joint3"] < 0.01 * doc["torque_scale"]["joint3"]
    assert doc["eps_r"] < 0.05
    assert doc["alignment"]["lag_s"] == pytest.approx(11.7 - 101.0, abs=1e-3)


def test_calibrated_gains_give_the_second_payload_within_one_percent(second):
    """2.6 kg with another unloaded run and calibration.yaml: mass within 1 %, com 5 mm."""
    report = second
    payload = report["payload"]
    assert payload["mass"] == pytest.approx(2.6, rel=0.01)
    assert np.linalg.norm(np.array(payload["com"]) - SECOND.com) < 5e-3
    assert report["warnings"] == []
    assert report["eps_r"] == payload["eps_r"] < 0.05
    assert payload["mass_std"] >= payload["mass_std_textbook"] > 0


def test_nominal_gains_without_calibration_bias_the_mass_and_are_warned_about(logs, tmp_path):
    """Nominal gains as a plain list: the mass is > 5 % off and a warning says why."""
    report = _identify(logs, "unloaded", NOMINAL_TEXT, tmp_path / "id")
    assert abs(report["payload"]["mass"] / 2.6 - 1) > 0.05
    assert report["warnings"][0].startswith(
        "the drive gains are a plain --torque-scale list, not calibrated on these logs"
    )


def test_a_further_one_second_shift_gives_the_same_mass_within_a_fifth_percent(
    calibrated, second, logs, tmp_path
):
    """The unloaded run starting 1.0 s later still: the same mass within 0.2 %."""
    shifted = _identify(logs, "unloaded_shifted", str(calibrated.files[0]), tmp_path / "b")
    assert shifted["payload"]["mass"] == pytest.approx(second["payload"]["mass"], rel=2e-3)
    assert shifted["alignment"]["lag_s"] == pytest.approx((3.0 + 6.7) - (50.0 + 2.0), abs=1e-3)


def test_the_cli_refuses_an_unloaded_run_of_another_trajectory_with_exit_2(logs, tmp_path):
    """excit identify with another trajectory's unloaded run: exit 2, the mismatch figure."""
    result = runner.invoke(
        app,
        [
            "identify",
            str(logs["loaded"]),
            "--robot",
            "co605",
            "--model",
            "payload",
            "--non-periodic",
            "--cutoff",
            "4",
            "--unloaded-log",
            str(logs["other"]),
            "--out",
            str(tmp_path / "id"),
        ],
    )
    assert result.exit_code == 2
    assert result.stderr.startswith(f"error: {logs['other']}: not the same motion as the loaded")
    assert "positions differ by" in result.stderr
    assert not (tmp_path / "id").exists()


def test_identify_and_calibrate_take_every_reading_option_with_its_default():
    """One ReadingOptions, one declaration: each field is an option of both commands."""
    commands = typer.main.get_command(app).commands  # type: ignore[attr-defined]
    for command in ("identify", "calibrate"):
        params = {p.name: p for p in commands[command].params}
        for option in dataclasses.fields(ReadingOptions):
            assert params[option.name].default == option.default, (command, option.name)


def test_identify_and_calibrate_take_every_run_setup_option_with_its_default():
    """One RunSetup, one declaration: each field is an option of both commands."""
    commands = typer.main.get_command(app).commands  # type: ignore[attr-defined]
    for command in ("identify", "calibrate"):
        params = {p.name: p for p in commands[command].params}
        for option in dataclasses.fields(RunSetup):
            assert params[option.name].default == option.default, (command, option.name)


def _calibrate_cli(logs, out: Path, *extra: str, loaded: Path | None = None):
    return runner.invoke(
        app,
        [
            "calibrate",
            str(loaded or logs["cal_loaded"]),
            *("--unloaded-log", str(logs["cal_unloaded"]), "--payload-mass", "2.8"),
            *("--torque-scale", NOMINAL_TEXT, "--robot", "co605", "--non-periodic"),
            *("--cutoff", "4", "--no-plots", "--out", str(out), *extra),
        ],
    )


def test_calibrate_decimate_1_gives_the_librarys_decimation_1_gains_to_the_bit(
    logs, calibrated, reach, tmp_path
):
    """--decimate 1: calibration.yaml is the library's (decimation=1) byte for byte; the
    default (the reach run: rate / (10 x cutoff), every 2nd sample) gives other gains."""
    result = _calibrate_cli(logs, tmp_path / "cal", "--decimate", "1")
    assert result.exit_code == 0, result.output
    written = (tmp_path / "cal" / "calibration.yaml").read_bytes()
    assert written == calibrated.files[0].read_bytes()
    default = yaml.safe_load((reach[1] / "calibration.yaml").read_text())
    assert default["torque_scale"] != yaml.safe_load(written)["torque_scale"]


def _empty_bag(path: Path) -> Path:
    """A rosbag2 folder with a JointState topic /arm/joint_states and no message."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    with Writer(path, version=8) as writer:
        store = get_typestore(Stores.ROS2_HUMBLE)
        writer.add_connection("/arm/joint_states", "sensor_msgs/msg/JointState", typestore=store)
    return path


@pytest.mark.parametrize(
    ("option", "value", "said"),
    [
        ("--velocities", "logged", "--velocities logged: the log has no qd_<joint> column"),
        ("--topic", "/elsewhere", "no topic /elsewhere in the bag; its topics: /arm/joint_states"),
    ],
)
def test_calibrate_reads_the_logs_with_topic_and_velocities(logs, tmp_path, option, value, said):
    """The options reach the reading: logged velocities asked of a log without them, a bag
    read on the topic named (both refused, exit 2, nothing written)."""
    bag = _empty_bag(tmp_path / "bag") if option == "--topic" else None
    result = _calibrate_cli(logs, tmp_path / "cal", option, value, loaded=bag)
    assert result.exit_code == 2, result.output
    assert said in result.stderr
    assert not (tmp_path / "cal").exists()


def test_the_cli_calibrates_and_identify_reads_the_file(logs, tmp_path):
    """excit calibrate then identify --torque-scale calibration.yaml: exit 0, mass within 1 %."""
    cal = tmp_path / "cal"
    common = ["--robot", "co605", "--non-periodic", "--cutoff", "4", "--no-plots"]
    result = runner.invoke(
        app,
        [
            "calibrate",
            str(logs["cal_loaded"]),
            "--unloaded-log",
            str(logs["cal_unloaded"]),
            "--payload-mass",
            "2.8",
            "--torque-scale",
            NOMINAL_TEXT,
            "--out",
            str(cal),
            *common,
        ],
    )
    assert result.exit_code == 0, result.stderr
    assert "warning: the data do not determine the gain of joint1, joint2" in result.stderr
    result = runner.invoke(
        app,
        [
            "identify",
            str(logs["loaded"]),
            "--model",
            "payload",
            "--json",
            "--unloaded-log",
            str(logs["unloaded"]),
            "--out",
            str(tmp_path / "id"),
            "--torque-scale",
            str(cal / "calibration.yaml"),
            "--no-offsets",  # no drift between these runs (READING)
            *common,
        ],
    )
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout)["payload"]["mass"] == pytest.approx(2.6, rel=0.01)


def test_torque_scale_refuses_a_yaml_that_is_not_a_calibration(tmp_path, logs):
    """A YAML without the schema: exit 2, one line naming the schema to give."""
    bad = tmp_path / "gains.yaml"
    bad.write_text("torque_scale: {joint1: 1}\n")
    result = runner.invoke(
        app,
        [
            "identify",
            str(logs["loaded"]),
            "--robot",
            "co605",
            "--non-periodic",
            "--cutoff",
            "4",
            "--torque-scale",
            str(bad),
            "--out",
            str(tmp_path / "id"),
        ],
    )
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        f"error: {bad}: not a calibration file (expected schema: excit.calibration/2, written "
        "by excit calibrate); --torque-scale takes such a file or a list k1,k2,..."
    )


def test_the_unloaded_logs_own_window_cuts_it_in_its_clock(calibrated, second, logs, tmp_path):
    """unloaded_start/end in the unloaded clock (8 s .. 32 s): the window is theirs, shifted."""
    request = IdentifyRequest(
        (logs["loaded"],),
        CO605_NO_PLOTS,
        unloaded_logs=(logs["unloaded"],),
        out=tmp_path / "id",
        **READING,
        reading=ReadingOptions(
            torque_scale=str(calibrated.files[0]),
            decimation=1,
            unloaded_start=8.0,
            unloaded_end=32.0,
            **SINGLE_RUN,
        ),
    )
    report = run_identify(request).document()
    lag = report["alignment"]["lag_s"]
    assert report["alignment"]["window_s"][0] == pytest.approx(
        8.0 - lag, abs=0.03
    )  # 3 samples: two grids
    assert report["alignment"]["window_s"][1] == pytest.approx(32.0 - lag, abs=0.03)
    assert report["payload"]["mass"] == pytest.approx(second["payload"]["mass"], rel=5e-3)


def test_torque_scale_refuses_a_calibration_without_a_joint(tmp_path, logs):
    """A calibration file missing joint6: exit 2, one line naming it and every joint."""
    bad = tmp_path / "cal.yaml"
    gains = ", ".join(f"joint{k}: 1.0" for k in range(1, 6))
    bad.write_text(f"schema: excit.calibration/1\ntorque_scale: {{{gains}}}\n")
    result = runner.invoke(
        app,
        [
            "identify",
            str(logs["loaded"]),
            "--robot",
            "co605",
            "--non-periodic",
            "--cutoff",
            "4",
            "--torque-scale",
            str(bad),
            "--out",
            str(tmp_path / "id"),
        ],
    )
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        f"error: {bad}: torque_scale of joint6 is missing; every joint needs a positive gain "
        "(joints: joint1, joint2, joint3, joint4, joint5, joint6)"
    )


def test_another_robots_calibration_is_refused_before_the_logs_are_read(calibrated, logs, tmp_path):
    """co605's calibration.yaml given to a scara4 identify: exit 2, both robots named."""
    cal = calibrated.files[0]
    reading = ["--robot", "scara4", "--period", "6", "--torque-scale", str(cal)]
    result = runner.invoke(
        app, ["identify", str(logs["loaded"]), *reading, "--out", str(tmp_path / "id")]
    )
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        f"error: {cal}: a calibration of robot co605, not of scara4 (scara4.urdf): drive gains "
        "belong to the robot they were calibrated on"
    )


def test_a_calibration_without_the_robot_record_is_read_with_a_warning(calibrated, co605, tmp_path):
    """Schema excit.calibration/1 (before the record): its gains, and a warning it is unchecked."""
    doc = yaml.safe_load(calibrated.files[0].read_text())
    old = tmp_path / "old.yaml"
    del doc["robot"]
    old.write_text(yaml.safe_dump(doc | {"schema": "excit.calibration/1"}))
    gains, warnings = read_torque_scale(old, co605[0])
    assert gains == list(calibrated.gains)
    assert warnings == [
        f"{old}: a calibration file of schema excit.calibration/1 records no robot: it is taken "
        "as co605's (run excit calibrate again to record the robot)"
    ]


def test_a_calibration_with_another_urdf_of_the_robot_is_read_with_a_warning(
    calibrated, co605, tmp_path
):
    """The same robot name and joints, another URDF's sha256: the gains, and a warning."""
    doc = yaml.safe_load(calibrated.files[0].read_text())
    doc["robot"]["urdf_sha256"] = "0" * 64
    edited = tmp_path / "edited.yaml"
    edited.write_text(yaml.safe_dump(doc))
    gains, warnings = read_torque_scale(edited, co605[0])
    assert gains == list(calibrated.gains)
    sha = co605[0].sha256()[:12]
    assert warnings == [
        f"{edited}: calibrated with another URDF of co605 (sha256 000000000000..., this one "
        f"{sha}...): its gains are taken, the joints being the same"
    ]


def test_a_gain_whose_joint_the_payload_gives_no_torque_is_not_determined_from_noise_free_runs(
    tmp_path,
):
    """scara4's payload on joint4's axis: joint4's difference is round-off, its residual too,
    so its stated std is ~0 at any gain; it is reported as not determined (nominal kept)."""
    import json

    from typer.testing import CliRunner

    from excit_cli.cli.app import app
    from tests.test_disk_full import _coefficients

    (tmp_path / "c.yaml").write_text(_coefficients())
    common = ["--robot", "scara4", "--coefficients", str(tmp_path / "c.yaml")]
    runner = CliRunner()
    for name, extra in (("logp.csv", ["--payload-mass", "1"]), ("log.csv", [])):
        made = runner.invoke(app, ["simulate", *common, *extra, "--out", str(tmp_path / name)])
        assert made.exit_code == 0, made.stderr
    args = [str(tmp_path / "logp.csv"), "--unloaded-log", str(tmp_path / "log.csv")]
    result = runner.invoke(
        app,
        ["calibrate", *args, "--payload-mass", "1", *common, "--no-plots", "--out",
         str(tmp_path / "cal")],
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    report = json.loads((tmp_path / "cal" / "report.json").read_text())
    assert report["determined"] == {"joint1": True, "joint2": True, "joint3": True, "joint4": False}
