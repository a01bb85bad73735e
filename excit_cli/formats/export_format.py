"""What an export format is: the protocol each one implements, and the options it is given.

An export format is one module with one object that satisfies :class:`ExportFormat`,
registered in :mod:`excit_cli.formats.exports` (docs/robots.md "Adding an export format").
``excit export`` checks the trajectory, samples it once (:mod:`excit_cli.formats.playback`,
on the format's period unless ``--output-period`` is given) and hands the samples to the
format's :meth:`ExportFormat.write`, into a staging folder moved into place when complete.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from excit_cli.errors import SettingsError
from excit_cli.formats.playback import Playback

# [s] optimize's default sample period: the period of a format that has none of its own.
DEFAULT_PERIOD = 0.008


@dataclass(frozen=True)
class ExportOptions:
    """The options of ``excit export`` that belong to one format or another.

    Attributes:
        topic: ros2-bag's topic (None: not given, its default).
        storage: ros2-bag's storage, 'sqlite3' | 'mcap'.
        lookahead_time: urscript: servoj's lookahead_time [s].
        gain: urscript: servoj's gain.
    """

    topic: str | None = None
    storage: str = "sqlite3"
    lookahead_time: float = 0.1
    gain: float = 300.0


class ExportFormat(Protocol):
    """A format ``excit export --format NAME`` writes."""

    @property
    def name(self) -> str:
        """Its ``--format`` name."""
        ...

    @property
    def description(self) -> str:
        """What it writes, in a few words (``--help``, the manual)."""
        ...

    @property
    def period(self) -> float:
        """Its default sample period [s] (``--output-period`` overrides it)."""
        ...

    def own_options(self, options: ExportOptions) -> tuple[str, ...]:
        """The options only it takes that ``options`` gives (refused with another format)."""
        ...

    def check(self, options: ExportOptions, out: Path) -> None:
        """Refuse its options' bad values and an ``out`` it cannot write, before any work.

        Raises:
            SettingsError: the option or the path, and why.
        """
        ...

    def row_check(self, joint_names: Sequence[str]) -> Callable[[int], None] | None:
        """Its own bound on the rows of a motion (called before they are sampled), or None."""
        ...

    def write(self, target: Path, playback: Playback, options: ExportOptions) -> None:
        """Write the motion to ``target`` (a path that does not exist yet).

        Raises:
            OutputError: it cannot be written.
        """
        ...


def check_file_out(out: Path) -> None:
    """Refuse an ``--out`` that is a folder, for a format that writes one file.

    Raises:
        SettingsError: the folder.
    """
    if out.is_dir():
        raise SettingsError(f"{out} is a folder; --out names the file to write")
