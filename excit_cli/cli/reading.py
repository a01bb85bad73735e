"""The options identify and calibrate share, declared once for both commands.

:func:`with_shared_options` gives a command every field of
:class:`~excit_cli.commands.reading.ReadingOptions` (in place of its ``reading`` parameter) and
of :class:`~excit_cli.commands.reading.RunSetup` (in place of its ``setup`` parameter) as an
option of the field's name, its default the field's, and hands the command their values as
``reading`` and ``setup`` (dicts by field name, for ``settled``); :func:`reading_options` and
:func:`run_setup` build the request's parts from the settled values. A field added to either
type without an option here fails at import.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

from excit_cli.cli import options as opt
from excit_cli.commands.reading import ReadingOptions, RunSetup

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
# field of RunSetup -> its option
SETUP_OPTIONS: dict[str, Any] = {
    "robot": opt.Robot,
    "urdf": opt.UrdfAlone,
    "coefficients": opt.IdentifyCoefficients,
    "period": opt.IdentifyPeriod,
    "harmonics": opt.IdentifyHarmonics,
    "payload_frame": opt.PayloadFrame,
    "hold": opt.IdentifyHold,
    "hold_tolerance": opt.HoldTolerance,
    "pair_tolerance": opt.PairTolerance,
    "load_friction": opt.LoadFriction,
    "friction_load": opt.FrictionLoad,
    "plots": opt.Plots,
    "config": opt.Config,
}
# A command's ``reading`` and ``setup`` parameters as written (with_shared_options replaces them).
READING: Mapping[str, Any] = MappingProxyType({})
SETUP: Mapping[str, Any] = MappingProxyType({})


def _parameters(kind: type, options: dict[str, Any]) -> list[inspect.Parameter]:
    """The options of a dataclass's fields, keyword-only, each defaulting to its field's."""
    fields = {f.name: f for f in dataclasses.fields(kind)}
    if set(options) != set(fields):
        missing = sorted(set(fields) ^ set(options))
        raise ImportError(f"{kind.__name__} fields without an option: {missing}")
    return [
        inspect.Parameter(
            name, inspect.Parameter.KEYWORD_ONLY, default=fields[name].default, annotation=option
        )
        for name, option in options.items()
    ]


_BLOCKS = {"reading": (OPTIONS, _parameters(ReadingOptions, OPTIONS))}
_BLOCKS["setup"] = (SETUP_OPTIONS, _parameters(RunSetup, SETUP_OPTIONS))


def with_shared_options(command: Callable[..., None]) -> Callable[..., None]:
    """The command with the shared options in place of its ``reading`` and ``setup``
    parameters (each block where its parameter is)."""
    signature = inspect.signature(command)
    params = list(signature.parameters.values())
    first = min(i for i, p in enumerate(params) if p.name in _BLOCKS)
    shown: list[inspect.Parameter] = []
    for i, p in enumerate(params):
        if p.name in _BLOCKS:
            shown += _BLOCKS[p.name][1]
        else:  # after a block's options (defaults all) only keywords may follow
            shown.append(p if i < first else p.replace(kind=inspect.Parameter.KEYWORD_ONLY))

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> None:
        blocks = {
            block: {name: kwargs.pop(name) for name in options}
            for block, (options, _) in _BLOCKS.items()
        }
        command(*args, **blocks, **kwargs)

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


def run_setup(values: Mapping[str, Any]) -> RunSetup:
    """The ``RunSetup`` of the settled option values (by field name), each by name."""
    return RunSetup(
        robot=values["robot"],
        urdf=values["urdf"],
        coefficients=values["coefficients"],
        period=values["period"],
        harmonics=values["harmonics"],
        payload_frame=values["payload_frame"],
        hold=values["hold"],
        hold_tolerance=values["hold_tolerance"],
        pair_tolerance=values["pair_tolerance"],
        load_friction=values["load_friction"],
        friction_load=values["friction_load"],
        plots=values["plots"],
        config=values["config"],
    )
