"""What a running command tells its caller: warnings, stages, progress.

Every command is ``run_x(request, events=None) -> XOutcome``; ``events`` is any object with the
three methods of :class:`Events` (a :class:`typing.Protocol`: subclass it to keep the no-op
defaults of the methods you leave out). The command line's implementation prints them
(excit_cli/cli/events.py); the library's default, :data:`NO_EVENTS`, ignores them.
"""

from __future__ import annotations

from typing import Protocol


class Events(Protocol):
    """The events of a command run, each told as it happens (in the caller's thread).

    A warning is told exactly once, when the command knows it; the outcome still lists it
    (report.json's ``warnings`` and its siblings).
    """

    def warning(self, text: str) -> None:
        """A warning, one line of text (the command line prints ``warning: TEXT``)."""
        return None

    def stage(self, name: str) -> None:
        """A step starts: identify's 'reading NAME' per log, 'solving (ESTIMATOR)', 'writing'."""
        return None

    def progress(self, done: int, total: int, detail: str) -> None:
        """Work done of ``total``: optimize's evaluations (``detail``: the best value so far,
        'best cond 12.3'), benchmark's runs (``detail``: the run's result line)."""
        return None


class _Silent(Events):
    """Every event ignored."""


NO_EVENTS: Events = _Silent()
"""The default of every command: nothing told."""
