"""Output folders hold one run's complete set: concurrent runs, failing switches, signals and
killed runs (issue 11, item 4). Run as a script for more tries of the concurrent case:
``python -m tests.test_outputs_atomic 20``."""

from __future__ import annotations

import fcntl
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.files.outfolder import ASIDE, INCOMING, STAGE, claim_output_dir, recover
from tests.conftest import ROOT

runner = CliRunner()
TINY = ["optimize", "--model", "payload", "--population", "2", "--iterations", "1"]
# Seed 1 also writes the approach and retreat moves: a mix of two runs shows in the file names.
RUNS = {1: ["--seed", "1", "--from-pose", "82,-107,180,0,0,0"], 2: ["--seed", "2"]}
TIMING = ("wall_time_s", "total_time_s")
# Every rename of the process sleeps first: a slow file system widens every race.
SLOW_RENAMES = """import os, sys, time
_replace = os.replace
def _slow(a, b, **kw):
    time.sleep(0.02)
    return _replace(a, b, **kw)
os.replace = os.rename = _slow
from excit_cli.cli.app import main
main()
"""
BUSY = (
    "error: {out}: another excit run (pid {pid}) is writing this folder; wait for it to end "
    "or choose another --out"
)


def _set(folder: Path) -> dict[str, object]:
    """The folder's files: bytes of the tables, report.json without timings, plot names."""
    files: dict[str, object] = {}
    for path in sorted(folder.iterdir()):
        if path.name == "report.json":
            report = json.loads(path.read_text())
            files[path.name] = {k: v for k, v in report.items() if k not in TIMING}
        else:
            files[path.name] = None if path.suffix == ".png" else path.read_bytes()
    return files


def _reference(folder: Path, seed: int, cache: dict[int, dict[str, object]]) -> dict[str, object]:
    """The set a run of this seed writes alone (computed once, in this process)."""
    if seed not in cache:
        out = folder / f"ref{seed}"
        result = runner.invoke(app, [*TINY, *RUNS[seed], "--out", str(out)])
        assert result.exit_code == 0, result.stderr
        cache[seed] = _set(out)
    return cache[seed]


def concurrent_tries(folder: Path, tries: int) -> list[tuple[int, int]]:
    """Two slowed runs into one --out, ``tries`` times; assert one run's set after each.

    Returns:
        the exit codes of each try's two runs.
    """
    refs: dict[int, dict[str, object]] = {}
    out = folder / "out"
    codes = []
    for _ in range(tries):
        procs = [
            subprocess.Popen(
                [sys.executable, "-c", SLOW_RENAMES, *TINY, *args, "--out", str(out)],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                text=True,
            )
            for args in RUNS.values()
        ]
        errors = [p.communicate()[1] for p in procs]
        pair = (procs[0].returncode, procs[1].returncode)
        for k, (p, err) in enumerate(zip(procs, errors, strict=True)):
            other = procs[1 - k]
            assert p.returncode in (0, 2), err
            if p.returncode == 2:
                assert err.strip() == BUSY.format(out=out, pid=other.pid), err
        assert 0 in pair
        assert not [p.name for p in out.iterdir() if p.name.startswith(".excit-")]
        written = _set(out)
        report = written["report.json"]
        assert isinstance(report, dict)
        assert written == _reference(folder, report["seed"], refs)
        codes.append(pair)
    return codes


def test_two_runs_into_one_folder_leave_exactly_one_runs_set(tmp_path):
    """With slowed renames, the folder holds every file of one run and only those."""
    codes = concurrent_tries(tmp_path, 1)  # 20 tries: run this module as a script
    assert len(codes) == 1


def test_a_second_run_into_a_held_folder_stops_at_once_naming_the_first(tmp_path):
    """While a run holds the folder, another exits 2 naming its pid, and writes nothing."""
    out = tmp_path / "out"
    out.mkdir()
    with (out / ".excit-lock").open("w") as held:  # as another process holds it
        held.write("4242\n")
        held.flush()
        fcntl.flock(held, fcntl.LOCK_EX)
        result = runner.invoke(app, [*TINY, "--out", str(out)])
    assert result.exit_code == 2
    assert result.stderr.strip() == BUSY.format(out=out, pid=4242)
    assert [p.name for p in out.iterdir()] == [".excit-lock"]


def test_a_switch_failing_midway_leaves_the_previous_set_intact(tmp_path):
    """A rename refused after some files moved in (a folder named dry_run.csv): all undone."""
    out = tmp_path / "out"
    first = runner.invoke(app, [*TINY, *RUNS[2], "--out", str(out)])
    assert first.exit_code == 0, first.stderr
    (out / "dry_run.csv").mkdir()  # sorted after coefficients.yaml and convergence.png
    before = {p.name: (p.is_dir() or p.read_bytes()) for p in out.iterdir()}
    result = runner.invoke(app, [*TINY, *RUNS[1], "--dry-run-scale", "2", "--out", str(out)])
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {out}: cannot write the outputs (Is a directory)"
    assert {p.name: (p.is_dir() or p.read_bytes()) for p in out.iterdir()} == before


def test_sigterm_ends_a_run_like_sigint_and_leaves_the_folder_as_it_was(tmp_path):
    """SIGTERM mid-run: exit code 130 as for Ctrl-C, no staging folder, no lock, no files."""
    out = tmp_path / "new" / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "excit_cli", "optimize", "--population", "40", "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not (out / ".excit-lock").exists() and proc.poll() is None:
        assert time.monotonic() < deadline
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == (
        "excit: interrupted; nothing was written (the previous files are kept)"
    )
    assert not (tmp_path / "new").exists()


def test_the_next_run_removes_what_killed_runs_left_and_rolls_a_cut_switch_back(tmp_path):
    """A staging folder and a half-done switch of dead runs: the old set is back, no leftovers."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text("new")  # moved in before the kill
    stage, aside = out / f"{STAGE}999999", out / f"{ASIDE}999999"
    stage.mkdir()
    (stage / "trajectory.csv").write_text("new, not moved yet")
    aside.mkdir()
    (aside / INCOMING).write_text("report.json\ntrajectory.csv\n")
    (aside / "report.json").write_text("old")
    (aside / "trajectory.csv").write_text("old")
    (out / f"{STAGE}424242").mkdir()  # an earlier version's or another killed run's
    with claim_output_dir(out):
        pass  # claiming recovers
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        "report.json": "old",
        "trajectory.csv": "old",
    }
    recover(out)  # nothing left to do
    assert sorted(p.name for p in out.iterdir()) == ["report.json", "trajectory.csv"]


def test_a_recovery_cut_short_is_finished_by_the_next_without_losing_an_old_file(tmp_path):
    """A recovery stopped after one old file came back: the next restores the rest, loses none."""
    out = tmp_path / "out"
    out.mkdir()
    aside = out / f"{ASIDE}999999"
    aside.mkdir()
    (aside / INCOMING).write_text("a.csv\nb.csv\n")
    for name in ("a.csv", "b.csv"):
        (out / name).write_text(f"new {name}")
        (aside / name).write_text(f"old {name}")
    with pytest.MonkeyPatch.context() as patch:  # the first recovery stops after one file
        real = os.replace
        moved = []

        def replace_once(src: object, dst: object) -> None:
            if moved:
                raise KeyboardInterrupt
            moved.append(src)
            real(src, dst)

        patch.setattr(os, "replace", replace_once)
        with pytest.raises(KeyboardInterrupt):
            recover(out)
    recover(out)
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        "a.csv": "old a.csv",
        "b.csv": "old b.csv",
    }


def test_a_bad_input_makes_no_parent_folders(tmp_path):
    """--out new/a/b/c with a pose outside the limits: exit 2 and no folder made."""
    out = tmp_path / "new" / "a" / "b" / "c"
    result = runner.invoke(app, [*TINY, "--from-pose", "0,0,0,0,0,0", "--out", str(out)])
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: --from-pose: joint1 is at 0 deg but the limits hold it fixed at 82 deg; "
        "move it there first"
    )
    assert not (tmp_path / "new").exists()


def test_simulate_writes_its_log_with_the_umask_and_removes_stale_temporaries(tmp_path):
    """The log is 0644 under umask 022; a killed run's temporary file is removed."""
    coeffs = tmp_path / "c"
    assert runner.invoke(app, [*TINY, "--no-plots", "--out", str(coeffs)]).exit_code == 0
    stale = tmp_path / ".log.csv.excit-999999.tmp"
    stale.write_text("half a log")
    old = os.umask(0o022)
    try:
        result = runner.invoke(
            app,
            [
                "simulate",
                "--coefficients",
                str(coeffs / "coefficients.yaml"),
                "--out",
                str(tmp_path / "log.csv"),
                "--rate",
                "125",
                "--periods",
                "1",
            ],
        )
    finally:
        os.umask(old)
    assert result.exit_code == 0, result.stderr
    assert (tmp_path / "log.csv").stat().st_mode & 0o777 == 0o644
    assert not stale.exists()


if __name__ == "__main__":  # pragma: no cover - the 20-try reproduction of issue 11
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        os.chdir(ROOT)
        started = time.perf_counter()
        n = int(sys.argv[1]) if len(sys.argv) > 1 else 20
        result = concurrent_tries(Path(scratch), n)
        print(f"{n} tries, one run's set every time; exit codes {result}")
        print(f"{time.perf_counter() - started:.1f} s")
