"""Pairing two runs of one trajectory logged on their own clocks (field logs, known lags)."""

from __future__ import annotations

import numpy as np
import pytest

from excit_cli.errors import PairingError
from excit_cli.formats.log_reader import read_log
from excit_cli.identification.alignment import (
    Alignment,
    motion_onset,
    near_tolerance_warning,
    pair_runs,
)
from tests.field_logs import FieldRun, field_log, trajectory

NAMES = trajectory(0)[0].joint_names


def _read(path):
    return read_log(path, NAMES)


def test_pairing_finds_a_lag_of_a_fraction_of_a_sample_to_within_a_millisecond(tmp_path):
    """Onsets 3.7034 s apart on clocks 93 s apart: the lag is found to 1 ms (0.1 sample)."""
    loaded = _read(field_log(tmp_path / "a.csv", FieldRun(delay=1.0, clock=100.0, seed=1)))
    unloaded = _read(field_log(tmp_path / "b.csv", FieldRun(delay=4.7034, clock=7.0, seed=2)))
    a, b, alignment = pair_runs(loaded, unloaded)
    assert alignment.lag_s == pytest.approx((7.0 + 4.7034) - (100.0 + 1.0), abs=1e-3)
    np.testing.assert_array_equal(a.t, b.t)
    assert alignment.window_s[0] == pytest.approx(100.0, abs=0.01)
    assert alignment.worst()[1] < 1e-3  # quantisation and jitter only


def test_motion_onset_skips_the_rest_lead_in(tmp_path):
    """A run that rests 2.5 s before moving has its onset between 2.5 s and 2.8 s."""
    log = _read(field_log(tmp_path / "a.csv", FieldRun(delay=2.5, seed=1)))
    assert 2.5 <= motion_onset(log) <= 2.8


def test_pairing_cuts_the_loaded_run_in_its_own_clock(tmp_path):
    """start/end in the loaded clock: the window is [start, end] and both runs follow it."""
    loaded = _read(field_log(tmp_path / "a.csv", FieldRun(delay=1.0, clock=10.0, seed=1)))
    unloaded = _read(field_log(tmp_path / "b.csv", FieldRun(delay=3.0, seed=2)))
    a, b, alignment = pair_runs(loaded, unloaded, start=12.0, end=20.0)
    assert alignment.window_s[0] == pytest.approx(12.0, abs=0.01)
    assert alignment.window_s[1] == pytest.approx(20.0, abs=0.01)
    assert len(a.t) == len(b.t) == pytest.approx(800, abs=2)  # 100 Hz, first stamp jittered


def test_a_run_of_another_trajectory_is_refused_with_the_mismatch_figure(tmp_path):
    """Another trajectory: PairingError naming the joint, its RMS mismatch and the tolerance."""
    loaded = _read(field_log(tmp_path / "a.csv", FieldRun(seed=1)))
    other = _read(field_log(tmp_path / "b.csv", FieldRun(seed=2, trajectory_seed=1)))
    with pytest.raises(PairingError) as caught:
        pair_runs(loaded, other)
    message = str(caught.value)
    assert caught.value.fraction > caught.value.tolerance == 0.01
    assert message.startswith(f"{tmp_path / 'b.csv'}: not the same motion as the loaded run")
    assert (
        "% of its range (tolerance 1 %); give the unloaded run of the same trajectory, or "
        "raise --pair-tolerance" in message
    )


def test_a_mismatch_above_half_the_tolerance_is_warned_about():
    """0.6 % of a range against a 1 % tolerance: one warning naming the joint; 0.4 %: none."""
    span = np.array([0.0, 2.0])

    def aligned(mismatch: float) -> Alignment:
        return Alignment(0.0, (0.0, 0.0), (0.0, 1.0), np.array([0.0, mismatch]), span, 0.01)

    assert near_tolerance_warning(aligned(0.008), ("j1", "j2")) is None
    assert near_tolerance_warning(aligned(0.012), ("j1", "j2")) == (
        "the paired runs' positions differ by 0.60 % of j2's range, near the tolerance of 1 %: "
        "check that both runs are the same trajectory"
    )


def test_an_unloaded_log_cut_into_its_motion_is_still_paired(tmp_path):
    """--unloaded-start past the onset (no lead-in left): every lag is searched, 1 ms."""
    path = field_log(tmp_path / "b.csv", FieldRun(delay=4.7, clock=7.0, seed=2))
    loaded = _read(field_log(tmp_path / "a.csv", FieldRun(delay=1.0, clock=100.0, seed=1)))
    cut = read_log(path, NAMES, start=7.0 + 4.7 + 3.3)
    _, _, alignment = pair_runs(loaded, cut)
    assert alignment.lag_s == pytest.approx((7.0 + 4.7) - (100.0 + 1.0), abs=1e-3)
