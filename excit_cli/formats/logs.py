"""The log formats excit reads, and which reader a log goes to.

:data:`LOG_READERS` is filled by :func:`register`, one line per format at the end of this
module; everything else (``read_log``, ``--log-format``, its help) asks it and never names a
format (the protocol: :mod:`excit_cli.formats.log_samples`). A log goes to the reader that is
surest of it (:meth:`~excit_cli.formats.log_samples.LogReader.sniff`; the first registered
of equals), or to the one ``--log-format`` names. Whatever the format, its samples then pass
the same checks in :func:`excit_cli.formats.log_reader.read_log` (time, window, gaps,
magnitudes, uniform grid, units, drive gains).
"""

from __future__ import annotations

from pathlib import Path

from excit_cli.formats import csv_log, flobaroid, ros2_bag_log, rtde
from excit_cli.formats.log_samples import LogQuery, LogReader, LogSamples
from excit_cli.formats.registry import Registry

# Every registered reader by its --log-format name, in the order of registration.
LOG_READERS: Registry[LogReader] = Registry("log format")
register = LOG_READERS.register
get_reader = LOG_READERS.named  # UnknownChoiceError for a name not registered


def reader_for(path: Path) -> LogReader:
    """The reader surest that ``path`` is its format (the CSV reader takes any other file)."""
    return max(LOG_READERS.values(), key=lambda reader: reader.sniff(path))


def read_any(path: Path, query: LogQuery, log_format: str | None = None) -> LogSamples:
    """The samples of ``path``, read by the reader of ``log_format`` (None: the file's own).

    Raises:
        UnknownChoiceError: an unknown ``log_format``.
        LogError: anything the reader refuses.
    """
    reader = reader_for(path) if log_format is None else get_reader(log_format)
    return reader.read(path, query)


register(ros2_bag_log.READER)
register(rtde.READER)
register(csv_log.READER)
register(flobaroid.READER)
