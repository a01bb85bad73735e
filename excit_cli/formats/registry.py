"""A registry of named extensions: the log readers and the export formats.

Each keeps one :class:`Registry` (``formats.logs.LOG_READERS``,
``formats.exports.EXPORT_FORMATS``), filled by one ``register(...)`` line per extension at the
end of its module; the rest of excit asks it and never names an extension. (The optimisers'
registry, ``excitation.search.OPTIMIZERS``, is a plain dict with the same two functions.)
"""

from __future__ import annotations

from typing import Protocol, TypeVar

from excit_cli.errors import UnknownChoiceError


class Named(Protocol):
    """An extension: what the user names it by."""

    @property
    def name(self) -> str: ...


T = TypeVar("T", bound=Named)


class Registry(dict[str, T]):
    """Extensions by name, in the order of registration.

    Attributes:
        kind: what an extension is, in messages ('optimizer', 'log format', 'format').
    """

    def __init__(self, kind: str) -> None:
        super().__init__()
        self.kind = kind

    def register(self, extension: T) -> None:
        """Make ``extension`` a choice under its name."""
        if extension.name in self:
            raise ValueError(f"{self.kind} {extension.name!r} is already registered")
        self[extension.name] = extension

    def named(self, name: str) -> T:
        """The extension of that name.

        Raises:
            UnknownChoiceError: none has that name (the message lists those there are).
        """
        if name not in self:
            raise UnknownChoiceError(self.kind, name, self)
        return self[name]
