"""Every command's --help at 80 columns: units kept, flags shown as flags, no phantom options."""

from __future__ import annotations

import re

import pytest
import typer
from typer.testing import CliRunner

from excit_cli.cli.app import app

runner = CliRunner()
COMMANDS = typer.main.get_command(app).commands  # type: ignore[attr-defined]


def _help(name: str) -> str:
    result = runner.invoke(app, [name, "--help"], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.output
    return result.output


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_keeps_every_unit_its_options_are_written_with(name):
    """Each `[unit]` of an option's help source appears in the help, even when wrapped."""
    text = " ".join(_help(name).split())
    for param in COMMANDS[name].params:
        for unit in re.findall(r"\[[^\]]+\]", getattr(param, "help", None) or ""):
            assert unit in text, (param.name, unit)


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_shows_flags_as_flags_and_fits_80_columns(name):
    """No `<bool>` metavar (a flag takes no value) and no line beyond 80 characters."""
    text = _help(name)
    assert "<bool>" not in text
    assert max(len(line) for line in text.splitlines()) <= 80


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_mentions_limits_only_where_the_command_has_it(name):
    """`--limits` is named in a command's help only when the command takes --limits."""
    has_limits = any("--limits" in p.opts for p in COMMANDS[name].params)
    assert ("--limits" in _help(name)) == has_limits


def test_the_period_help_reads_with_its_unit():
    """`optimize --help` says `Trajectory period T_f [s].`, the text rich markup used to eat."""
    assert "Trajectory period T_f [s]." in _help("optimize")
    assert "Position noise std [rad or m] (0 to 1)." in " ".join(_help("simulate").split())


def test_the_command_list_shows_every_summary_whole_at_80_columns():
    """`excit --help` lists each command with its one-line summary, none cut to `...`."""
    result = runner.invoke(app, ["--help"], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.output
    commands = result.output[result.output.index("Commands:") :]
    assert "..." not in commands and len(commands.splitlines()) == 1 + len(COMMANDS)
    assert "  check      Check a trajectory's margins against limits (exit 3 if missed).\n" in (
        commands
    )
