"""Issue 26, items 12 and 13, beyond the one-line battery: what a process meets (a URDF too
large to read, MPLBACKEND, a Ctrl-C while importing), numbers that cannot overflow a URScript
line, and a simulated log that overflows refused before a line of it is written."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.simulate import SimulationSettings, simulate_log
from excit_cli.dynamics.drives import DriveValues
from excit_cli.dynamics.robot import MAX_URDF_BYTES
from excit_cli.errors import ConfigError, SettingsError
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.formats.urscript import MAX_LINE, number
from excit_cli.inputs import resolve_inputs
from excit_cli.yamlio import parse_yaml
from tests.conftest import ROOT

runner = CliRunner()
LIMITS = str(ROOT / "configs" / "co605_body.yaml")


def _coefficients(folder: Path, joint6: str | None = None) -> Path:
    """A feasible co605 trajectory (Algorithm 1 on a seeded vector); joint6's entry replaced
    by ``joint6`` if given."""
    robot, limits = resolve_inputs("co605", None, None)
    problem = build_problem(robot, limits, ExcitationSettings())
    coeffs = problem.decode(
        problem.correct(np.random.default_rng(3).uniform(-3, 3, problem.n_vars))
    )
    text = coefficients_yaml(coeffs, limits)
    if joint6 is not None:
        text = text[: text.index("  joint6:")] + f"  joint6: {joint6}\n"
    path = folder / "c.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("digits", [308, 309])
def test_a_yaml_integer_is_read_within_the_float_range_and_refused_past_it(digits):
    """10^307 (308 digits) is a float; 10^308 too, 2 x 10^308 (309 digits) is not."""
    text = f"x: {'1' if digits == 308 else '2'}{'0' * (digits - 1)}"
    if digits == 308:
        assert float(parse_yaml(text, "f")["x"]) == 1e307
        return
    with pytest.raises(ConfigError) as refused:
        parse_yaml(text, "f")
    assert refused.value.message == (
        "f: YAML refused at line 1, column 4: an integer of 309 digits is out of range (numbers "
        "excit reads are at most 1.798e+308 in size)"
    )


def test_a_urdf_larger_than_the_reader_limit_is_refused_before_it_is_read(tmp_path):
    """A sparse file one byte past the limit: refused from its size (it was read whole)."""
    urdf = tmp_path / "big.urdf"
    with urdf.open("wb") as f:
        f.truncate(MAX_URDF_BYTES + 1)
    result = runner.invoke(
        app, ["check", str(_coefficients(tmp_path)), "--urdf", str(urdf), "--limits", LIMITS]
    )
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        f"error: {urdf}: the file is 32 MiB, larger than 32 MiB, the limit of excit's URDF "
        "reader (a robot's URDF without meshes is kilobytes)"
    )


@pytest.mark.parametrize(
    "value",
    [
        1.2e-27,
        -4.9e-324,
        9.99e-13,
        -1.0000000000000002e-12,
        1e-12 + 5e-28,
        123456.78901234567,
        -999999.9999999999,
    ],
)
def test_a_urscript_number_is_at_most_31_characters_and_reads_back(value):
    """Below 1e-12 it is 0 (a picometre); else exact, within the 1e6 the inputs allow."""
    text = number(value)
    assert len(text) <= 31 and "e" not in text
    assert float(text) == (0.0 if abs(value) < 1e-12 else value)


def test_a_pose_component_of_1e_27_writes_every_urscript_line_within_the_limit(tmp_path):
    """A joint held at 1.2e-27 rad and a start pose of -1.2e-27 deg on it: the approach's
    line held two 45-digit numbers (an internal error, exit 1)."""
    coefficients = _coefficients(tmp_path, "{fixed: 1.2e-27}")
    out = tmp_path / "p.script"
    result = runner.invoke(
        app,
        [
            "export",
            str(coefficients),
            "--robot",
            "co605",
            "--limits",
            LIMITS,
            "--format",
            "urscript",
            "--out",
            str(out),
            "--from-pose",
            "0,-90,0,0,0,-1.2e-27",
        ],
    )
    assert result.exit_code == 0, result.stderr
    lines = out.read_text().splitlines()
    assert max(len(line) for line in lines) <= MAX_LINE
    assert "    q5 = 0.0 + 0.0 * s" in lines


def test_a_simulated_log_that_overflows_is_refused_and_nothing_is_written(tmp_path, co605):
    """Drives given in code (no file to bound them) with a viscous friction of 1e308: the
    torques are infinite; refused before the log's first line, no file left."""
    robot, _ = co605
    coefficients = _coefficients(tmp_path)
    from excit_cli.files.outputs import read_coefficients

    coeffs = read_coefficients(coefficients, robot.joint_names)
    drives = DriveValues.zeros(6)
    drives = DriveValues(drives.armature, np.full(6, 1e308), drives.coulomb)
    out = tmp_path / "log" / "s.csv"
    with pytest.raises(SettingsError) as refused:
        simulate_log(robot, coeffs, drives, SimulationSettings(rate=100, periods=1), out)
    assert refused.value.message == (
        "the simulated tau_joint1 is not finite at t = 0 s (it overflows): the payload, drives "
        "or trajectory are too large for this robot; nothing was written"
    )
    assert not (tmp_path / "log").exists()


def _excit(
    tmp_path: Path, *args: str, prelude: str = "", **env: str
) -> subprocess.CompletedProcess:
    code = f"{prelude}import sys\nsys.argv = ['excit', *{list(args)!r}]\n"
    code += "from excit_cli.__main__ import main\nmain()\n"
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env=os.environ | env,
    )


def test_an_unknown_mplbackend_still_draws_the_pngs(tmp_path):
    """MPLBACKEND=nonexistent (a shell's setting for windows) failed matplotlib's import."""
    done = _excit(
        tmp_path,
        "optimize",
        "--robot",
        "scara4",
        "--population",
        "2",
        "--iterations",
        "1",
        "--out",
        "o",
        MPLBACKEND="nonexistent",
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert sorted(p.name for p in (tmp_path / "o").glob("*.png")) == [
        "convergence.png",
        "trajectory.png",
    ]


# A SIGINT to the process itself at the import of typer (well inside the command line's
# imports, before its handlers): Python raises KeyboardInterrupt in the importing frame.
AT_IMPORT = """import os, signal, sys
class _Interrupt:
    def find_spec(self, name, path=None, target=None):
        if name == "typer":
            os.kill(os.getpid(), signal.SIGINT)
        return None
sys.meta_path.insert(0, _Interrupt())
"""


def test_a_ctrl_c_during_the_imports_is_one_line_and_exit_130(tmp_path):
    done = _excit(tmp_path, "robots", prelude=AT_IMPORT)
    assert done.returncode == 130
    assert done.stderr == "excit: interrupted while starting; nothing was written\n"
