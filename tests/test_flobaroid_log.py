"""FloBaRoID's measurements files read as logs: the format's own reader, the shared checks."""

from __future__ import annotations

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
