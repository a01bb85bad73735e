"""The issue-13 figures of pairing and calibration on field logs built from simulation.

    .venv/bin/python -m tests.measure_calibration [FOLDER]

Writes the logs of tests/test_calibrate.py (tests/field_logs.py: 100 Hz, 2 ms jitter, 1e-4 rad
quantisation, logged values tau / k, nominal gains 10 % off, Coulomb + 20 % under load, onsets
3.7 s apart on their own clocks), calibrates on 2.8 kg, identifies 2.6 kg with the calibration,
with the nominal gains, with the unloaded run 1.0 s later, and against an unloaded run of
another trajectory, and prints each figure; calibrate's checks of its fit (per-joint eps_r and
RMS, com and consistency, warnings) on the pair and on the pair swapped. Not part of the test
suite (a measurement).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from excit_cli.commands.calibrate import run_calibrate
from excit_cli.commands.identify import IdentifyRequest, run_identify
from excit_cli.commands.reading import ReadingOptions
from excit_cli.errors import PairingError
from tests.field_logs import GAINS
from tests.test_calibrate import (
    CO605,
    NOMINAL_TEXT,
    READING,
    SECOND,
    SINGLE_RUN,
    _logs,
    calibrate_request,
)


def main(folder: Path) -> None:
    logs = _logs(str(folder))
    reading = calibrate_request(logs["cal_loaded"], logs["cal_unloaded"], folder / "cal")
    cal = run_calibrate(reading)
    error = 100 * (np.array(cal.gains) / GAINS - 1)
    print("calibrate 2.8 kg: gain error [%] per joint", np.round(error, 2))
    print("  std [% of k]", np.round(100 * cal.calibration.factor_std, 2))
    print("  eps_r", round(cal.calibration.eps_r, 4), "lag_s", cal.document()["alignment"]["lag_s"])
    _checks("  checks", cal.document())
    swapped = calibrate_request(logs["cal_unloaded"], logs["cal_loaded"], folder / "swapped")
    _checks("calibrate with the logs swapped", run_calibrate(swapped).document())
    scale = str(cal.files[0])
    base = None
    for name, unloaded, gains in (
        ("calibration.yaml", "unloaded", scale),
        ("nominal gains", "unloaded", NOMINAL_TEXT),
        ("shifted by 1.0 s", "unloaded_shifted", scale),
    ):
        request = IdentifyRequest(
            (logs["loaded"],),
            CO605,
            unloaded_logs=(logs[unloaded],),
            out=folder / name.replace(" ", "_"),
            **READING,
            reading=ReadingOptions(torque_scale=gains, decimation=1, **SINGLE_RUN),
        )
        report = run_identify(request).document()
        p = report["payload"]
        base = p["mass"] if base is None else base
        com = 1000 * np.linalg.norm(np.array(p["com"]) - SECOND.com)
        print(
            f"identify 2.6 kg, {name}: mass {p['mass']:.5f} kg ({100 * (p['mass'] / 2.6 - 1):+.3f}"
            f" %), vs the first {100 * (p['mass'] / base - 1):+.4f} %, com error {com:.2f} mm, "
            f"eps_r {p['eps_r']:.4f}, mass_std {p['mass_std']:.4f} / textbook "
            f"{p['mass_std_textbook']:.4f} kg, warnings {report['warnings']}"
        )
    try:
        run_identify(
            IdentifyRequest(
                (logs["loaded"],),
                CO605,
                unloaded_logs=(logs["other"],),
                out=folder / "other",
                **READING,
                reading=ReadingOptions(torque_scale=scale, decimation=1, **SINGLE_RUN),
            )
        )
    except PairingError as exc:
        print(f"another trajectory: exit {exc.exit_code}: {exc}")


def _checks(what: str, report: dict) -> None:
    """calibrate's checks of its fit: eps_r and RMS per joint, the payload's com and
    consistency, the gain factors, the warnings."""
    p = report["payload"]
    eps = {
        k: None if v is None else round(100 * v, 2) for k, v in report["eps_r_per_joint"].items()
    }
    rms = {k: None if v is None else round(v, 3) for k, v in report["rms_error_per_joint"].items()}
    print(f"{what}: eps_r per joint [%] {eps}, RMS [N m] {rms}")
    print(
        f"  com {1000 * p['com_distance']:.1f} mm (reach {1000 * p['com_reach']:.0f} mm), "
        f"physically consistent {p['physically_consistent']}, gain factors "
        f"{ {k: None if v is None else round(v, 3) for k, v in report['gain_factor'].items()} }"
    )
    print(f"  warnings {report['warnings']}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()))
