"""The formats ``excit export --format`` writes.

:data:`EXPORT_FORMATS` is filled by :func:`register`, one line per format at the end of this
module; ``excit export`` and its help ask it and never name a format (the protocol:
:mod:`excit_cli.formats.export_format`).
"""

from __future__ import annotations

from excit_cli.errors import SettingsError, UnknownChoiceError
from excit_cli.formats import ros2_bag, ros2_trajectory, urscript
from excit_cli.formats.export_format import ExportFormat, ExportOptions

# Every registered format by its --format name, in the order of registration.
EXPORT_FORMATS: dict[str, ExportFormat] = {}


def register(export_format: ExportFormat) -> None:
    """Make ``export_format`` a choice of ``--format`` under its name."""
    if export_format.name in EXPORT_FORMATS:
        raise ValueError(f"an export format named {export_format.name!r} is already registered")
    EXPORT_FORMATS[export_format.name] = export_format


def get_export_format(name: str) -> ExportFormat:
    """The registered format of that name.

    Raises:
        UnknownChoiceError: no format has that name (the message lists those there are).
    """
    if name not in EXPORT_FORMATS:
        raise UnknownChoiceError("format", name, EXPORT_FORMATS)
    return EXPORT_FORMATS[name]


def check_export_options(chosen: ExportFormat, options: ExportOptions) -> None:
    """Refuse the options of another format.

    Raises:
        SettingsError: they, and the format they are for.
    """
    for other in EXPORT_FORMATS.values():
        if other is not chosen and other.own_options(options):
            raise SettingsError(
                f"{' and '.join(other.own_options(options))} are for --format {other.name}"
            )


register(ros2_trajectory.EXPORT)
register(ros2_bag.EXPORT)
register(urscript.EXPORT)
