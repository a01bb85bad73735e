"""excit: feasible-by-construction excitation trajectories and robot dynamic identification.

The library API (docs/python-api.md, "Python API"): one function per command, each taking a
typed request and returning a typed outcome, as the ``excit`` command line calls them::

    import excit_cli as e

    outcome = e.optimize(e.OptimizeRequest(robot="scara4", out=Path("runs/scara")))

- :func:`optimize`: :class:`OptimizeRequest` -> :class:`OptimizeOutcome`
- :func:`simulate`: :class:`SimulateRequest` -> :class:`SimulateOutcome`
- :func:`identify`: :class:`IdentifyRequest` -> :class:`IdentifyOutcome`
- :func:`calibrate`: :class:`CalibrateRequest` -> :class:`CalibrateOutcome` (both read their
  logs as a :class:`ReadingOptions` says, of the run a :class:`RunSetup` describes)
- :func:`check`: :class:`CheckRequest` -> :class:`CheckOutcome`
- :func:`export`: :class:`ExportRequest` -> :class:`ExportOutcome`
- :func:`benchmark`: :class:`BenchmarkRequest` -> :class:`BenchmarkOutcome`

Each is ``f(request, events=None) -> outcome``: ``events`` (any object with the methods of
:class:`Events`: ``warning``, ``stage``, ``progress``) is told each warning once, each step,
the progress; the default tells nobody. The outcome keeps the warnings as well.

A call writes the command's files into the request's ``out`` (all or nothing, as the command
line does) before it returns; ``check`` writes nothing. Bad input raises an :class:`ExcitError`
(its ``exit_code`` is the command line's) before anything is written.

The names load on first use (module ``__getattr__``): ``import excit_cli`` stays as cheap as
the command line's start-up needs (``excit --help`` imports neither numpy nor pinocchio).
"""

from __future__ import annotations

# Nothing imported here (not even typing, 15 ms): the console script imports this package
# before excit_cli.__main__ can take a Ctrl-C as one line (exit 130) instead of a traceback.
# Type checkers know TYPE_CHECKING by its name: the names below are for them; at run time
# each loads on first use (__getattr__).
TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any

    __version__: str
    from excit_cli.benchmarks.comparison.command import BenchmarkOutcome as BenchmarkOutcome
    from excit_cli.benchmarks.comparison.command import BenchmarkRequest as BenchmarkRequest
    from excit_cli.benchmarks.comparison.command import run_benchmark as benchmark
    from excit_cli.commands.calibrate import CalibrateOutcome as CalibrateOutcome
    from excit_cli.commands.calibrate import CalibrateRequest as CalibrateRequest
    from excit_cli.commands.calibrate import run_calibrate as calibrate
    from excit_cli.commands.check import CheckOutcome as CheckOutcome
    from excit_cli.commands.check import CheckRequest as CheckRequest
    from excit_cli.commands.check import run_check as check
    from excit_cli.commands.export import ExportOutcome as ExportOutcome
    from excit_cli.commands.export import ExportRequest as ExportRequest
    from excit_cli.commands.export import run_export as export
    from excit_cli.commands.identify import IdentifyOutcome as IdentifyOutcome
    from excit_cli.commands.identify import IdentifyRequest as IdentifyRequest
    from excit_cli.commands.identify import run_identify as identify
    from excit_cli.commands.optimize import OptimizeOutcome as OptimizeOutcome
    from excit_cli.commands.optimize import OptimizeRequest as OptimizeRequest
    from excit_cli.commands.optimize import run_optimize as optimize
    from excit_cli.commands.reading import ReadingOptions as ReadingOptions
    from excit_cli.commands.reading import RunSetup as RunSetup
    from excit_cli.commands.simulate import SimulateOutcome as SimulateOutcome
    from excit_cli.commands.simulate import SimulateRequest as SimulateRequest
    from excit_cli.commands.simulate import SimulationSettings as SimulationSettings
    from excit_cli.commands.simulate import run_simulate as simulate
    from excit_cli.commands.simulate_field import FieldSettings as FieldSettings
    from excit_cli.errors import ExcitError as ExcitError
    from excit_cli.events import Events as Events
    from excit_cli.excitation.problem import ExcitationSettings as ExcitationSettings
    from excit_cli.excitation.search import SearchSettings as SearchSettings
    from excit_cli.excitation.search import search_settings as search_settings


# public name -> (module, name in it)
_API = {
    "optimize": ("excit_cli.commands.optimize", "run_optimize"),
    "OptimizeRequest": ("excit_cli.commands.optimize", "OptimizeRequest"),
    "OptimizeOutcome": ("excit_cli.commands.optimize", "OptimizeOutcome"),
    "ExcitationSettings": ("excit_cli.excitation.problem", "ExcitationSettings"),
    "SearchSettings": ("excit_cli.excitation.search", "SearchSettings"),
    "search_settings": ("excit_cli.excitation.search", "search_settings"),
    "simulate": ("excit_cli.commands.simulate", "run_simulate"),
    "SimulateRequest": ("excit_cli.commands.simulate", "SimulateRequest"),
    "SimulateOutcome": ("excit_cli.commands.simulate", "SimulateOutcome"),
    "SimulationSettings": ("excit_cli.commands.simulate", "SimulationSettings"),
    "FieldSettings": ("excit_cli.commands.simulate_field", "FieldSettings"),
    "identify": ("excit_cli.commands.identify", "run_identify"),
    "IdentifyRequest": ("excit_cli.commands.identify", "IdentifyRequest"),
    "IdentifyOutcome": ("excit_cli.commands.identify", "IdentifyOutcome"),
    "ReadingOptions": ("excit_cli.commands.reading", "ReadingOptions"),
    "RunSetup": ("excit_cli.commands.reading", "RunSetup"),
    "calibrate": ("excit_cli.commands.calibrate", "run_calibrate"),
    "CalibrateRequest": ("excit_cli.commands.calibrate", "CalibrateRequest"),
    "CalibrateOutcome": ("excit_cli.commands.calibrate", "CalibrateOutcome"),
    "check": ("excit_cli.commands.check", "run_check"),
    "CheckRequest": ("excit_cli.commands.check", "CheckRequest"),
    "CheckOutcome": ("excit_cli.commands.check", "CheckOutcome"),
    "export": ("excit_cli.commands.export", "run_export"),
    "ExportRequest": ("excit_cli.commands.export", "ExportRequest"),
    "ExportOutcome": ("excit_cli.commands.export", "ExportOutcome"),
    "benchmark": ("excit_cli.benchmarks.comparison.command", "run_benchmark"),
    "BenchmarkRequest": ("excit_cli.benchmarks.comparison.command", "BenchmarkRequest"),
    "BenchmarkOutcome": ("excit_cli.benchmarks.comparison.command", "BenchmarkOutcome"),
    "ExcitError": ("excit_cli.errors", "ExcitError"),
    "Events": ("excit_cli.events", "Events"),
}

# literal, for type checkers (every name of _API, and the version)
__all__ = [
    "BenchmarkOutcome",
    "BenchmarkRequest",
    "CalibrateOutcome",
    "CalibrateRequest",
    "CheckOutcome",
    "CheckRequest",
    "Events",
    "ExcitError",
    "ExcitationSettings",
    "ExportOutcome",
    "ExportRequest",
    "FieldSettings",
    "IdentifyOutcome",
    "IdentifyRequest",
    "OptimizeOutcome",
    "OptimizeRequest",
    "ReadingOptions",
    "RunSetup",
    "SearchSettings",
    "SimulateOutcome",
    "SimulateRequest",
    "SimulationSettings",
    "__version__",
    "benchmark",
    "calibrate",
    "check",
    "export",
    "identify",
    "optimize",
    "search_settings",
    "simulate",
]


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if not TYPE_CHECKING:  # hidden from type checkers: a misspelt name stays an error there

    def __getattr__(name: str) -> Any:
        if name == "__version__":
            from excit_cli.version import __version__

            return __version__
        if name in _API:
            import importlib

            module, attribute = _API[name]
            value = getattr(importlib.import_module(module), attribute)
            globals()[name] = value  # loaded once: later look-ups do not come here
            return value
        raise AttributeError(f"module 'excit_cli' has no attribute {name!r}")
