"""Whole-process times of short commands (``make bench``): start-up dominates them.

Each command is run as a new process (the ``excit`` console script beside this Python), as a
production line runs it, and timed from spawn to exit; the figure is the median of 5. With
``--baseline PATH`` another ``excit`` (e.g. an older checkout's) runs the same commands,
alternating with this one in one loop, so a loaded machine slows both alike.

    python -m excit_cli.benchmarks.startup
    python -m excit_cli.benchmarks.startup --baseline /path/to/other/.venv/bin/excit

Targets (idle machine): --help 0.4 s, check 0.8 s, single-step optimize 1.5 s, payload 1.8 s;
the figures of a payload identification (30,000 samples) at most 0.5 s more than --no-plots.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from excit_cli.files.resources import data_dir

TARGETS_S = {"--help": 0.4, "check": 0.8, "single-step optimize": 1.5, "payload optimize": 1.8}


def _commands(folder: Path) -> dict[str, list[str]]:
    """The timed commands (arguments after ``excit``), writing into ``folder``."""
    coefficients = folder / "ready" / "coefficients.yaml"
    limits = data_dir("configs") / "co605_body.yaml"
    logs = folder / "logs"
    identify = [
        *("identify", str(logs / "loaded.csv"), "--unloaded-log", str(logs / "unloaded.csv")),
        *("--coefficients", str(logs / "coefficients.yaml"), "--model", "payload"),
    ]
    return {
        "--help": ["--help"],
        "check": ["check", str(coefficients), "--limits", str(limits)],
        "single-step optimize": [
            *("optimize", "--population", "2", "--iterations", "1"),
            *("--out", str(folder / "single")),
        ],
        "payload optimize": [
            *("optimize", "--model", "payload", "--population", "6", "--iterations", "2"),
            *("--out", str(folder / "payload")),
        ],
        # this excit only (an older one has no --no-plots): the same runs without matplotlib
        "single-step --no-plots": [
            *("optimize", "--population", "2", "--iterations", "1", "--no-plots"),
            *("--out", str(folder / "single-np")),
        ],
        "payload --no-plots": [
            *("optimize", "--model", "payload", "--population", "6", "--iterations", "2"),
            *("--no-plots", "--out", str(folder / "payload-np")),
        ],
        # a payload identified from two 1 kHz runs of 30,000 samples (the logs of _logs)
        "identify payload": [*identify, "--out", str(folder / "identified")],
        "identify --no-plots": [*identify, "--no-plots", "--out", str(folder / "identified-np")],
    }


def _logs(excit: str, folder: Path) -> None:
    """``folder/logs``: a payload trajectory and its simulated runs, loaded (2 kg, com 5 cm
    along the flange's z) and unloaded, 1 kHz over 5 periods (the simulate defaults)."""
    logs = folder / "logs"
    optimize = ["optimize", "--model", "payload", "--population", "6", "--iterations", "2"]
    simulate = ["simulate", "--coefficients", str(logs / "coefficients.yaml")]
    simulate += ["--torque-noise", "0.01"]
    loaded = ["--payload-mass", "2", "--payload-com", "0,0,0.05", "--seed", "1"]
    for args in (
        [*optimize, "--no-plots", "--out", str(logs)],
        [*simulate, *loaded, "--out", str(logs / "loaded.csv")],
        [*simulate, "--seed", "2", "--out", str(logs / "unloaded.csv")],
    ):
        subprocess.run([excit, *args], check=True, capture_output=True)


def _elapsed(argv: list[str]) -> float:
    """Wall time [s] of one process, spawn to exit; it must succeed."""
    started = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, env=os.environ | {"COLUMNS": "100"})
    return time.perf_counter() - started


def startup(repeats: int = 5, baseline: str | None = None) -> dict[str, dict[str, float]]:
    """Median wall time [s] of each command, for this excit and the optional baseline.

    Returns:
        command -> {'excit': median, 'baseline': median (with a baseline)}.
    """
    ours = str(Path(sys.executable).with_name("excit"))
    programs = {"excit": ours} | ({"baseline": baseline} if baseline else {})
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        ready = ["optimize", "--population", "2", "--iterations", "1", "--out"]
        subprocess.run([ours, *ready, str(folder / "ready")], check=True, capture_output=True)
        _logs(ours, folder)
        times: dict[str, dict[str, list[float]]] = {}
        for _ in range(repeats):
            for name, args in _commands(folder).items():
                for label, program in programs.items():  # alternating: the same load for both
                    if label == "baseline" and "--no-plots" in args:
                        continue
                    times.setdefault(name, {}).setdefault(label, []).append(
                        _elapsed([program, *args])
                    )
    return {
        name: {label: statistics.median(v) for label, v in by.items()} for name, by in times.items()
    }


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m excit_cli.benchmarks.startup")
    parser.add_argument("--baseline", help="another excit executable, timed alternately")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    medians = startup(args.repeats, args.baseline)
    print(f"whole-process wall time [s], median of {args.repeats} (load {os.getloadavg()[0]:.1f})")
    header = f"{'command':<24}{'excit':>8}" + (f"{'baseline':>10}" if args.baseline else "")
    print(header + f"{'target':>8}")
    for name, by in medians.items():
        base = f"{by['baseline']:>10.2f}" if "baseline" in by else " " * 10 * bool(args.baseline)
        target = f"{TARGETS_S[name]:>8.1f}" if name in TARGETS_S else ""
        print(f"{name:<24}{by['excit']:>8.2f}{base}{target}")


if __name__ == "__main__":
    main(sys.argv[1:])
