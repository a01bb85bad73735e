"""FloBaRoID's measurements files read as logs: the format's own reader, the shared checks."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from excit_cli.errors import LogError
from excit_cli.formats.log_reader import read_log

JOINTS = ("j1", "j2", "j3")
RNG = np.random.default_rng(7)


def _measurements(path: Path, rows: int = 8, **drop: bool) -> dict[str, np.ndarray]:
    """A FloBaRoID-like file at 200 Hz on an epoch clock, with its floating-base extras."""
    arrays = {
        "times": 1460034856.0 + 0.005 * np.arange(rows),
        "positions": RNG.normal(size=(rows, 3)),
        "velocities": RNG.normal(size=(rows, 3)),
        "torques": RNG.normal(size=(rows, 3)),
        "accelerations": np.zeros((rows, 3)),
        "frequency": np.array(200.0),
        "contacts": np.array({"r_leg_ft": np.zeros((rows, 6))}),  # pickled: never loaded
    }
    kept = {key: value for key, value in arrays.items() if not drop.get(key)}
    np.savez(path, **kept)  # type: ignore[arg-type]
    return kept


def test_a_measurements_file_is_read_as_a_log_with_its_logged_velocities(tmp_path):
    """Recognised by its contents: t from the first sample, columns the joints in order."""
    arrays = _measurements(tmp_path / "measurements_1.npz")
    log = read_log(tmp_path / "measurements_1.npz", JOINTS)
    times = arrays["times"]
    np.testing.assert_allclose(log.t, times - times[0], rtol=0, atol=1e-6)
    np.testing.assert_array_equal(log.q, arrays["positions"])
    np.testing.assert_array_equal(log.tau, arrays["torques"])
    assert log.qd is not None and np.array_equal(log.qd, arrays["velocities"])
    assert log.qdd is None  # FloBaRoID's accelerations are its own derivative, not a measurement


def test_a_measurements_file_without_torques_is_refused_naming_what_it_holds(tmp_path):
    _measurements(tmp_path / "m.npz", torques=True)
    with pytest.raises(LogError, match=r"no torques in the measurements file \(it holds "):
        read_log(tmp_path / "m.npz", JOINTS)


def _identify(path: Path, out: Path, *extra: str) -> tuple[int, str]:
    """``excit identify`` of a co605 log through the CLI: its exit code and stderr."""
    from typer.testing import CliRunner

    from excit_cli.cli.app import app

    args = [str(path), "--robot", "co605", "--period", "5", "--out", str(out), *extra]
    result = CliRunner().invoke(app, ["identify", *args])
    return result.exit_code, result.stderr


@pytest.mark.parametrize("rows", [0, 1])
def test_a_measurements_file_with_too_few_samples_is_refused_in_one_line(tmp_path, rows):
    """The count check of read_log, the same for every reader: no traceback, no warning."""
    npz = tmp_path / "e.npz"
    np.savez(npz, times=np.zeros(rows), positions=np.zeros((rows, 6)), torques=np.zeros((rows, 6)))
    code, stderr = _identify(npz, tmp_path / "o")
    assert code == 2
    assert stderr == f"error: {npz}: the log has {rows} sample(s); at least 3 are needed\n"
    assert not (tmp_path / "o").exists()


def test_a_measurements_file_is_recognised_by_its_arrays_not_its_suffix(tmp_path):
    from excit_cli.formats.logs import reader_for

    _measurements(tmp_path / "run.dat")  # np.savez adds .npz to a name without it
    (tmp_path / "run.dat.npz").rename(tmp_path / "run.dat")
    with zipfile.ZipFile(tmp_path / "other.npz", "w") as archive:
        archive.writestr("notes.txt", "not an array")
    assert reader_for(tmp_path / "run.dat").name == "flobaroid"
    assert reader_for(tmp_path / "other.npz").name == "csv"


def test_a_csv_read_as_flobaroid_is_refused_as_not_an_npz_archive(tmp_path):
    csv = tmp_path / "log.csv"
    csv.write_text("t,q_joint1,tau_joint1\n0,0,0\n")
    code, stderr = _identify(csv, tmp_path / "o", "--log-format", "flobaroid")
    assert code == 2
    assert stderr == (
        f"error: {csv}: not an .npz archive (a zip of .npy arrays, as np.savez writes)\n"
    )
