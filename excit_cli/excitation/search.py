"""The optimisers ``--optimizer`` chooses from, and the search settings of a run.

:data:`OPTIMIZERS` is filled by :func:`register`, one line per optimiser at the end of this
module; everything else (``excit optimize``, its report, the benchmark, ``benchmarks.speed``)
asks it and never names an optimiser (the protocol: :mod:`excit_cli.excitation.optimizer`).

``--evaluations N`` is honoured exactly by every optimiser: TLBO runs N_iter = ceil((N -
N_pop) / (2 N_pop)) iterations and stops after its N-th evaluation
(:meth:`~excit_cli.excitation.tlbo.TLBOSettings.for_budget`); CMA-ES cuts its last generation.
Without it the budget is TLBO's N_pop (1 + 2 N_iter), 315 at the paper's 15 x 10, for every
optimiser, so they compare at the same cost.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

from excit_cli.excitation import cmaes, random_search, tlbo
from excit_cli.excitation.optimizer import (
    DEFAULT_INIT_RANGE,
    Optimizer,
    OptimizerSettings,
    RunControls,
    SearchOptions,
    SearchSummary,
)
from excit_cli.excitation.problem import ExcitationProblem, ExcitationResult
from excit_cli.registry import Registry

# Every registered optimiser by its --optimizer name, in the order of registration.
OPTIMIZERS: Registry[Optimizer[Any]] = Registry("optimizer")
# The paper's, the default of ``excit optimize`` and ``ours`` in the benchmark.
DEFAULT_OPTIMIZER = tlbo.TLBO


def register(optimizer: Optimizer[Any]) -> None:
    """Make ``optimizer`` a choice of ``--optimizer`` under its name (ValueError: taken)."""
    OPTIMIZERS.register(optimizer)


def get_optimizer(name: str) -> Optimizer[Any]:
    """The registered optimiser of that name.

    Raises:
        UnknownChoiceError: no optimiser has that name (the message lists those there are).
    """
    return OPTIMIZERS.named(name)


def _default_settings() -> OptimizerSettings:
    return get_optimizer(DEFAULT_OPTIMIZER).settings(SearchOptions())


@dataclass(frozen=True)
class SearchSettings:
    """The optimiser of a run and its settings.

    Attributes:
        optimizer: its ``--optimizer`` name, a key of :data:`OPTIMIZERS`.
        settings: its settings, of its ``settings_type``.
    """

    optimizer: str = DEFAULT_OPTIMIZER
    settings: OptimizerSettings = field(default_factory=_default_settings)

    def __post_init__(self) -> None:
        expected = get_optimizer(self.optimizer).settings_type
        if not isinstance(self.settings, expected):
            raise TypeError(f"{self.optimizer} takes {expected.__name__}, got {self.settings!r}")

    @property
    def chosen(self) -> Optimizer[Any]:
        """The registered optimiser."""
        return get_optimizer(self.optimizer)

    def as_dict(self) -> dict[str, Any]:
        """The settings of the optimiser in use, by field name (report.json's ``settings``)."""
        return asdict(self.settings)

    @property
    def evaluations(self) -> int:
        """The budget: evaluations of a run that is not stopped early."""
        return self.settings.evaluations

    @property
    def population(self) -> int:
        """Candidates evaluated together (0: chosen by the run), for the size checks."""
        return self.settings.batch_size

    @property
    def budget_cause(self) -> str:
        """The options that set the budget, with their values."""
        return self.settings.budget_cause()


def search_settings(
    optimizer: str,
    population: int | None,
    iterations: int | None,
    evaluations: int | None,
    init_range: float = DEFAULT_INIT_RANGE,
    sigma0: float | None = None,
) -> SearchSettings:
    """The settings of ``--optimizer``, ``--population``, ``--iterations``, ``--evaluations``.

    Each optimiser reads the options it takes and refuses the others (TLBO: ``--evaluations``
    sizes its iterations, so both is refused; CMA-ES: ``--population`` is lambda, and
    ``--iterations`` is refused).

    Raises:
        UnknownChoiceError: an unknown optimiser.
        SettingsError: an option the optimiser does not take, or a bad number.
    """
    chosen = get_optimizer(optimizer)
    options = SearchOptions(population, iterations, evaluations, init_range, sigma0)
    return SearchSettings(optimizer, chosen.settings(options))


def run_search(
    problem: ExcitationProblem,
    search: SearchSettings,
    seed: int,
    time_budget: float | None = None,
    on_evaluation: Callable[[int, float], None] | None = None,
    processes: int | None = None,
) -> ExcitationResult:
    """Run the search's optimiser on a problem."""
    controls = RunControls(time_budget, processes, on_evaluation)
    return search.chosen.run(problem, search.settings, seed, controls)


def search_summary(search: SearchSettings, problem: ExcitationProblem) -> SearchSummary:
    """What the search's optimiser searches with on a problem (report.json's ``optimizer``)."""
    return search.chosen.summary(search.settings, problem)


def describe(search: SearchSettings) -> str:
    """One line naming the optimiser and its settings."""
    return search.settings.describe()


register(tlbo.OPTIMIZER)
register(cmaes.OPTIMIZER)
register(random_search.OPTIMIZER)
