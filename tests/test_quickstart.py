"""The README's quick start, run verbatim in order in an empty folder outside the repository."""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from excit_cli.cli.app import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def quickstart_commands() -> list[list[str]]:
    """The commands of the block between the README's quickstart markers, as argv lists."""
    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- quickstart -->\n", 1)[1].split("<!-- /quickstart -->", 1)[0]
    lines = block.strip().splitlines()
    assert lines[0] == "```sh" and lines[-1] == "```"
    joined = "\n".join(lines[1:-1]).replace("\\\n", " ")
    return [shlex.split(line, comments=True) for line in joined.splitlines() if line.strip()]


def test_the_quick_start_block_is_only_excit_commands():
    """Every line is an excit call (so running each through the app is running the block)."""
    commands = quickstart_commands()
    assert len(commands) == 6
    assert all(argv[0] == "excit" for argv in commands)


@pytest.mark.slow  # every command of the quick start, end to end: CI's profile
def test_the_readme_quick_start_runs_in_order_and_identifies_the_payload(tmp_path, monkeypatch):
    """Each command exits 0 in an empty folder; the payload is found: 2 kg and com z 50 mm, each
    within 3 of its std, the std below 2 % and 5 mm (the difference fit's offset-difference
    columns, on by default, widen them over this small motion: docs/design.md)."""
    assert ROOT not in tmp_path.parents
    monkeypatch.chdir(tmp_path)
    for argv in quickstart_commands():
        result = runner.invoke(app, argv[1:])
        assert result.exit_code == 0, (argv, result.output)
    found = yaml.safe_load((tmp_path / "payload-id" / "parameters.yaml").read_text())
    mass, com = found["mass"], found["com"]
    assert abs(mass["value"] - 2.0) < 3 * mass["std"] < 0.06  # [kg]
    assert abs(com["value"][2] - 0.05) < 3 * com["std"][2] < 0.015  # [m]
