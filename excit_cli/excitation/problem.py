"""The excitation-optimisation problem: build it in one function, solve it in another.

A problem fixes the robot, the limits (with fixed joints), the trajectory settings, the
sample times and the base-parameter set; its ``objective`` maps a corrected decision vector
to the criterion of the observation matrix H_b (eq. 3). The optimisers
(:mod:`excit_cli.excitation.search`) minimise it and return an :class:`ExcitationResult`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from excit_cli.arrays import FloatArray
from excit_cli.blas import one_blas_thread
from excit_cli.choices import MODELS
from excit_cli.domain.limits import JointLimits
from excit_cli.dynamics.base_params import BaseParameters, select_base_parameters
from excit_cli.dynamics.newton_euler import Workspace
from excit_cli.dynamics.observation import ObservationPlan
from excit_cli.dynamics.payload import PAYLOAD_NAMES, PayloadPlan, payload_frame
from excit_cli.dynamics.regressor import DriveModel
from excit_cli.dynamics.robot import Robot
from excit_cli.errors import SettingsError, UnknownChoiceError
from excit_cli.excitation.criteria import get_criterion, gram_condition
from excit_cli.trajectory.constraints import Margins, MovingBounds, apply_algorithm1
from excit_cli.trajectory.fourier import (
    FourierCoefficients,
    SampleBasis,
    check_harmonics_cap,
    check_period,
)
from excit_cli.trajectory.sampling import whole_count


class Plan(Protocol):
    """Fills H_b from states: an ObservationPlan (body) or a PayloadPlan."""

    @property
    def n_base(self) -> int: ...

    def __call__(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray: ...

    def stacked(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray, work: Workspace | None = None
    ) -> FloatArray: ...

    def gram(
        self,
        q: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
        work: Workspace | None = None,
        base_order: bool = True,
    ) -> FloatArray: ...


@dataclass(frozen=True)
class ExcitationSettings:
    """Trajectory and objective settings; defaults are the paper's (Sec. V).

    Attributes:
        harmonics: L, at least 1.
        period: T_f [s].
        sample_period: dt between the samples of H_b [s]; T_f / dt must be whole.
        criterion: 'cond' (J_1), 'logdet' or 'hadamard' (J_2).
        margin: safety margin, a fraction of each bound in [0, 1).
        drives: drive columns of the body model.
        model: 'body' (base parameters + drives) or 'payload' (10 payload parameters).
        payload_frame: frame carrying the payload; default the last joint's frame.
        normalize_columns: score H_b with unit-norm columns (mass, first-moment and inertia
            columns have different units); the report's ``cond`` stays the plain cond(H_b).
    """

    harmonics: int = 4
    period: float = 6.0
    sample_period: float = 0.008
    criterion: str = "cond"
    margin: float = 0.0
    drives: DriveModel = field(default_factory=DriveModel)
    model: str = "body"
    payload_frame: str | None = None
    normalize_columns: bool = False

    def __post_init__(self) -> None:
        if self.harmonics < 2:
            # Eq. 15 and 17 cancel the first harmonic exactly: L = 1 never moves.
            raise SettingsError(
                "the number of harmonics must be at least 2 (the offsets cancel a first "
                f"harmonic alone), got {self.harmonics}"
            )
        check_harmonics_cap(self.harmonics)
        check_period(self.period)
        n_samples = whole_count(self.period, self.sample_period)
        if n_samples <= 2 * self.harmonics:
            # Harmonic L needs more than 2L samples per period, or H_b sees it aliased.
            raise SettingsError(
                f"the {n_samples} samples per period (T_f / sample period) must exceed twice the "
                f"{self.harmonics} harmonics ({2 * self.harmonics}), or H_b aliases them; "
                "shorten --sample-period"
            )
        get_criterion(self.criterion)
        if self.model not in MODELS:
            raise UnknownChoiceError("model", self.model, MODELS)
        if not 0.0 <= self.margin < 1.0:
            raise SettingsError(
                f"the safety margin must be a fraction in [0, 1), got {self.margin}"
            )

    @property
    def n_samples(self) -> int:
        """N_m, the samples per period."""
        return whole_count(self.period, self.sample_period)


@dataclass(frozen=True)
class ExcitationProblem:
    """Everything the objective needs, fixed before the search starts.

    Attributes:
        robot, limits, settings: the inputs.
        bounds: bounds of the moving joints with the safety margin applied.
        base: base-parameter set of the body model for this task.
        times: (N_m,) sample times t_j = j dt, j = 1..N_m [s].
        basis: cos/sin of every harmonic at ``times``.
        plan: fills H_b from the states (an ObservationPlan or a PayloadPlan).
        work: buffers the objective reuses from one evaluation to the next.
    """

    robot: Robot
    limits: JointLimits
    settings: ExcitationSettings
    bounds: MovingBounds
    base: BaseParameters
    times: FloatArray
    basis: SampleBasis
    plan: Plan
    # Not an init field: a copy made with dataclasses.replace gets its own buffers.
    work: Workspace = field(init=False, default_factory=dict, compare=False, repr=False)

    @property
    def n_moving(self) -> int:
        return len(self.limits.moving)

    @property
    def n_vars(self) -> int:
        """(2L + 3) per moving joint: [a_1..a_L, b_1..b_L, q0, qd0, qdd0]."""
        return (2 * self.settings.harmonics + 3) * self.n_moving

    def _split(self, x: FloatArray) -> FloatArray:
        return np.asarray(x, dtype=float).reshape(self.n_moving, 2 * self.settings.harmonics + 3)

    def correct(self, x: FloatArray) -> FloatArray:
        """Algorithm 1 on a decision vector; returns the corrected vector."""
        return self.correct_many([x])[0]

    def correct_many(self, xs: list[FloatArray]) -> list[FloatArray]:
        """Algorithm 1 on several decision vectors in one pass.

        Its products are taken row by row, so each result is the one :meth:`correct` gives,
        to the bit, whatever else is in the batch.
        """
        n_h = self.settings.harmonics
        parts = np.concatenate([self._split(x) for x in xs])
        bounds = self.bounds.tiled(len(xs))
        a, b, q0, qd0, qdd0 = apply_algorithm1(
            parts[:, :n_h], parts[:, n_h : 2 * n_h], bounds, self.settings.period
        )
        flat = np.column_stack([a, b, q0, qd0, qdd0])
        return [row.ravel() for row in np.split(flat, len(xs))]

    def decode(self, x: FloatArray) -> FourierCoefficients:
        """Coefficients of every robot joint; fixed joints rest at their value."""
        n_h = self.settings.harmonics
        parts = self._split(x)
        n = self.robot.n_joints
        idx = self.limits.moving
        a, b = np.zeros((n, n_h)), np.zeros((n, n_h))
        q0 = np.where(self.limits.fixed, self.limits.fixed_value, 0.0)
        qd0, qdd0 = np.zeros(n), np.zeros(n)
        a[idx], b[idx] = parts[:, :n_h], parts[:, n_h : 2 * n_h]
        q0[idx], qd0[idx], qdd0[idx] = parts[:, 2 * n_h], parts[:, 2 * n_h + 1], parts[:, -1]
        return FourierCoefficients(a, b, q0, qd0, qdd0, self.settings.period)

    def observation_matrix(self, coeffs: FourierCoefficients) -> FloatArray:
        """H_b (eq. 3): W_b at every sample, rows of the moving joints, base columns.

        Returns:
            (N_m * n_moving, n_base).
        """
        q, qd, qdd = coeffs.evaluate(self.times, self.basis)
        return self.plan(q.T, qd.T, qdd.T)

    def objective(self, x: FloatArray) -> float:
        """The criterion of H_b for a corrected decision vector.

        cond comes from the Gram matrix H_b^T H_b (:meth:`ObservationPlan.gram`) wherever
        that is accurate (cond <= 1e3, :func:`gram_condition`), with unit-norm columns
        D^-1 H^T H D^-1 if asked. Otherwise, and for the other criteria, H_b is filled
        transposed, rows joint-major (:meth:`ObservationPlan.stacked`): every criterion
        depends only on H_b^T H_b or on the column norms, which the order of the rows does
        not change.
        """
        q, qd, qdd = self.decode(x).evaluate(self.times, self.basis)
        states = (q.T, qd.T, qdd.T)
        if self.settings.criterion == "cond":
            g = self.plan.gram(*states, self.work, base_order=False)
            if self.settings.normalize_columns:
                norms = np.sqrt(np.diag(g))
                if not np.all(norms > 0):
                    return float("inf")
                g = g / np.outer(norms, norms)
            value = gram_condition(g)
            if value is not None:
                return value
        h_t = self.plan.stacked(*states, self.work)
        return self.score(h_t.reshape(h_t.shape[0], -1).T)

    def evaluate(self, raw: FloatArray) -> tuple[FloatArray, float]:
        """Algorithm 1 then the objective: (corrected vector, its criterion)."""
        return self.evaluate_many([raw])[0]

    def evaluate_many(self, raws: list[FloatArray]) -> list[tuple[FloatArray, float]]:
        """:meth:`evaluate` on several candidates, Algorithm 1 in one pass for all."""
        return [(x, self.objective(x)) for x in self.correct_many(raws)]

    def score(self, h: FloatArray) -> float:
        """The criterion of an observation matrix (columns normalised if asked)."""
        if self.settings.normalize_columns:
            norms = np.linalg.norm(h, axis=0)
            if not np.all(norms > 0):
                return float("inf")
            h = h / norms
        return get_criterion(self.settings.criterion)(h)


@one_blas_thread()  # small QRs and products: more threads only oversubscribe the cores
def build_problem(
    robot: Robot, limits: JointLimits, settings: ExcitationSettings
) -> ExcitationProblem:
    """Fix bounds, sample times and the base-parameter set for a task."""
    bounds = MovingBounds.from_limits(limits, settings.margin)
    # Held joints sit exactly at their value in every decoded trajectory (a = b = 0).
    held = {int(k): float(limits.fixed_value[k]) for k in np.flatnonzero(limits.fixed)}
    plan: Plan
    if settings.model == "payload":
        frame = payload_frame(robot, settings.payload_frame)
        base = BaseParameters(np.arange(10), PAYLOAD_NAMES, np.eye(10), PAYLOAD_NAMES)
        plan = PayloadPlan(robot, limits.moving, frame, held)
    else:
        base = select_base_parameters(robot, limits, settings.drives)
        plan = ObservationPlan.build(robot, limits.moving, base.columns, settings.drives, held)
    times = np.asarray(
        settings.sample_period * np.arange(1, settings.n_samples + 1), dtype=np.float64
    )
    basis = SampleBasis.at(times, 2.0 * np.pi / settings.period, settings.harmonics)
    return ExcitationProblem(robot, limits, settings, bounds, base, times, basis, plan)


@dataclass(frozen=True)
class ExcitationResult:
    """An optimised excitation trajectory.

    Attributes:
        coefficients: trajectory of every joint, SI.
        criterion: name of the criterion minimised.
        value: its value at the result.
        cond: cond(H_b) of the result, whatever the criterion.
        history: (iterations + 1,) best criterion after initialisation and each iteration.
        evaluations: objective evaluations made.
        wall_time_s: time of the optimisation loop [s].
        seed: the seed of the run.
        margins: continuous-time margins against the limits.
        stopped_early: the run ended before its iterations (time budget).
        processes: processes that evaluated candidates (1: this one only).
        history_evaluations: (len(history),) evaluations made at each ``history`` entry.
        optimizer: the ``--optimizer`` name of the optimiser that found it.
    """

    coefficients: FourierCoefficients
    criterion: str
    value: float
    cond: float
    history: FloatArray
    evaluations: int
    wall_time_s: float
    seed: int
    margins: Margins
    stopped_early: bool
    processes: int = 1
    history_evaluations: NDArray[np.intp] = field(
        default_factory=lambda: np.zeros(0, dtype=np.intp)
    )
    optimizer: str = "tlbo"

    @property
    def feasible(self) -> bool:
        return self.margins.feasible
