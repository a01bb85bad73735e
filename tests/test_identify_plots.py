"""identify's figures: decimated for display without losing extremes, drawn by the plot
process from plain arrays, and the output folder claimed before the work."""

from __future__ import annotations

import fcntl
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from excit_cli.cli.app import app
from excit_cli.commands.identify import IdentifyRequest, run_identify
from excit_cli.commands.reading import ReadingOptions, RunSetup
from excit_cli.commands.simulate import Payload
from excit_cli.errors import OutputError
from excit_cli.events import Events
from excit_cli.plots.identify import (
    COLUMNS,
    decade_label,
    display_envelope,
    plot_identify_torques,
    torques_job,
    warm_up,
)
from excit_cli.plots.process import PlotJob, PlotProcess, draw_here
from tests.field_logs import NOMINAL, FieldRun, field_log

runner = CliRunner()
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_the_display_envelope_keeps_every_bins_min_and_max_in_their_order():
    """30,000 noisy samples become 2 per bin, each bin's extremes exactly, spikes kept."""
    rng = np.random.default_rng(7)
    values = rng.normal(size=(30_000, 3))
    values[12_345, 1] = 40.0  # a spike
    at, shown = display_envelope(values, 500)
    per = 60  # 30,000 rows in 500 bins
    assert (at.shape, shown.shape) == ((1000,), (1000, 3))
    blocks = values.reshape(500, per, 3)
    np.testing.assert_array_equal(shown[0::2].clip(max=shown[1::2]), blocks.min(axis=1))
    np.testing.assert_array_equal(shown[0::2].clip(min=shown[1::2]), blocks.max(axis=1))
    first_low = blocks.argmin(axis=1) <= blocks.argmax(axis=1)
    np.testing.assert_array_equal(shown[0::2] == blocks.min(axis=1), first_low)
    assert shown[:, 1].max() == 40.0
    np.testing.assert_array_equal(at[:4], [0.0, 30.0, 60.0, 90.0])


def test_the_display_envelope_pads_a_short_last_bin_and_leaves_short_logs_whole():
    """A last bin with fewer rows keeps its own extremes; a short log is not reduced."""
    values = np.arange(10.0)[:, None]
    at, shown = display_envelope(values, 3)  # bins of 4 rows: 0-3, 4-7, 8-9
    np.testing.assert_array_equal(shown[:, 0], [0.0, 3.0, 4.0, 7.0, 8.0, 9.0])
    np.testing.assert_array_equal(at, [0.0, 2.0, 4.0, 6.0, 8.0, 9.0])
    whole = np.arange(12.0).reshape(6, 2)
    at, shown = display_envelope(whole, 3)
    np.testing.assert_array_equal(shown, whole)
    np.testing.assert_array_equal(at, np.arange(6.0))


def test_decade_labels_are_written_in_superscripts_without_mathtext():
    """The symlog axis's labels read as matplotlib's, -10⁻⁵, with plain digits off the decades."""
    labels = [decade_label(v) for v in (0.0, 1.0, 100.0, -1e-5, 2.5e-3)]
    assert labels == ["0", "10\u2070", "10\u00b2", "\u221210\u207b\u2075", "0.0025"]


def test_a_torque_job_of_a_long_log_is_small_and_drawn_by_the_child(tmp_path, co605):
    """30,000 rows of 6 joints go to the child as a few thousand, and it writes the PNG."""
    robot, _ = co605
    measured, predicted = _torques(5)
    job, eps_joint = torques_job(tmp_path / "t.png", "log", measured, predicted, robot, 1e-3)
    bins = -(-30_000 // -(-30_000 // COLUMNS))  # bins of 11 rows: 2,728 (COLUMNS 2,920)
    assert job.args[0].shape == (2 * bins,) == (5456,)
    assert job.args[1].shape == (2 * bins, 6)
    assert np.isnan(eps_joint[5]) and np.all((eps_joint[:5] > 0.005) & (eps_joint[:5] < 0.05))
    child = PlotProcess(job.module)
    try:
        child.draw([job]).wait()
    finally:
        child.close()
    assert (tmp_path / "t.png").read_bytes()[:8] == PNG_SIGNATURE


def _torques(held: int) -> tuple[np.ndarray, np.ndarray]:
    """30 s at 1 kHz of six joints, predicted and measured (1 % noise), one joint held."""
    rng = np.random.default_rng(3)
    t = 1e-3 * np.arange(30_000)
    predicted = np.sin(np.outer(t, np.arange(1.0, 7.0)))
    measured = predicted + rng.normal(scale=0.01, size=predicted.shape)
    predicted[:, held] = np.nan  # a held joint: measured only
    return measured, predicted


def test_the_figure_prepared_while_the_child_waits_draws_the_same_pixels(tmp_path, co605):
    """torques.png on the axes warm_up made and drew is pixel for pixel a new figure's."""
    from matplotlib.image import imread

    robot, _ = co605
    measured, predicted = _torques(2)
    job = torques_job(tmp_path / "prepared.png", "log", measured, predicted, robot, 1e-3)[0]
    warm_up()
    plot_identify_torques(*job.args)  # on the prepared axes (used once)
    plot_identify_torques(*job.args[:-1], tmp_path / "new.png")
    prepared, new = imread(tmp_path / "prepared.png"), imread(tmp_path / "new.png")
    assert prepared.shape == new.shape == (1206, 810, 4)
    assert np.array_equal(prepared, new)


def test_a_job_naming_a_module_outside_the_figures_is_refused(tmp_path):
    """Only the two modules of figures can be named: nothing else is imported on request."""
    with pytest.raises(ValueError) as caught:
        draw_here([PlotJob("rmtree", (tmp_path,), "shutil")])
    assert str(caught.value) == "internal error: shutil is not a module of figures"
    assert tmp_path.exists()


def _held(out: Path):
    out.mkdir()
    held = (out / ".excit-lock").open("w")  # as another process holds it
    held.write("4242\n")
    held.flush()
    fcntl.flock(held, fcntl.LOCK_EX)
    return held


class _Stages(Events):
    """The stages a run tells, in order."""

    def __init__(self) -> None:
        self.names: list[str] = []

    def stage(self, name: str) -> None:
        self.names.append(name)


def test_identify_into_a_busy_folder_stops_before_reading_any_log(tmp_path):
    """The folder is claimed up front: a busy --out fails before the logs are read."""
    out = tmp_path / "out"
    stages = _Stages()
    log = tmp_path / "never-read.csv"
    log.write_text("not a log: reading it would fail with a LogError\n")
    request = IdentifyRequest(logs=(log,), setup=RunSetup(period=6.0), out=out)
    with _held(out), pytest.raises(OutputError) as caught:
        run_identify(request, stages)
    assert str(caught.value) == (
        f"{out}: another excit run (pid 4242) is writing this folder; wait for it to end "
        "or choose another --out"
    )
    assert stages.names == []


def test_identify_with_a_bad_log_leaves_no_output_folder(tmp_path):
    """Claimed before the logs are read, the folder is removed again when a log is refused."""
    log = tmp_path / "log.csv"
    log.write_text("t,q_joint1\n0,0\n")
    out = tmp_path / "new" / "out"
    result = runner.invoke(app, ["identify", str(log), "--period", "6", "--out", str(out)])
    assert result.exit_code == 2, result.stderr
    assert result.stderr.strip() == (
        f"error: {log}: missing column(s) q_joint2, q_joint3, q_joint4, q_joint5, q_joint6, "
        "tau_joint1, tau_joint2, tau_joint3, tau_joint4, tau_joint5, tau_joint6; the header has "
        "t, q_joint1; name them so, or map other names with --columns (e.g. t=time,q_joint1=pos1)"
    )
    assert not (tmp_path / "new").exists()


def test_the_payload_figure_shows_the_difference_fit_with_the_reports_eps_r(tmp_path):
    """A paired payload fit (field logs, gains 10 % off): torques.png's job plots loaded minus
    unloaded against the fitted difference, each joint's eps_r the report's, held ones not."""
    payload = Payload(2.6, np.array([0.03, -0.02, 0.06]), np.diag([0.011, 0.009, 0.007]))
    loaded = field_log(tmp_path / "loaded.csv", FieldRun(delay=2.0, payload=payload, seed=3))
    unloaded = field_log(tmp_path / "unloaded.csv", FieldRun(delay=5.7, seed=4))
    request = IdentifyRequest(
        (loaded,),
        RunSetup(robot="co605"),
        model="payload",
        estimator="ols",
        unloaded_logs=(unloaded,),
        out=tmp_path / "out",
        reading=ReadingOptions(
            non_periodic=True, cutoff=4.0, torque_scale=",".join(f"{k:.17g}" for k in NOMINAL)
        ),
    )
    jobs: list[PlotJob] = []
    report = run_identify(request, plotter=lambda j: (jobs.extend(j), draw_here([]))[1]).document()
    torques = next(j for j in jobs if j.args[-1].name == "torques.png")
    eps_joint, legend = torques.args[6], torques.args[7]
    shown = dict(zip(torques.args[4], eps_joint, strict=True))
    reported = report["eps_r_per_joint"]
    assert [n for n, e in shown.items() if not np.isfinite(e)] == ["joint1", "joint2"]  # held
    assert all(reported[n] == pytest.approx(e, rel=1e-12) for n, e in shown.items() if e == e)
    assert report["eps_r"] == report["payload"]["eps_r"]
    assert legend == ("loaded - unloaded", "fitted difference")


def test_body_parameters_with_an_unloaded_log_is_refused_in_one_line(tmp_path):
    """The difference fit subtracts the unloaded run, so a body model would go unused."""
    log = tmp_path / "never-read.csv"
    argv = ["identify", str(log), "--model", "payload", "--non-periodic", "--unloaded-log"]
    argv += [str(log), "--body-parameters", str(log), "--out", str(tmp_path / "out")]
    result = runner.invoke(app, argv)
    assert (result.exit_code, result.stderr) == (
        2,
        "error: --body-parameters is not used with --unloaded-log (the difference fit "
        "subtracts the unloaded run, not a body model): give one of them\n",
    )
    assert not (tmp_path / "out").exists()
