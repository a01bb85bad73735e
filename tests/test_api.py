"""The library API: the manual's example run as written, the CLI as a client of the same calls."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

import excit_cli
from excit_cli.cli.app import app
from excit_cli.cli.reading import OPTIONS as READING_OPTIONS
from excit_cli.cli.reading import reading_options

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def api_example() -> str:
    """The code of the block between the manual's python-api markers."""
    text = (ROOT / "docs" / "python-api.md").read_text()
    block = text.split("<!-- python-api -->\n", 1)[1].split("<!-- /python-api -->", 1)[0]
    lines = block.strip().splitlines()
    assert lines[0] == "```python" and lines[-1] == "```"
    return "\n".join(lines[1:-1]) + "\n"


def test_the_manual_example_runs_optimize_simulate_identify_down_to_the_noise_floor(
    tmp_path, monkeypatch
):
    """Run as written in an empty folder, each call's files are on disk as its outcome lists
    them, and the identified model leaves the simulated noise: eps_r within 15 % of the noise
    floor ||noise|| / ||tau||."""
    monkeypatch.chdir(tmp_path)
    names: dict[str, object] = {}
    exec(compile(api_example(), "docs/python-api.md", "exec"), names)
    run, log, found = names["run"], names["log"], names["found"]
    assert isinstance(run, excit_cli.OptimizeOutcome) and run.result.feasible
    assert isinstance(log, excit_cli.SimulateOutcome)
    assert isinstance(found, excit_cli.IdentifyOutcome) and found.body is not None
    for path in [*run.files, log.path, *found.files]:
        assert (tmp_path / path).is_file(), path
    assert abs(found.scores.every_sample.eps_r - log.noise_floor) < 0.15 * log.noise_floor


def test_import_excit_cli_loads_no_command_until_a_name_is_used():
    """``import excit_cli`` (as the CLI's start-up does) imports neither numpy nor a command
    module; the first use of a name loads its module."""
    code = (
        "import sys, excit_cli\n"
        "print(sorted(m for m in sys.modules if m == 'numpy' or m.startswith('excit_cli.')))\n"
        "excit_cli.CheckRequest\n"
        "print('excit_cli.commands.check' in sys.modules)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True
    ).stdout.splitlines()
    assert out == ["[]", "True"]


def test_every_public_name_loads_and_is_listed_by_dir():
    """Each name of ``__all__`` resolves (a misspelt module path would raise here), and
    ``dir(excit_cli)`` shows them; an unknown name is an AttributeError."""
    for name in excit_cli.__all__:
        assert getattr(excit_cli, name) is not None, name
    assert set(excit_cli.__all__) <= set(dir(excit_cli))
    with pytest.raises(AttributeError, match="'optimise'"):
        _ = excit_cli.optimise


def test_check_through_the_api_gives_the_document_of_check_json(tmp_path):
    """The CLI is a client of the API: ``excit check --json`` prints ``CheckOutcome.document()``
    of the same request (the CLI takes the robot from the run record, the API from the request)."""
    search = excit_cli.search_settings("tlbo", 2, 1, None, 3.0)
    request = excit_cli.OptimizeRequest(
        robot="scara4", out=tmp_path / "run", search=search, plots=False
    )
    coefficients = excit_cli.optimize(request).files[1]
    assert coefficients.name == "coefficients.yaml"
    checked = excit_cli.check(excit_cli.CheckRequest(coefficients, robot="scara4"))
    result = runner.invoke(app, ["check", str(coefficients), "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout) == checked.document()
    assert checked.ok


def test_report_json_is_the_optimize_outcome_document(tmp_path):
    """report.json (written once, at the end) is ``OptimizeOutcome.document()``, serialised from
    the outcome's typed fields: its moves and dry run are the ``run`` records."""
    search = excit_cli.search_settings("tlbo", 2, 1, None, 3.0)
    request = excit_cli.OptimizeRequest(
        robot="scara4", out=tmp_path / "run", search=search, plots=False,
        from_pose="10,20,-0.1,0", dry_run_scale=2.0,
    )  # fmt: skip
    outcome = excit_cli.optimize(request)
    report = json.loads((tmp_path / "run" / "report.json").read_text())
    assert report == json.loads(json.dumps(outcome.document()))
    assert report["dry_run"] == outcome.run.dry_run._asdict()
    assert report["approach"]["duration_s"] == outcome.run.approach.duration_s


REQUEST_TYPES = {
    cls.__name__: cls
    for cls in (
        excit_cli.OptimizeRequest,
        excit_cli.ExcitationSettings,
        excit_cli.SimulateRequest,
        excit_cli.SimulationSettings,
        excit_cli.FieldSettings,
        excit_cli.IdentifyRequest,
        excit_cli.CalibrateRequest,
        excit_cli.ReadingOptions,
        excit_cli.CheckRequest,
        excit_cli.ExportRequest,
        excit_cli.BenchmarkRequest,
    )
}


def _request_calls(function) -> list[ast.Call]:
    """The calls of request types in a command function's body."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(function)))
    return [
        node
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in REQUEST_TYPES
    ]


def test_every_option_that_names_a_request_field_is_passed_to_it_by_name():
    """A command builds its requests explicitly: every value by keyword, each option that is
    a field of a request it builds given to that field, and an option (or its settled value,
    ``got["name"]``) only to the field of its own name. An option added to a command and to its
    request but not passed between them fails here instead of leaving the field at its default
    (one renamed on one side only fails ruff and mypy: its old name is undefined)."""
    commands = [
        (c.callback, set(inspect.signature(c.callback).parameters)) for c in app.registered_commands
    ]
    # the reading options of identify and calibrate, built in one place from their values
    commands.append((reading_options, set(READING_OPTIONS)))
    checked = 0
    for command, options in commands:
        for call in _request_calls(command):
            name = call.func.id
            where = f"{command.__name__}: {name}"
            assert not call.args, f"{where} takes positional values"
            passed = {k.arg for k in call.keywords}
            fields = {f.name for f in dataclasses.fields(REQUEST_TYPES[name])}
            assert (fields & options) - passed == set(), where
            for keyword in call.keywords:
                value = keyword.value
                if isinstance(value, ast.Subscript) and isinstance(value.slice, ast.Constant):
                    assert value.slice.value == keyword.arg, (where, keyword.arg)
                elif isinstance(value, ast.Name) and value.id in options:
                    assert value.id == keyword.arg, (where, keyword.arg)
            checked += 1
    # optimize 2, simulate 3, identify, calibrate, the reading options, check, export, benchmark
    assert checked == 11


class Told:
    """Every event of a run, in order: a plain class, no base (any object with the three
    methods of ``excit_cli.Events`` will do)."""

    def __init__(self) -> None:
        self.warned: list[str] = []
        self.stages: list[str] = []
        self.done: list[tuple[int, int]] = []

    def warning(self, text: str) -> None:
        self.warned.append(text)

    def stage(self, name: str) -> None:
        self.stages.append(name)

    def progress(self, done: int, total: int, detail: str) -> None:
        self.done.append((done, total))


def test_events_passed_through_the_api_are_told_each_warning_once_each_stage_and_the_progress(
    tmp_path,
):
    """scara4 with link2's inertia made inconsistent (a URDF warning) through optimize (2 x 3
    evaluations), simulate and identify: each call's events get its warnings exactly once and
    in the outcome's order, identify's its three stages, optimize's every evaluation."""
    urdf = tmp_path / "scara4.urdf"
    inertia = 'ixx="0.0101667" ixy="0.0003" ixz="-0.001" iyy="0.0726667" iyz="0" izz="0.0708333"'
    text = (ROOT / "robots" / "scara4.urdf").read_text()
    urdf.write_text(
        text.replace(inertia, 'ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"')
    )
    limits, run = ROOT / "configs" / "scara4_body.yaml", tmp_path / "run"
    search = excit_cli.search_settings("tlbo", 2, 1, None, 3.0)
    request = excit_cli.OptimizeRequest(
        urdf=urdf, limits=limits, out=run, search=search, plots=False
    )
    told = {name: Told() for name in ("optimize", "simulate", "identify")}
    warnings = excit_cli.optimize(request, told["optimize"]).warnings
    settings = excit_cli.SimulationSettings(rate=125.0, periods=3, torque_noise=0.01, seed=1)
    log = excit_cli.simulate(
        excit_cli.SimulateRequest(
            run / "coefficients.yaml", tmp_path / "log.csv", urdf=urdf, settings=settings
        ),
        told["simulate"],
    )
    found = excit_cli.identify(
        excit_cli.IdentifyRequest(
            logs=(log.path,),
            setup=excit_cli.RunSetup(
                urdf=urdf, coefficients=run / "coefficients.yaml", plots=False
            ),
            out=tmp_path / "identified",
        ),
        told["identify"],
    )  # fmt: skip
    urdf_warnings = list(warnings.urdf)
    assert (
        len(urdf_warnings) == 1 and "link 'link2' has a physically inconsistent" in urdf_warnings[0]
    )
    assert told["optimize"].warned == [
        *urdf_warnings, *warnings.limits, *warnings.peak_torque, *warnings.cond,
    ]  # fmt: skip
    assert told["optimize"].done == [(k, 6) for k in range(1, 7)]
    assert told["simulate"].warned == urdf_warnings
    assert told["identify"].warned == [*found.inputs.urdf_warnings, *found.warnings]
    assert told["identify"].warned.count(urdf_warnings[0]) == 1
    assert told["identify"].stages == ["reading log.csv", "solving (lmi)", "writing"]


def test_the_api_reference_documents_every_public_name():
    """docs/api.md has a ``::: excit_cli.NAME`` block for each name of ``__all__``."""
    import re

    documented = re.findall(r"^::: excit_cli\.(\w+)$", (ROOT / "docs" / "api.md").read_text(), re.M)
    assert set(excit_cli.__all__) - {"__version__"} <= set(documented)
