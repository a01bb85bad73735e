"""An output never goes over an input, however the path reaches it (issue 26, item 7)."""

from __future__ import annotations

import os

import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from tests.bad_inputs_overwrite import NEVER

runner = CliRunner()


@pytest.mark.parametrize("link", [os.symlink, os.link], ids=["symlink", "hard-link"])
def test_export_refuses_a_link_to_its_coefficients_and_leaves_them(tmp_path, link):
    """--out a symbolic or hard link to the coefficients file: exit 2, the file unchanged."""
    coefficients = tmp_path / "c.yaml"
    coefficients.write_text("schema: excit.coefficients/1\n")
    alias = tmp_path / "alias.yaml"
    link(coefficients, alias)
    args = ["export", str(coefficients), "--format", "ros2-yaml", "--robot", "co605"]
    result = runner.invoke(app, [*args, "--out", str(alias)])
    assert (result.exit_code, result.stderr.strip()) == (
        2,
        f"error: --out {alias} is the input {coefficients} (COEFFICIENTS); {NEVER}",
    )
    assert coefficients.read_text() == "schema: excit.coefficients/1\n"


def test_export_still_writes_a_new_file_beside_an_optimize_run(tmp_path):
    """A name outside the optimize set, in its folder: written; the set is left alone."""
    out = tmp_path / "run"
    optimize = ["optimize", "--population", "2", "--iterations", "0", "--no-plots"]
    assert runner.invoke(app, [*optimize, "--out", str(out)]).exit_code == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    args = ["export", str(out / "coefficients.yaml"), "--format", "ros2-yaml"]
    result = runner.invoke(app, [*args, "--out", str(out / "t.yaml")])
    assert result.exit_code == 0, result.output
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.name != "t.yaml"} == before
