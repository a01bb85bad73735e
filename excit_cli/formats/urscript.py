"""A URScript program that plays the trajectory with ``servoj`` at the controller period.

The program is one ``def excit_trajectory(): ... end`` block (what the controller runs when a
script file is sent to its primary or secondary interface, port 30001 or 30002, or loaded by a
Script node and called). It evaluates everything itself, no streaming:

- ``excit_q(t)``: the Fourier series of every joint with its coefficients inline, one term a
  line, ``qk = qk + c * sin(m * t)`` (c = a_i / (i w) etc., m = i w, as trajectory.csv evaluates
  it, :meth:`excit_cli.trajectory.fourier.FourierCoefficients.position`);
- ``excit_approach(u)`` and ``excit_retreat(u)``: the rest-to-rest quintics of ``excit optimize
  --from-pose``, q = p + d * s(u), s(u) = u^3 (10 - 15 u + 6 u^2), u = n / count;
- a start check: every joint within ``START_TOLERANCE`` of the first target, else a blocking
  error popup and ``halt`` (a servoj far from the actual pose would jump);
- three ``while`` loops of ``servoj(target, t=dt, lookahead_time=..., gain=...)`` (servoj
  blocks for t seconds, so one call a controller period keeps the trajectory's clock).

Rows and their times are :class:`~excit_cli.formats.playback.Playback`'s. Syntax kept to what
UR's Script Manual documents (e-Series, servoj(q, a, v, t=0.002, lookahead_time=0.1,
gain=300), lookahead_time 0.03 to 0.2 s, gain 100 to 2000): blocks opened by ``def``,
``while``, ``if`` and closed by ``end``, two spaces of indentation a level, numbers in plain
decimal notation (no exponent: ``0.00001``, not ``1e-05``), lines of at most 100 characters
(excit's own bound, for PolyScope's script editor), ASCII only.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np

from excit_cli.errors import SettingsError
from excit_cli.formats.export_format import ExportOptions, check_file_out
from excit_cli.formats.playback import Playback
from excit_cli.trajectory.moves import RestToRest
from excit_cli.version import __version__

START_TOLERANCE = 0.01  # [rad or m]
PERIOD = 0.002  # [s] the e-Series controller's 500 Hz
LOOKAHEAD_RANGE = (0.03, 0.2)  # [s]
GAIN_RANGE = (100.0, 2000.0)
MAX_LINE = 100
# A number below this in size is written 0 (it moves a joint by less than 1e-12 rad or m,
# far below any encoder), and a Fourier term with such a coefficient is left out: in plain
# decimal notation a 1.2e-27 took 44 characters and pushed its line past MAX_LINE. Every
# number is then at most 31 characters (1e-12 to the 1e6 a coefficients file or limits allow),
# every line below MAX_LINE.
NEGLIGIBLE = 1e-12
_PROGRAM = "excit_trajectory"


def number(value: float) -> str:
    """A float in plain decimal notation that reads back as exactly this float (0 below
    NEGLIGIBLE in size)."""
    value = float(value)
    if abs(value) < NEGLIGIBLE:
        return "0.0"
    return np.format_float_positional(value, unique=True, trim="0")


def check_servo(lookahead_time: float, gain: float) -> None:
    """Refuse servoj arguments outside the ranges of UR's Script Manual.

    Raises:
        SettingsError: lookahead_time outside [0.03, 0.2] s or gain outside [100, 2000].
    """
    lo, hi = LOOKAHEAD_RANGE
    if not lo <= lookahead_time <= hi:
        raise SettingsError(
            f"--lookahead-time must be in [{lo:g}, {hi:g}] s, got {lookahead_time:g}"
        )
    lo, hi = GAIN_RANGE
    if not lo <= gain <= hi:
        raise SettingsError(f"--gain must be in [{lo:g}, {hi:g}], got {gain:g}")


def _ascii(name: str) -> str:
    """A joint name for a comment: printable ASCII, at most 80 characters."""
    return "".join(c if " " <= c <= "~" else "?" for c in name)[:80]


def _term(var: str, coefficient: float, function: str, multiple: float) -> str | None:
    if abs(coefficient) < NEGLIGIBLE:
        return None
    sign = "-" if coefficient < 0 else "+"
    return f"{var} = {var} {sign} {number(abs(coefficient))} * {function}({number(multiple)} * t)"


def _series(playback: Playback) -> Iterator[str]:
    """``excit_q(t)``: q of every joint at t [s] from the trajectory's start."""
    poly = playback.coefficients.position()
    multiples = poly.omega * np.arange(1, poly.sin.shape[1] + 1)
    yield "def excit_q(t):"
    for k in range(len(playback.joint_names)):
        var = f"q{k}"
        yield f"  {var} = {number(poly.const[k])}"
        for i, m in enumerate(multiples):
            for function, c in (("sin", poly.sin[k, i]), ("cos", poly.cos[k, i])):
                line = _term(var, c, function, m)
                if line is not None:
                    yield "  " + line
    yield "  return [" + ", ".join(f"q{k}" for k in range(len(playback.joint_names))) + "]"
    yield "end"


def _move(name: str, move: RestToRest) -> Iterator[str]:
    """``name(u)``: the quintic from move.start to move.end at u in [0, 1]."""
    yield f"def {name}(u):"
    yield "  s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)"
    for k, (p, d) in enumerate(zip(move.start, move.end - move.start, strict=True)):
        sign = "-" if d < 0 else "+"
        yield f"  q{k} = {number(p)} {sign} {number(abs(d))} * s"
    yield "  return [" + ", ".join(f"q{k}" for k in range(len(move.start))) + "]"
    yield "end"


def _loop(count: int, target: str, servo: str) -> Iterator[str]:
    yield "n = 0"
    yield f"while n < {count}:"
    yield f"  servoj({target}, {servo})"
    yield "  n = n + 1"
    yield "end"


def _start_check(first: np.ndarray) -> Iterator[str]:
    yield "excit_now = get_actual_joint_positions()"
    for k, value in enumerate(first):
        sign = "+" if value < 0 else "-"
        off = f"excit_now[{k}] {sign} {number(abs(value))}"
        yield f"if norm({off}) > {number(START_TOLERANCE)}:"
        yield (
            f'  popup("excit: q{k} is off the start pose", title="excit", '
            "error=True, blocking=True)"
        )
        yield "  halt"
        yield "end"


def script_lines(playback: Playback, lookahead_time: float, gain: float) -> Iterator[str]:
    """The program, line by line (without line ends)."""
    check_servo(lookahead_time, gain)
    dt = number(playback.step)
    servo = f"t={dt}, lookahead_time={number(lookahead_time)}, gain={number(gain)}"
    coeffs = playback.coefficients
    body: list[str] = [
        f"# excit {__version__}: excitation trajectory, servoj every {dt} s; units rad, s",
        *(f"# q{k}: {_ascii(name)}" for k, name in enumerate(playback.joint_names)),
        f"# {playback.cycles} cycle(s) of {number(coeffs.period)} s",
        *_series(playback),
    ]
    approach, retreat = playback.approach, playback.retreat
    if approach is not None and retreat is not None:
        body += [*_move("excit_approach", approach), *_move("excit_retreat", retreat)]
    body += list(_start_check(playback.q[:, 0]))
    if approach is not None and playback.approach_rows:
        count = playback.approach_rows
        body += [
            f"# approach: {number(approach.duration)} s",
            *_loop(count, f"excit_approach(n / {number(float(count))})", servo),
        ]
    body += ["# trajectory", *_loop(playback.trajectory_rows, f"excit_q(n * {dt})", servo)]
    if retreat is not None:
        count = playback.rows - playback.approach_rows - playback.trajectory_rows
        steps = max(count - 1, 1)
        body += [
            f"# retreat: {number(retreat.duration)} s",
            *_loop(count, f"excit_retreat(n / {number(float(steps))})", servo),
        ]
    else:  # the closing row: q(0) at rest again, the end of the last period
        body += ["# back at the start pose, at rest", f"servoj(excit_q(0.0), {servo})"]
    yield f"def {_PROGRAM}():"
    for line in body:
        yield "  " + line
    yield "end"


def urscript(playback: Playback, lookahead_time: float = 0.1, gain: float = 300.0) -> str:
    """The program's text; every line checked against :data:`MAX_LINE`."""
    lines = list(script_lines(playback, lookahead_time, gain))
    for line in lines:
        if len(line) > MAX_LINE:  # a joint name or option cannot do it: a bug
            raise RuntimeError(f"internal error: URScript line over {MAX_LINE}: {line[:60]}")
    return "\n".join(lines) + "\n"


class UrScript:
    """``--format urscript``: a UR program evaluating the series itself with servoj."""

    name = "urscript"
    description = "a URScript program playing the trajectory with servoj (UR e-Series)"
    period = PERIOD

    def own_options(self, options: ExportOptions) -> tuple[str, ...]:
        """None refused elsewhere: --lookahead-time and --gain have defaults every format sees."""
        return ()

    def check(self, options: ExportOptions, out: Path) -> None:
        """Refuse servoj settings outside UR's ranges and an ``out`` that is a folder."""
        check_servo(options.lookahead_time, options.gain)
        check_file_out(out)

    def row_check(self, joint_names: Sequence[str]) -> Callable[[int], None] | None:
        """None: the program evaluates the series; its length does not grow with the rows."""
        return None

    def write(self, target: Path, playback: Playback, options: ExportOptions) -> None:
        """Write the program to ``target``."""
        target.write_text(urscript(playback, options.lookahead_time, options.gain))


EXPORT = UrScript()
