"""Inputs that are not regular files (issue 26, item 11): a FIFO as a limits or cell YAML, a
log, a bag's .db3 or .mcap (lone or in its folder), a URDF or a trajectory CSV, and a device,
are refused in one line before anything opens them (opening a FIFO waits for a writer)."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from tests.test_bad_inputs import good_inputs

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]
BODY = str(ROOT / "configs" / "co605_body.yaml")
WAIT = 60.0  # [s] far above a refusal (about a second): past it the command hangs
FIFO = "is a FIFO (named pipe), not a regular file; excit reads its inputs from regular files "
REST = "only (reading this could wait forever)"


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("good")
    for name, text in good_inputs(folder).items():
        (folder / name).write_text(text)
    return folder


def _bag_folder(folder: Path) -> Path:
    """A rosbag2 folder whose storage file is a FIFO."""
    bag = folder / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {version: 8}\n")
    os.mkfifo(bag / "bag_0.db3")
    return bag / "bag_0.db3"


CASES = [
    ("limits", "l.yaml", ["check", "{good}/c.yaml", "--limits", "{fifo}"]),
    ("cell-config", "cell.yaml", ["check", "{good}/c.yaml", "--config", "{fifo}"]),
    ("log", "log.csv", ["identify", "{fifo}", "--coefficients", "{good}/c.yaml"]),
    ("lone-db3", "run.db3", ["identify", "{fifo}", "--coefficients", "{good}/c.yaml"]),
    ("lone-mcap", "run.mcap", ["identify", "{fifo}", "--coefficients", "{good}/c.yaml"]),
    ("bag-folder", None, ["identify", "{tmp}/bag", "--coefficients", "{good}/c.yaml"]),
    ("urdf", "r.urdf", ["optimize", "--urdf", "{fifo}", "--limits", BODY]),
    ("trajectory-csv", "t.csv", ["check", "{fifo}", "--limits", BODY]),
]


def _invoke(args: list[str]):
    """The command's result, or None if it is still running after WAIT seconds."""
    done: list = []
    worker = threading.Thread(target=lambda: done.append(runner.invoke(app, args)), daemon=True)
    worker.start()
    worker.join(WAIT)
    return done[0] if done else None


@pytest.mark.parametrize(("case", "name", "argv"), CASES, ids=[c[0] for c in CASES])
def test_a_fifo_input_is_refused_in_one_line_without_waiting(tmp_path, good, case, name, argv):
    """Exit 2, the path and what it is, nothing written to the output folder."""
    if name is None:
        fifo = _bag_folder(tmp_path)
    else:
        fifo = tmp_path / name
        os.mkfifo(fifo)
    out = tmp_path / "out"
    args = [a.format(good=good, fifo=fifo, tmp=tmp_path) for a in argv]
    args += ["--out", str(out)] if args[0] in ("identify", "optimize") else []
    result = _invoke(args)
    assert result is not None, f"{case}: still waiting on the FIFO after {WAIT} s"
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert result.stderr.strip() == f"error: {fifo}: {FIFO}{REST}"
    assert not out.exists()


def test_a_device_as_limits_is_refused_naming_what_it_is(good):
    """/dev/null reads as an empty file and /dev/zero never ends: neither is a limits file."""
    result = _invoke(["check", str(good / "c.yaml"), "--limits", os.devnull])
    assert result is not None
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        f"error: {os.devnull}: is a character device, not a regular file; excit reads its "
        f"inputs from regular files {REST}"
    )
