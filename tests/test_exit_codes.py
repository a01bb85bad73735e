"""The command line ends with each error's own exit code; programming errors keep their
traceback and exit 1."""

from __future__ import annotations

import sys

import pytest

from excit_cli.cli import app as cli
from excit_cli.errors import EXIT_INTERNAL, ExcitError
from excit_cli.files import resources


class _BugError(ExcitError):
    exit_code = EXIT_INTERNAL


class _GateError(ExcitError):
    exit_code = 3


@pytest.fixture(autouse=True)
def _keep_sigterm(monkeypatch):
    """main() installs SIGINT and SIGTERM handlers; the test process keeps its own."""
    monkeypatch.setattr(cli.signals_held, "install", lambda: None)


def _raise(exc: ExcitError):
    def raising(*args, **kwargs):
        raise exc

    return raising


def test_an_internal_error_in_a_command_is_raised_with_its_traceback(monkeypatch):
    """An ExcitError whose exit code is 1 inside a command is re-raised, not one line."""
    monkeypatch.setattr(resources, "list_robots", _raise(_BugError("a bug")))
    monkeypatch.setattr(sys, "argv", ["excit", "robots"])
    with pytest.raises(_BugError, match="a bug"):
        cli.main()


def test_an_error_in_a_command_exits_with_its_own_code(monkeypatch, capsys):
    """An ExcitError inside a command ends in one line and its own exit code."""
    monkeypatch.setattr(resources, "list_robots", _raise(_GateError("gate")))
    monkeypatch.setattr(sys, "argv", ["excit", "robots"])
    with pytest.raises(SystemExit) as exit_info:
        cli.main()
    assert exit_info.value.code == 3
    assert capsys.readouterr().err.strip() == "error: gate"


def test_an_error_outside_a_command_exits_with_its_own_code(monkeypatch, capsys):
    """main's fallback uses the error's exit code, not always 2."""
    monkeypatch.setattr(cli, "app", _raise(_GateError("outside")))
    with pytest.raises(SystemExit) as exit_info:
        cli.main()
    assert exit_info.value.code == 3
    assert capsys.readouterr().err.strip() == "error: outside"


def test_an_internal_error_outside_a_command_is_raised(monkeypatch):
    """main's fallback re-raises an ExcitError whose exit code is 1."""
    monkeypatch.setattr(cli, "app", _raise(_BugError("outside bug")))
    with pytest.raises(_BugError, match="outside bug"):
        cli.main()
