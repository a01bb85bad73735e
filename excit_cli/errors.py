"""One error hierarchy for everything the user can get wrong.

Every error the command line can report derives from :class:`ExcitError`; its ``exit_code``
is the documented process exit code (docs/exit-codes.md). Subclasses carry the data needed to say
what was wrong and what the valid choices are.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_QUALITY_GATE = 3


class ExcitError(Exception):
    """Base of every error excit reports to the user (exit code 2: bad input)."""

    exit_code: int = EXIT_BAD_INPUT

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message

    def __str__(self) -> str:
        return self.message


class ConfigError(ExcitError):
    """A limits or task YAML file is malformed or inconsistent with the robot."""

    def __init__(self, path: object, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path


class UrdfError(ExcitError):
    """A URDF cannot be used: missing, malformed, or with joints excit does not support."""

    def __init__(self, path: object, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path


class UnknownChoiceError(ExcitError):
    """A name (robot, joint, criterion, ...) that is not among the valid choices."""

    def __init__(self, kind: str, name: str, choices: Iterable[str], where: str = "") -> None:
        self.kind = kind
        self.name = name
        self.choices = sorted(choices)
        close = difflib.get_close_matches(name, self.choices, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        prefix = f"{where}: " if where else ""
        super().__init__(f"{prefix}unknown {kind} '{name}'{hint}; valid: {', '.join(self.choices)}")


class SettingsError(ExcitError):
    """A command-line or programmatic setting is out of its valid range."""


class ShapeError(ExcitError):
    """An array handed to a result type has the wrong shape (exit code 1: a programming error).

    Every shape that comes from a file or an option is checked, with a message in the user's
    terms, before any result type is built; reaching this error is a bug in excit.
    """

    exit_code = EXIT_INTERNAL

    def __init__(self, what: str, expected: str, got: Sequence[int]) -> None:
        super().__init__(f"{what}: expected shape {expected}, got {tuple(got)}")
        self.expected = expected
        self.got = tuple(got)


class OutputError(ExcitError):
    """An output directory or file cannot be written."""


class MissingPackageError(ExcitError):
    """A resource (a robot's URDF) comes from a Python package that is not installed."""

    def __init__(self, package: str, message: str) -> None:
        super().__init__(message)
        self.package = package


class SolverError(ExcitError):
    """A numerical solver found no solution or failed on the numbers it was given."""


class WorkerError(ExcitError):
    """A worker process failed or vanished during an evaluation (exit code 1: internal)."""

    exit_code = EXIT_INTERNAL


class LogError(ExcitError):
    """A logged-data file cannot be used for identification."""

    def __init__(self, path: object, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path


class TooFewPeriodsError(LogError):
    """A periodic log (or the part of it used) holds fewer than two whole periods once its
    settling periods are dropped.

    Attributes:
        periods: the periods the log holds [-]. period: the period [s].
        settle_periods: the settling periods dropped.
    """

    def __init__(
        self, path: object, message: str, periods: float, period: float, settle_periods: int
    ) -> None:
        super().__init__(path, message)
        self.periods, self.period, self.settle_periods = periods, period, settle_periods


class TorqueSignError(ExcitError):
    """The payload's torque points the wrong way in the data (exit 2): the loaded and unloaded
    logs swapped, or a torque column logged with the opposite sign.

    Attributes:
        joints: the joints whose torques point the wrong way.
        figures: per joint, the figure that says so (a gain factor, a cosine, the mass [kg]).
        cause: the likely cause the message names.
    """

    def __init__(
        self, message: str, joints: Sequence[str], figures: Sequence[float], cause: str
    ) -> None:
        super().__init__(message)
        self.joints, self.figures, self.cause = tuple(joints), tuple(figures), cause


class PairingError(LogError):
    """Two runs that must be one trajectory are not (exit 2): the worst joint and its figures.

    Attributes:
        joint: the joint whose aligned positions differ most, relative to its range.
        mismatch: its RMS position mismatch [rad or m].
        fraction: that mismatch over the joint's range of motion [-].
        tolerance: the fraction allowed (``--pair-tolerance``) [-].
    """

    def __init__(
        self,
        path: object,
        message: str,
        joint: str,
        mismatch: float,
        fraction: float,
        tolerance: float,
    ) -> None:
        super().__init__(path, message)
        self.joint, self.mismatch, self.fraction, self.tolerance = (
            joint,
            mismatch,
            fraction,
            tolerance,
        )
