"""Bad inputs refused before the work, proved without timing: a call-through spy on the
expensive step (the torques of a simulation, the reading of a log) counts no call for the bad
input, and the fault-free run beside it, the same command without the fault, reaches it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands import export as export_module
from excit_cli.commands import identify_inputs
from excit_cli.commands import simulate as simulate_module
from excit_cli.commands.simulate import SimulateRequest, SimulationSettings, run_simulate
from tests.test_bad_inputs import good_inputs

runner = CliRunner()
RATE = ["--rate", "250"]
SOLVE = ["--estimator", "ols", "--no-plots"]  # the quickest full identification


class Spy:
    """Calls the real function and counts the calls (no numerics replaced)."""

    def __init__(self, real: Any) -> None:
        self.real, self.calls = real, 0

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        self.calls += 1
        return self.real(*args, **kwargs)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """c.yaml (co605 body run), log.csv (3 periods at 250 Hz), unloaded.csv and loaded.csv
    (4 periods at 250 Hz, without and with a 2 kg payload)."""
    folder = tmp_path_factory.mktemp("early")
    (folder / "c.yaml").write_text(good_inputs(folder)["c.yaml"])
    loaded = ["--payload-mass", "2", "--payload-com", "0,0,0.05", "--payload-inertia"]
    loaded += ["0.01,0,0,0.01,0,0.01"]
    for name, extra in (("unloaded.csv", []), ("loaded.csv", loaded)):
        result = runner.invoke(app, [*_simulate(folder, name), "--periods", "4", *extra])
        assert result.exit_code == 0, result.stderr
    (folder / "file.txt").write_text("in the way")
    return folder


def _simulate(folder: Path, out: str) -> list[str]:
    """``excit simulate`` of c.yaml at 250 Hz into ``folder/out``."""
    return ["simulate", "--coefficients", f"{folder}/c.yaml", "--out", f"{folder}/{out}", *RATE]


def _run(argv: list[str], folder: Path) -> Any:
    return runner.invoke(app, [a.replace("{f}", str(folder)) for a in argv])


SIM = ["simulate", "--coefficients", "{f}/c.yaml", "--rate", "250", "--periods", "3"]
SIMULATE_CASES = {  # id: (fault-free argv, bad argv, message); 4500 rows
    "damage-lines": (
        [*SIM, "--out", "{f}/s1.csv", "--damage-lines", "4498"],
        [*SIM, "--out", "{f}/s1.csv", "--damage-lines", "4499"],
        "error: --damage-lines 4499: the log has only 4500 rows",
    ),
    "out-under-a-file": (
        [*SIM, "--out", "{f}/new/s2.csv"],
        [*SIM, "--out", "{f}/file.txt/s2.csv"],
        "error: {f}/file.txt/s2.csv: cannot write the log (Not a directory)",
    ),
    "payload-frame": (
        [*SIM, "--out", "{f}/s3.csv", "--payload-mass", "1", "--payload-frame", "flange"],
        [*SIM, "--out", "{f}/s3.csv", "--payload-mass", "1", "--payload-frame", "tool0"],
        "error: unknown payload frame 'tool0'; valid: base_link, flange, flange_joint, joint1, "
        "joint2, joint3, joint4, joint5, joint6, link1, link2, link3, link4, link5, link6",
    ),
    "velocity-noise": (
        [*SIM, "--out", "{f}/s4.csv", "--velocity-noise", "0.01", "--derivatives"],
        [*SIM, "--out", "{f}/s4.csv", "--velocity-noise", "0.01"],
        "error: --velocity-noise is the noise of the logged qd: add --derivatives or leave it out",
    ),
}


def _refused_before(
    module: Any, step: str, case: tuple[list[str], list[str], str], folder: Path, monkeypatch: Any
) -> None:
    """The bad argv of ``case`` exits 2 with its message, writes nothing and never calls
    ``module.step``; its good argv succeeds and calls it."""
    good, bad, message = case
    spy = Spy(getattr(module, step))
    monkeypatch.setattr(module, step, spy)
    refused = _run(bad, folder)
    assert (refused.exit_code, spy.calls) == (2, 0), refused.stderr
    assert refused.stderr.strip() == message.replace("{f}", str(folder))
    assert not Path(bad[bad.index("--out") + 1].replace("{f}", str(folder))).exists()
    done = _run(good, folder)
    assert done.exit_code == 0, done.stderr
    assert spy.calls >= 1


@pytest.mark.parametrize("case", SIMULATE_CASES, ids=list(SIMULATE_CASES))
def test_simulate_refuses_a_bad_input_before_computing_any_torque(folder, monkeypatch, case):
    """No RNEA call for the bad input, which writes nothing; the fault-free run makes them."""
    _refused_before(simulate_module, "robot_torques", SIMULATE_CASES[case], folder, monkeypatch)


CAL = ["calibrate", "{f}/loaded.csv", "--payload-mass", "2", "--coefficients", "{f}/c.yaml"]
CAL += ["--no-plots"]
ID = ["identify", "{f}/log.csv", "--coefficients", "{f}/c.yaml", *SOLVE]
PAYLOAD = ["identify", "{f}/loaded.csv", "--model", "payload", "--unloaded-log", "{f}/unloaded.csv"]
PAYLOAD += ["--coefficients", "{f}/c.yaml", *SOLVE]
READING_CASES = {  # id: (fault-free argv, bad argv, message)
    "calibrate-payload-frame": (
        [
            *CAL,
            "--unloaded-log",
            "{f}/unloaded.csv",
            "--out",
            "{f}/c1",
            "--payload-frame",
            "joint6",
        ],
        [*CAL, "--unloaded-log", "{f}/unloaded.csv", "--out", "{f}/c1", "--payload-frame", "tool0"],
        "error: unknown payload frame 'tool0'; valid: base_link, flange, flange_joint, joint1, "
        "joint2, joint3, joint4, joint5, joint6, link1, link2, link3, link4, link5, link6",
    ),
    "calibrate-out-under-a-file": (
        [*CAL, "--unloaded-log", "{f}/unloaded.csv", "--out", "{f}/c2"],
        [*CAL, "--unloaded-log", "{f}/unloaded.csv", "--out", "{f}/file.txt/c2"],
        "error: {f}/file.txt/c2: cannot write the output directory (Not a directory)",
    ),
    "calibrate-unloaded-log-missing": (
        [*CAL, "--unloaded-log", "{f}/unloaded.csv", "--out", "{f}/c3"],
        [*CAL, "--unloaded-log", "{f}/empty.csv", "--out", "{f}/c3"],
        "error: {f}/empty.csv: no such file; check the path",
    ),
    "identify-validate-missing": (
        [*ID, "--validate", "{f}/log.csv", "--out", "{f}/i1"],
        [*ID, "--validate", "{f}/other.csv", "--out", "{f}/i1"],
        "error: {f}/other.csv: no such file; check the path",
    ),
    "identify-second-log-missing": (
        [*ID, "{f}/log.csv", "--out", "{f}/i2"],
        [*ID, "{f}/second.csv", "--out", "{f}/i2"],
        "error: {f}/second.csv: no such file; check the path",
    ),
    "identify-start-not-before-end": (
        [*ID, "--start", "0", "--end", "18", "--out", "{f}/i4"],
        [*ID, "--start", "18", "--end", "0", "--out", "{f}/i4"],
        "error: --start 18 s is not before --end 0 s: the window would be empty",
    ),
    "identify-payload-frame": (
        [*PAYLOAD, "--payload-frame", "joint6", "--out", "{f}/i3"],
        [*PAYLOAD, "--payload-frame", "tool0", "--out", "{f}/i3"],
        "error: unknown payload frame 'tool0'; valid: base_link, flange, flange_joint, joint1, "
        "joint2, joint3, joint4, joint5, joint6, link1, link2, link3, link4, link5, link6",
    ),
}


@pytest.mark.parametrize("case", READING_CASES, ids=list(READING_CASES))
def test_calibrate_and_identify_refuse_a_bad_input_before_reading_any_log(
    folder, monkeypatch, case
):
    """No log is read for the bad input, no folder is made; the fault-free run reads them."""
    _refused_before(identify_inputs, "read_log", READING_CASES[case], folder, monkeypatch)


def test_export_refuses_a_folder_it_cannot_write_before_sampling(folder, monkeypatch, tmp_path):
    """A file in the way of --out: no playback is sampled; the fault-free export samples one."""
    spy = Spy(export_module.build_playback)
    monkeypatch.setattr(export_module, "build_playback", spy)
    argv = ["export", "{f}/c.yaml", "--format", "urscript", "--out"]
    refused = _run([*argv, "{f}/file.txt/x.script"], folder)
    assert (refused.exit_code, spy.calls) == (2, 0), refused.stderr
    assert refused.stderr.strip() == (
        f"error: {folder}/file.txt: cannot write the output directory (File exists)"
    )
    done = _run([*argv, f"{tmp_path}/new/x.script"], folder)
    assert (done.exit_code, spy.calls) == (0, 1), done.stderr


def test_an_export_size_refused_after_the_claim_leaves_no_folder(folder, tmp_path):
    """--output-period 1e-9 with --out new/a/x.yaml: exit 2 and the claimed folders removed."""
    out = tmp_path / "new" / "a" / "x.yaml"
    argv = ["export", "{f}/c.yaml", "--format", "ros2-yaml", "--output-period", "1e-9"]
    result = _run([*argv, "--out", str(out)], folder)
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: --output-period 1e-09 s over 1 cycle(s) of 6 s gives 6000000000 rows of the "
        "exported trajectory; the limit is 10000000 rows"
    )
    assert list(tmp_path.iterdir()) == []


def test_a_bad_simulate_input_makes_no_parent_folders(folder, tmp_path):
    """--out new/a/b/s.csv with too many --damage-lines: exit 2 and no folder made."""
    out = tmp_path / "new" / "a" / "b" / "s.csv"
    result = _run([*SIM, "--damage-lines", "5000", "--out", str(out)], folder)
    assert result.exit_code == 2
    assert result.stderr.strip() == "error: --damage-lines 5000: the log has only 4500 rows"
    assert not (tmp_path / "new").exists()


def test_an_interrupted_simulation_removes_its_temporary_file_and_the_folders_it_made(
    folder, tmp_path, monkeypatch
):
    """Ctrl-C at the first torque (the folder made, the work started): nothing is left."""

    def interrupted(*args: Any, **kwargs: Any) -> Any:
        raise KeyboardInterrupt

    monkeypatch.setattr(simulate_module, "robot_torques", interrupted)
    out = tmp_path / "new" / "a" / "s.csv"
    request = SimulateRequest(
        folder / "c.yaml", out, robot="co605", settings=SimulationSettings(rate=250, periods=3)
    )
    with pytest.raises(KeyboardInterrupt):
        run_simulate(request)
    assert list(tmp_path.iterdir()) == []


def test_check_refuses_a_csv_that_is_not_utf8_in_one_line(tmp_path):
    """Binary bytes where a trajectory CSV should be: exit 2, one line, no traceback."""
    path = tmp_path / "bin.csv"
    path.write_bytes(b"t,q_joint1\n\xff\xfe\x00binary\n")
    result = runner.invoke(app, ["check", str(path), "--robot", "co605"])
    assert (result.exit_code, result.stderr) == (
        2,
        f"error: {path}: cannot read the file (not UTF-8 text: invalid start byte); give a "
        "UTF-8 CSV file\n",
    )
