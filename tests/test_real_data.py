"""The real-data benchmark's converters and option mapping, on tiny files made up here.

The data sets themselves are never in the project (benchmarks.real_data fetches nothing and
ships nothing); these files only have their authors' formats.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from excit_cli.benchmarks.real_data import find_sources, main, request_from_args
from excit_cli.benchmarks.real_data_sets import (
    LFS_POINTER,
    PANDA_ARM,
    UR_JOINTS,
    DataSetError,
    Source,
    convert_flobaroid,
    convert_panda,
    convert_ur,
    drive_gains,
)
from excit_cli.domain.logs import JointLog
from excit_cli.errors import SettingsError
from excit_cli.formats.log_reader import read_log
from excit_cli.formats.log_window import split_log

RNG = np.random.default_rng(23)
KUKA = [f"lwr_{k}_joint" for k in range(7)]


def _read(path: Path, names: list[str]) -> JointLog:
    """A log path as identify reads it: the file, cut by its own row window after an '@'."""
    file, window = split_log(path)
    return read_log(file, names, rows=None if window is None else window.row_bounds())


def _lines(path: Path, values: np.ndarray) -> Path:
    path.write_text("\n".join(f"{v:.6f}" for v in values.ravel()) + "\n")
    return path


def test_a_flobaroid_measurements_file_becomes_a_log_excit_reads(tmp_path: Path) -> None:
    t = 1460034856.0 + 0.005 * np.arange(6)
    q, tau = RNG.normal(size=(6, 7)), RNG.normal(size=(6, 7))
    npz = tmp_path / "m.npz"
    qd = RNG.normal(size=(6, 7))
    np.savez(npz, times=t, positions=q, torques=tau, velocities=qd)
    log = read_log(convert_flobaroid(npz, tmp_path / "m.csv", KUKA), KUKA)
    assert np.allclose(log.t, t - t[0], atol=1e-6)
    assert np.allclose(log.q, q, atol=1e-9) and np.allclose(log.tau, tau, atol=1e-9)
    assert log.qd is not None and np.allclose(log.qd, qd, atol=1e-9)  # the logged velocities


def test_a_flobaroid_file_without_torques_is_refused(tmp_path: Path) -> None:
    npz = tmp_path / "m.npz"
    np.savez(npz, times=np.arange(3.0), positions=np.zeros((3, 7)))
    with pytest.raises(DataSetError, match="no torques"):
        convert_flobaroid(npz, tmp_path / "m.csv", KUKA)


def test_the_panda_run_is_one_arm_log_split_in_time_by_row_windows(tmp_path: Path) -> None:
    t = 0.001 * np.arange(9)
    q, tau, qd = (RNG.normal(size=(9, 7)) for _ in range(3))
    stamps, positions, torques, speeds = (
        _lines(tmp_path / f, v)
        for f, v in (("t.txt", t), ("q.txt", q), ("tau.txt", tau), ("qd.txt", qd))
    )
    run = tmp_path / "run.csv"
    whole, first, second = convert_panda(stamps, positions, torques, run, 2.0 / 3.0, speeds)
    assert (whole, first, second) == (run, Path(f"{run}@rows=0:6"), Path(f"{run}@rows=6:"))
    assert run.read_text().splitlines()[0].count("panda_finger") == 0  # the arm's columns only
    logs = [_read(p, PANDA_ARM) for p in (whole, first, second)]
    assert [len(g.t) for g in logs] == [9, 6, 3]  # stamps below 2/3 of 8 ms, and the rest
    assert np.allclose(logs[0].q, q, atol=1e-6)
    assert np.allclose(logs[2].tau, tau[6:], atol=1e-6)
    assert logs[1].qd is not None and np.allclose(logs[1].qd, qd[:6], atol=1e-6)


def test_a_panda_log_with_a_torque_missing_is_refused(tmp_path: Path) -> None:
    t = _lines(tmp_path / "t.txt", np.arange(3.0))
    q = _lines(tmp_path / "q.txt", np.zeros(21))
    tau = _lines(tmp_path / "tau.txt", np.zeros(20))
    with pytest.raises(DataSetError, match="3 stamps but 21 positions and 20 torques"):
        convert_panda(t, q, tau, tmp_path / "run.csv", 0.5)


def test_the_ur_file_is_converted_whole_with_matlabs_rows_3_to_7_as_its_window(
    tmp_path: Path,
) -> None:
    table = RNG.normal(size=(10, 31))
    table[:, 0] = 1017.0 + 0.01 * np.arange(10)
    raw = tmp_path / "ur.csv"
    np.savetxt(raw, table, delimiter=",", fmt="%.9f")
    windowed = convert_ur(raw, tmp_path / "log.csv", 3, 7)
    assert windowed == Path(f"{tmp_path / 'log.csv'}@rows=2:7")
    assert len(read_log(tmp_path / "log.csv", UR_JOINTS).t) == 10  # the whole file
    log = _read(windowed, UR_JOINTS)  # MATLAB's traj(3:7, :), 1-based and inclusive
    assert np.allclose(log.t, table[2:7, 0] - table[0, 0], atol=1e-8)
    assert np.allclose(log.q, table[2:7, 1:7], atol=1e-8)
    assert np.allclose(log.tau, table[2:7, 13:19], atol=1e-8)  # the motor currents
    assert log.qd is not None and np.allclose(log.qd, table[2:7, 7:13], atol=1e-8)


def test_a_ur_window_past_the_files_last_row_is_refused(tmp_path: Path) -> None:
    raw = tmp_path / "ur.csv"
    np.savetxt(raw, RNG.normal(size=(10, 31)), delimiter=",", fmt="%.9f")
    with pytest.raises(DataSetError, match="rows 3-11 outside the file's 10 rows"):
        convert_ur(raw, tmp_path / "log.csv", 3, 11)


def test_drive_gains_come_from_the_assignment_not_from_the_description_line() -> None:
    text = "drvGains - motor gains\n\ndrvGains = [10.0000   10.6956    8.4566]\n"
    assert drive_gains(text) == [10.0, 10.6956, 8.4566]


def _git(repo: Path, *args: str) -> None:
    subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True)


def test_a_git_lfs_pointer_is_resolved_from_a_commit_that_holds_the_file(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    data = b"measured torques\n"
    (repo / "m.npz").write_bytes(data)
    _git(repo, "add", "m.npz")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "data")
    oid = hashlib.sha256(data).hexdigest()
    (repo / "m.npz").write_bytes(LFS_POINTER + f"\noid sha256:{oid}\nsize 17\n".encode())
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-am", "to lfs")
    source = Source.at(repo / ".git")
    assert source.git_dir and source.read("m.npz") == data


def test_a_checkout_holding_a_git_lfs_pointer_says_to_pull_it(tmp_path: Path) -> None:
    (tmp_path / "m.npz").write_bytes(LFS_POINTER + b"\noid sha256:00\nsize 1\n")
    with pytest.raises(DataSetError, match="git lfs pull"):
        Source.at(tmp_path).read("m.npz")


def test_identify_options_map_onto_the_request_fields_by_name() -> None:
    request = request_from_args(
        [
            "a.csv",
            "b.csv",
            "--prior-weight",
            "0.01",
            "--decimate",
            "3",
            "--no-plots",
            "--non-periodic",
            "--validate",
            "v.csv",
        ]
    )
    assert request.logs == (Path("a.csv"), Path("b.csv"))
    assert request.prior_weight == 0.01 and request.reading.decimation == 3
    assert request.setup.plots is False and request.reading.non_periodic is True
    assert request.validate == Path("v.csv")


def test_an_unknown_identify_option_is_refused_with_the_valid_ones() -> None:
    with pytest.raises(
        SettingsError, match=r"unknown identify option --prior-wait; valid: .*--prior-weight"
    ):
        request_from_args(["a.csv", "--prior-wait", "1"])


def test_a_copy_two_levels_down_is_found_by_its_marker_file(tmp_path: Path) -> None:
    copy = tmp_path / "mirror" / "dynamic_calibration"
    copy.mkdir(parents=True)
    (copy / "UR10E_parameters.txt").write_text("drvGains = [1 2 3 4 5 6]\n")
    sources = find_sources([tmp_path])
    assert list(sources) == ["ur10e"] and sources["ur10e"].path == copy


def test_without_a_copy_every_data_set_is_skipped_with_the_repository_to_clone(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["--source", str(tmp_path), "--out", str(tmp_path / "out")]) == 0
    said = capsys.readouterr().out
    assert "git clone https://github.com/kjyv/FloBaRoID" in said
    assert "git clone https://github.com/shamilmamedov/dynamic_calibration" in said
    assert json.loads((tmp_path / "out" / "results.json").read_text())["cases"] == []


def test_a_held_joints_nan_figures_are_null_in_results_json() -> None:
    """Scored.as_dict: a held joint's eps_r is NaN in the fit; the entry is strict JSON."""
    from excit_cli.benchmarks.real_data_fits import Scored

    held = Scored(0.1, np.array([0.1, np.nan]), np.array([1.0, np.nan]), 0.2, 0.05, None)
    entry = json.loads(json.dumps(held.as_dict(), allow_nan=False))
    assert entry["eps_r_per_joint"] == [0.1, None]
    assert entry["rms_per_joint"] == [1.0, None]
