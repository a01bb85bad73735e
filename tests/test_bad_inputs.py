"""A battery of bad inputs: each ends in one line on stderr, a documented exit code, no
traceback, and an output directory left exactly as it was."""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.simulate import SimulationSettings, simulate_log
from excit_cli.excitation.problem import ExcitationSettings, build_problem
from excit_cli.excitation.tlbo import TLBOSettings, solve
from excit_cli.files.outputs import coefficients_yaml
from excit_cli.inputs import resolve_inputs
from tests.bad_inputs import CHECK, IDENTIFY, OPTIMIZE
from tests.bad_inputs_bounds import BOUNDS_CASES
from tests.bad_inputs_early import EARLY_CASES
from tests.bad_inputs_extrema import EXTREMA_CASES
from tests.bad_inputs_io import IO_CASES
from tests.bad_inputs_logs import LOGS_CASES
from tests.bad_inputs_outputs import OUTPUTS_CASES
from tests.bad_inputs_overwrite import OVERWRITE_CASES
from tests.bad_inputs_records import RECORDS_CASES
from tests.bad_inputs_urdf import URDF_CASES
from tests.bad_inputs_verdicts import VERDICTS_CASES
from tests.bad_inputs_yaml import YAML_CASES
from tests.conftest import ROOT

runner = CliRunner()
CASES = (
    OPTIMIZE
    + IDENTIFY
    + CHECK
    + YAML_CASES
    + URDF_CASES
    + OUTPUTS_CASES
    + LOGS_CASES
    + EXTREMA_CASES
    + EARLY_CASES
    + VERDICTS_CASES
    + OVERWRITE_CASES
    + RECORDS_CASES
    + IO_CASES
    + BOUNDS_CASES
)


class Case(NamedTuple):
    """A battery case made ready to run: its argv and message with every placeholder filled."""

    args: list[str]
    message: str
    out: Path


def good_inputs(folder: Path) -> dict[str, str]:
    """A valid coefficients file and a 3-period log of it at 250 Hz (file name -> text)."""
    from excit_cli.dynamics.drives import DriveValues

    robot, limits = resolve_inputs("co605", None, None)
    coeffs = solve(
        build_problem(robot, limits, ExcitationSettings()), TLBOSettings(2, 1), seed=0
    ).coefficients
    log = folder / "log.csv"
    simulate_log(robot, coeffs, DriveValues.zeros(6), SimulationSettings(rate=250, periods=3), log)
    return {"c.yaml": coefficients_yaml(coeffs, limits), "log.csv": log.read_text()}


def prepare_case(
    folder: Path, good: dict[str, str], files: dict[str, Any], argv: list[str], message: str
) -> Case:
    """Write a case's input files into ``folder/in`` and an earlier run's file into ``folder/out``.

    Placeholders: {tmp} the inputs folder, {root} the repository, {out} the output folder.
    """
    scratch = folder / "in"
    scratch.mkdir()
    for name, text in good.items():
        (scratch / name).write_text(text)
    for name, content in files.items():
        if isinstance(content, tuple):  # (a good file's name, an edit): made from that file
            source, edit = content
            text = edit(good[source])
        else:
            text = content(good.get(name, "")) if callable(content) else content
        (scratch / name).write_text(text.replace("{root}", str(ROOT)))
    out = folder / "out"
    out.mkdir()
    (out / "previous-run.txt").write_text("keep me")

    def fill(text: str) -> str:
        return (
            text.replace("{tmp}", str(scratch))
            .replace("{root}", str(ROOT))
            .replace("{out}", str(out))
        )

    args = [fill(a) for a in argv]
    if args[0] in ("optimize", "identify") and "--out" not in args:
        args += ["--out", str(out)]
    return Case(args, fill(message), out)


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> dict[str, str]:
    return good_inputs(tmp_path_factory.mktemp("good"))


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def test_the_battery_has_at_least_30_distinct_cases():
    """Issue 6 asks for 30 or more distinct bad inputs across the commands."""
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids)) >= 30
    assert {c[2][0] for c in CASES} >= {"optimize", "identify", "check", "simulate"}


@pytest.mark.parametrize(("case", "files", "argv", "message"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_gives_one_line_exit_2_and_leaves_the_output_as_it_was(
    tmp_path, good, case, files, argv, message
):
    """The exact message, on one line, exit code 2, no traceback, nothing written (over the
    inputs either)."""
    ready = prepare_case(tmp_path, good, files, argv, message)
    before, inputs = _snapshot(ready.out), _snapshot(tmp_path / "in")
    result = runner.invoke(app, ready.args, catch_exceptions=False)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert result.stderr.strip() == ready.message
    assert "\n" not in result.stderr.strip() and "Traceback" not in result.stderr
    assert _snapshot(ready.out) == before
    assert _snapshot(tmp_path / "in") == inputs
