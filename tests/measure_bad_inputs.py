"""Every bad-input battery case as its own process: exit code, one line, time and peak memory.

The battery (tests/test_bad_inputs.py) proves the messages in-process, where neither the time
nor the memory of one case can be told apart. This runs each case as ``python -m excit_cli``
and reports its wall time and peak RSS (``wait4``), so "bounded time and memory" is a number:

    .venv/bin/python -m tests.measure_bad_inputs [--jobs 2] [--only SUBSTRING]

Not part of the test suite (a measurement, and about a second of start-up per case).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, NamedTuple

from tests.test_bad_inputs import CASES, good_inputs, prepare_case


class Measured(NamedTuple):
    """One case run alone: its exit code, stderr lines, wall time [s] and peak RSS [MB]."""

    case: str
    exit_code: int
    lines: int
    traceback: bool
    message_ok: bool
    stray: tuple[str, ...]
    seconds: float
    peak_mb: float


def _snapshot(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def _reap(proc: subprocess.Popen[bytes], deadline: float) -> Any:
    """Wait for the process (killed past the deadline) and return its own resource usage."""
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
            return usage
        if time.perf_counter() > deadline:
            proc.kill()
        time.sleep(0.005)


def run_case(case: tuple[Any, ...], good: dict[str, str], limit_s: float) -> Measured:
    """Run one battery case in a fresh scratch folder as its own process."""
    name, files, argv, message = case
    with tempfile.TemporaryDirectory() as scratch_dir:
        folder = Path(scratch_dir)
        ready = prepare_case(folder, good, files, argv, message)
        before = _snapshot(folder)
        started = time.perf_counter()
        with tempfile.TemporaryFile() as err:
            proc = subprocess.Popen(
                [sys.executable, "-m", "excit_cli", *ready.args],
                stdout=subprocess.DEVNULL, stderr=err, cwd=scratch_dir,
            )  # fmt: skip
            usage = _reap(proc, started + limit_s)
            seconds = time.perf_counter() - started
            err.seek(0)
            stderr = err.read().decode(errors="replace")
        stray = tuple(sorted(_snapshot(folder) - before))
        return Measured(
            name, int(proc.returncode), len(stderr.strip().splitlines()), "Traceback" in stderr,
            stderr.strip() == ready.message, stray, seconds, usage.ru_maxrss / 1024,
        )  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.measure_bad_inputs")
    parser.add_argument("--jobs", type=int, default=2, help="cases run at once")
    parser.add_argument("--only", default="", help="run the cases whose id contains this")
    parser.add_argument("--limit", type=float, default=120.0, help="kill a case after [s]")
    opts = parser.parse_args()
    cases = [c for c in CASES if opts.only in c[0]]
    with tempfile.TemporaryDirectory() as folder:
        good = good_inputs(Path(folder))
        with ThreadPoolExecutor(opts.jobs) as pool:
            results = list(pool.map(lambda c: run_case(c, good, opts.limit), cases))
    bad = [
        r for r in results
        if r.exit_code != 2 or r.lines != 1 or r.traceback or not r.message_ok or r.stray
    ]  # fmt: skip
    for r in sorted(results, key=lambda r: -r.seconds)[:10]:
        print(f"{r.case:45s} exit {r.exit_code}  {r.seconds:6.2f} s  {r.peak_mb:7.1f} MB")
    worst_t = max(results, key=lambda r: r.seconds)
    worst_m = max(results, key=lambda r: r.peak_mb)
    print(
        f"{len(results)} cases as processes: worst time {worst_t.seconds:.2f} s ({worst_t.case}), "
        f"worst peak RSS {worst_m.peak_mb:.0f} MB ({worst_m.case}); "
        f"{len(bad)} not exit 2 with the one expected line and nothing left behind"
    )
    for r in bad:
        print(f"  {r}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
