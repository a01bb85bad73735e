"""Progress bars: on a terminal only, never with --json or when piped."""

from __future__ import annotations

import io

from rich.console import Console
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.cli.views import stage_progress, tlbo_progress

runner = CliRunner()


def _console(terminal: bool) -> tuple[Console, io.StringIO]:
    buffer = io.StringIO()
    return Console(file=buffer, force_terminal=terminal, width=80), buffer


def test_identify_steps_show_on_a_terminal_with_their_names():
    """Each step's name and the step count are drawn while the run goes."""
    console, buffer = _console(terminal=True)
    with stage_progress(console, 3, shown=True) as step:
        for name in ("reading loaded.csv", "solving (lmi)", "writing"):
            step(name)
            console.file.flush()
    text = buffer.getvalue()
    assert "identify" in text and "reading loaded.csv" in text and "2/3" in text


def test_no_progress_is_drawn_when_piped_or_with_json():
    """A console that is not a terminal, or shown=False (--json), gets nothing."""
    for terminal, shown in ((False, True), (True, False)):
        console, buffer = _console(terminal)
        with stage_progress(console, 2, shown) as step:
            step("reading a.csv")
        with tlbo_progress(console, shown=shown) as advance:
            advance(1, 4, "best cond 12.5")
        assert buffer.getvalue() == ""


def test_optimize_with_json_writes_only_the_report_and_no_progress(tmp_path):
    """stdout is the JSON document, stderr is empty."""
    args = ["optimize", "--population", "2", "--iterations", "1", "--json", "--no-plots"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("{") and result.stderr == ""
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "coefficients.yaml",
        "margins.csv",
        "report.json",
        "trajectory.csv",
    ]
