"""The formats ``excit export --format`` writes.

:data:`EXPORT_FORMATS` is filled by :func:`register`, one line per format at the end of this
module; ``excit export`` and its help ask it and never name a format (the protocol:
:mod:`excit_cli.formats.export_format`).
"""

from __future__ import annotations

from excit_cli.errors import SettingsError
from excit_cli.formats import ros2_bag, ros2_trajectory, urscript
from excit_cli.formats.export_format import ExportFormat, ExportOptions
from excit_cli.formats.registry import Registry

# Every registered format by its --format name, in the order of registration.
EXPORT_FORMATS: Registry[ExportFormat] = Registry("format")
register = EXPORT_FORMATS.register
get_export_format = EXPORT_FORMATS.named  # UnknownChoiceError for a name not registered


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
