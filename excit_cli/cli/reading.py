"""The reading options on the command line, declared once for ``identify`` and ``calibrate``.

:func:`with_reading_options` gives a command every field of
:class:`~excit_cli.commands.reading.ReadingOptions` as an option of the field's name (its
default the field's), in place of the command's ``reading`` parameter, and hands the command
their values as ``reading`` (a dict by field name, for ``settled``);
:func:`reading_options` builds the request's ``ReadingOptions`` from the settled values. A
field added to ``ReadingOptions`` without an option here fails at import.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

from excit_cli.cli import options as opt
from excit_cli.commands.reading import ReadingOptions

# field of ReadingOptions -> its option (the option's flag is the field's name)
OPTIONS: dict[str, Any] = {
    "log_format": opt.LogFormat,
    "units": opt.Units,
    "columns": opt.Columns,
    "torque_scale": opt.TorqueScale,
    "topic": opt.Topic,
    "start": opt.Start,
    "end": opt.End,
    "unloaded_start": opt.UnloadedStart,
    "unloaded_end": opt.UnloadedEnd,
    "non_periodic": opt.NonPeriodic,
    "cutoff": opt.Cutoff,
    "decimation": opt.Decimate,
    "settle_periods": opt.SettlePeriods,
    "velocities": opt.Velocities,
}
# A command's ``reading`` parameter as written (with_reading_options replaces it).
READING: Mapping[str, Any] = MappingProxyType({})
_FIELDS = {f.name: f for f in dataclasses.fields(ReadingOptions)}
if set(OPTIONS) != set(_FIELDS):
    raise ImportError(f"reading options without an option: {sorted(set(_FIELDS) ^ set(OPTIONS))}")

_PARAMETERS = [
    inspect.Parameter(
        name, inspect.Parameter.KEYWORD_ONLY, default=_FIELDS[name].default, annotation=option
    )
    for name, option in OPTIONS.items()
]


def with_reading_options(command: Callable[..., None]) -> Callable[..., None]:
    """The command with the reading options in place of its ``reading`` parameter."""
    signature = inspect.signature(command)
    params = list(signature.parameters.values())
    at = [p.name for p in params].index("reading")
    keyword = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in params[at + 1 :]]
    shown = [*params[:at], *_PARAMETERS, *keyword]

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> None:
        reading = {name: kwargs.pop(name) for name in OPTIONS}
        command(*args, reading=reading, **kwargs)

    wrapper.__signature__ = signature.replace(parameters=shown)  # type: ignore[attr-defined]
    return wrapper


def reading_options(values: Mapping[str, Any]) -> ReadingOptions:
    """The ``ReadingOptions`` of the settled option values (by field name), each by name."""
    return ReadingOptions(
        log_format=values["log_format"],
        units=values["units"],
        columns=values["columns"],
        torque_scale=values["torque_scale"],
        topic=values["topic"],
        start=values["start"],
        end=values["end"],
        unloaded_start=values["unloaded_start"],
        unloaded_end=values["unloaded_end"],
        non_periodic=values["non_periodic"],
        cutoff=values["cutoff"],
        decimation=values["decimation"],
        settle_periods=values["settle_periods"],
        velocities=values["velocities"],
    )
