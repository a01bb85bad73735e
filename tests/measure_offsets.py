"""The issue-23 figures of torque offsets and direction-dependent Coulomb friction, end to end.

    .venv/bin/python -m tests.measure_offsets [FOLDER]

``excit optimize`` (co605, seeds 0 and 1: identification and validation trajectories), ``excit
simulate`` field logs (500 Hz, 5 periods, torque noise 1 %, position noise 1e-4 rad, positions
quantised to 5e-5 rad) with co605's drives file plus per-joint offsets (0.2-1 N m, both signs)
and/or Coulomb magnitudes at negative velocity 10-20 % off the positive ones, then ``excit
identify`` with each friction model and with and without offsets. Printed per case: the fit's
and the validation's eps_r, the validation over its log's noise floor, and per joint |err| / std
of the offsets, of the mean Coulomb friction and of the base combination the data see (fo_jR =
fo_j + fd_j), or of both directions. Not part of the test suite (a measurement, ~3 min).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

from excit_cli.dynamics.drives import load_drives
from excit_cli.dynamics.regressor import DriveModel, standard_names, standard_parameters
from excit_cli.inputs import resolve_robot
from tests.conftest import ROOT

EXCIT = [sys.executable, "-m", "excit_cli"]
OFFSETS = [0.6, -0.8, 0.4, -0.3, 1.0, 0.2]  # [N m]
NEGATIVE = [4.0, 6.3, 3.0, 2.4, 1.5, 1.0]  # coulomb_negative; positive: 5, 5.5, 3.5, 2, 1.8, 1.2
SIMULATE = ["--rate", "500", "--periods", "5", "--torque-noise", "0.01"]
SIMULATE += ["--position-noise", "1e-4", "--position-quantum", "5e-5"]


def _run(args: list[str]) -> str:
    done = subprocess.run([*EXCIT, *args], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"excit {' '.join(args)}: {done.stderr}")
    return done.stdout + done.stderr


def _drives(folder: Path, name: str, offsets: bool, asymmetric: bool) -> Path:
    shipped = yaml.safe_load((ROOT / "robots" / "co605.drives.yaml").read_text())
    for j, entry in enumerate(shipped["joints"].values()):
        if offsets:
            entry["offset"] = OFFSETS[j]
        if asymmetric:
            entry["coulomb_negative"] = NEGATIVE[j]
    path = folder / f"{name}.drives.yaml"
    path.write_text(yaml.safe_dump(shipped, sort_keys=False))
    return path


def _simulate(folder: Path, drives: Path, trajectory: int, seed: int) -> tuple[Path, float]:
    log = folder / f"{drives.stem}_{trajectory}.csv"
    coefficients = folder / f"opt{trajectory}" / "coefficients.yaml"
    args = ["simulate", "--coefficients", str(coefficients), "--drives", str(drives)]
    text = _run([*args, *SIMULATE, "--seed", str(seed), "--out", str(log)])
    floor = float(re.search(r"noise floor \|\|noise\|\| / \|\|tau\|\| = ([0-9.e-]+)", text)[1])
    return log, floor


def _truth(drives: Path) -> dict[str, float]:
    robot, _ = resolve_robot("co605", None)
    model = DriveModel(offset=True, asymmetric=True)
    values = standard_parameters(robot, model, load_drives(drives, robot.joint_names).as_standard())
    return dict(zip(standard_names(robot.n_joints, model), values, strict=True))


def _base_truth(name: str, entry: dict, truth: dict[str, float]) -> float:
    groups = entry.get("groups", {name: 1.0})
    return float(sum(c * truth[k] for k, c in groups.items()))


def _identify(folder: Path, log: Path, valid: Path, case: str, options: list[str]) -> tuple:
    out = folder / f"id_{log.stem}_{case}"
    coefficients = folder / "opt0" / "coefficients.yaml"
    text = _run(
        [
            "identify",
            str(log),
            "--robot",
            "co605",
            "--coefficients",
            str(coefficients),
            "--validate",
            str(valid),
            "--out",
            str(out),
            "--no-plots",
            "--json",
            *options,
        ]
    )
    report = json.loads(text[: text.rindex("}") + 1])
    return report, yaml.safe_load((out / "parameters.yaml").read_text())


def _ratios(doc: dict, truth: dict[str, float], prefix: str) -> str:
    """|err| / std of the base parameters named prefix<j>[R], per joint."""
    out = []
    for j in range(1, 7):
        name = next((n for n in doc["base"] if n.rstrip("R") == f"{prefix}{j}"), None)
        if name is None:
            continue
        entry = doc["base"][name]
        err = entry["value"] - _base_truth(name, entry, truth)
        out.append(f"{name} {abs(err) / entry['std']:.2f}")
    return ", ".join(out)


def _constant(doc: dict, truth: dict[str, float]) -> str:
    """|err| / std of the constant torque while moving, fo_j + fd_j: what fo_j, fo_jR or (without
    offsets) fd_j estimate, beside the other parameters grouped into them."""
    out = []
    for j in range(1, 7):
        name = next((n for n in doc["base"] if n.rstrip("R") in (f"fo{j}", f"fd{j}")), None)
        if name is None:
            continue
        entry = doc["base"][name]
        groups = dict(entry.get("groups", {name.rstrip("R"): 1.0}))
        groups.pop(f"fo{j}", None), groups.pop(f"fd{j}", None)
        target = truth[f"fo{j}"] + truth[f"fd{j}"] + sum(c * truth[k] for k, c in groups.items())
        out.append(f"{name} {abs(entry['value'] - target) / entry['std']:.2f}")
    return ", ".join(out)


def _directions(doc: dict, drives: Path) -> str:
    robot, _ = resolve_robot("co605", None)
    values = load_drives(drives, robot.joint_names)
    out = []
    for j, name in enumerate(robot.joint_names):
        entry = doc.get("coulomb_directions", {}).get(name)
        if entry is None:
            continue
        pos = abs(entry["positive"] - values.coulomb[j]) / entry["positive_std"]
        neg = abs(entry["negative"] - values.negative[j]) / entry["negative_std"]
        out.append(f"{name} +{pos:.2f} -{neg:.2f}")
    return ", ".join(out)


def main(folder: Path) -> None:
    for seed in (0, 1):
        _run(
            [
                "optimize",
                "--robot",
                "co605",
                "--seed",
                str(seed),
                "--out",
                str(folder / f"opt{seed}"),
                "--no-plots",
            ]
        )
    cases = {
        "symmetric": [],
        "symmetric --no-offsets": ["--no-offsets"],
        "asymmetric": ["--friction", "asymmetric"],
        "asymmetric --no-offsets": ["--friction", "asymmetric", "--no-offsets"],
    }
    for name, offsets, asymmetric in (
        ("offsets", True, False),
        ("offsets+asymmetric", True, True),
        ("asymmetric", False, True),
    ):
        drives = _drives(folder, name, offsets, asymmetric)
        log, _ = _simulate(folder, drives, 0, 3)
        valid, floor = _simulate(folder, drives, 1, 4)
        truth = _truth(drives)
        print(f"== log with {name} (validation floor {floor:.5f})")
        for case, options in cases.items():
            report, doc = _identify(folder, log, valid, case.replace(" ", ""), options)
            v = report["validation"]["eps_r"]
            fit = report["eps_r"]
            print(f"  {case}: eps_r {fit:.5f}, validation {v:.5f} = {v / floor:.3f} x floor")
            print(f"    |err|/std fo: {_ratios(doc, truth, 'fo')}")
            print(f"    |err|/std fo + fd (the constant while moving): {_constant(doc, truth)}")
            print(f"    |err|/std fc: {_ratios(doc, truth, 'fc')}")
            if "--friction" in options:
                print(f"    |err|/std fd: {_ratios(doc, truth, 'fd')}")
                print(f"    |err|/std directions: {_directions(doc, drives)}")


DRIFT = (0.0, 0.0, 0.3, -0.2, 0.15, 0.1)  # [N m] the loaded run's offsets, the unloaded's 0


def payload_drift(folder: Path) -> None:
    """tests/field_logs.py's pair (2.6 kg, true gains), the loaded run's sensors offset by
    DRIFT: the difference fit with and without the offset-difference columns, and the same
    pair without drift."""
    from excit_cli.commands.identify import IdentifyRequest, run_identify
    from excit_cli.commands.reading import ReadingOptions, RunSetup
    from tests.field_logs import GAINS, FieldRun, field_log
    from tests.test_load_friction import PAYLOAD

    unloaded = field_log(folder / "unloaded.csv", FieldRun(delay=5.7, clock=3.0, seed=4))
    for drift in (DRIFT, None):
        run = FieldRun(delay=2.0, clock=50.0, payload=PAYLOAD, seed=3, offset=drift)
        loaded = field_log(folder / f"loaded_{drift is not None}.csv", run)
        for offsets in (True, False):
            request = IdentifyRequest(
                (loaded,),
                RunSetup(robot="co605", plots=False),
                model="payload",
                unloaded_logs=(unloaded,),
                offsets=offsets,
                out=folder / f"pay_{drift is not None}_{offsets}",
                reading=ReadingOptions(
                    non_periodic=True,
                    cutoff=4.0,
                    decimation=1,
                    torque_scale=",".join(f"{k:.17g}" for k in GAINS),
                ),
            )
            outcome = run_identify(request)
            p = outcome.payload
            com = 1e3 * float(np.linalg.norm(p.com - PAYLOAD.com))
            line = f"  drift {drift is not None}, offsets {offsets}: mass {p.mass:.4f} kg"
            line += f" ({100 * (p.mass / PAYLOAD.mass - 1):+.2f} %), com error {com:.2f} mm"
            line += f", eps_r {p.eps_r:.4f}"
            if p.offsets is not None:
                truth = np.array(drift or (0.0,) * 6)[list(p.rows)]
                ratio = np.abs(p.offsets.offset - truth) / p.offsets.offset_std
                line += ", |err|/std " + " ".join(f"{r:.2f}" for r in ratio)
            print(line)


if __name__ == "__main__":
    where = (
        Path(sys.argv[1])
        if len(sys.argv) > 1 and sys.argv[1] != "--payload"
        else Path(tempfile.mkdtemp())
    )
    if "--payload" in sys.argv:
        payload_drift(where)
    else:
        main(where)
