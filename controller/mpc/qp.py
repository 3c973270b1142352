"""The QP of one mission phase on its backend: the condensed QP (:mod:`controller.mpc.condensed`),
built once, updated and solved each step by the backend ``[mpc] solver`` names
(:mod:`controller.mpc.backends`: OSQP by default, or DAQP).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from controller.mpc.backends import QpBackend, QpStatus, make_backend
from controller.mpc.condensed import SLACK_UNIT, CondensedQP
from controller.mpc.phase_model import DiscreteModel
from controller.settings import MpcSettings
from plant.model import Actuator


def _largest(v: np.ndarray) -> float:
    """The largest entry of ``v``, 0 for an empty vector (a slack's value in the log)."""
    return max(float(v.max()), 0.0) if v.size else 0.0


@dataclass(frozen=True)
class QpSolution:
    """Result of one QP solve.

    Attributes
    ----------
    u0 : numpy.ndarray
        First input of the plan, absolute (nu,), before projection.
    plan : numpy.ndarray
        Absolute inputs over the horizon, shape (N, nu).
    states : numpy.ndarray
        Predicted absolute prediction states, stages 1..N, shape (N, nx).
    slack_pitch, slack_depth : float
        Largest slack of each envelope (rad, m).
    status : QpStatus
        The backend's outcome; only ``QpStatus.SOLVED`` is applied.
    iterations : int
    solve_time : float
        Wall time of the vector updates and the solve (s).
    """

    u0: np.ndarray
    plan: np.ndarray
    slack_pitch: float
    slack_depth: float
    status: QpStatus
    iterations: int
    solve_time: float
    predict: Callable[[], np.ndarray] = field(repr=False, compare=False, default=lambda: np.zeros((0, 0)))

    @property
    def solved(self) -> bool:
        return self.status == QpStatus.SOLVED

    @functools.cached_property
    def states(self) -> np.ndarray:
        """Predicted absolute prediction states, stages 1..N, shape (N, nx) (computed when first asked)."""
        return self.predict()


class PhaseQP(CondensedQP):
    """The condensed QP of one phase (:class:`controller.mpc.condensed.CondensedQP`, same parameters) with
    its backend, set up once.

    Attributes
    ----------
    backend : QpBackend
        The solver ``settings.solver`` names.
    last : QpSolution or None
        The latest solution.
    """

    def __init__(self, dm: DiscreteModel, settings: MpcSettings, *, actuators: tuple[Actuator, ...],
                 input_bounds: Mapping[str, tuple[float, float]], depth_envelope: tuple[float, float],
                 setpoints: Mapping[str, float], tracked: tuple[str, ...] = (),
                 weights: Mapping[str, float] | None = None, cost_states: tuple[str, ...] | None = None) -> None:
        super().__init__(dm, settings, actuators=actuators, input_bounds=input_bounds, depth_envelope=depth_envelope,
                         setpoints=setpoints, tracked=tracked, weights=weights, cost_states=cost_states)
        self.backend: QpBackend = make_backend(self.problem(), settings)
        self.last: QpSolution | None = None

    def solve(self, ps: np.ndarray, ltv: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> QpSolution:
        """Update the vectors (and in LTV mode the matrices), warm-start and solve.

        Parameters
        ----------
        ps : numpy.ndarray
            LTI parameter vector from :meth:`parameters`.
        ltv : tuple of numpy.ndarray, optional
            ``(A_seq (N, nx, nx), B_seq (N, nx, nu), e_seq (N, nx))``: a model per stage in deviations
            from the trim (``e_seq`` excludes the disturbance, which ``ps`` carries).
        """
        start = time.perf_counter()
        if ltv is None:
            q, l, u = self.vectors(ps)
            pred = None
        else:
            P, A, q, l, u, p = self.ltv_data(ps, *ltv)
            self.backend.update_matrices(P, A)
            pred = (ltv[0], ltv[1], p)
        self.backend.update(q, l, u)
        result = self.backend.solve()
        elapsed = time.perf_counter() - start
        v, status = result.x, result.status
        nbu = self.nb * self.nu
        if v.size != self.n_variables or not np.isfinite(v).all():
            v = np.zeros(self.n_variables)
            status = status if status != QpStatus.SOLVED else QpStatus.FAILED
        plan = self.plan_from_decision(v)
        sol = QpSolution(u0=plan[0].copy(), plan=plan,
                         predict=functools.partial(self.predicted_states, ps, plan, pred),
                         slack_pitch=SLACK_UNIT * _largest(v[nbu:nbu + self.ns]),
                         slack_depth=SLACK_UNIT * _largest(v[nbu + self.ns:]),
                         status=status, iterations=result.iterations, solve_time=elapsed)
        self.last = sol
        return sol

    def warm_start(self, plan: np.ndarray) -> None:
        """Start the next solve from a plan of absolute inputs over this QP's inputs (at least ``N``
        rows; e.g. another phase's plan shifted by one step): each block takes the plan's value at its
        first stage, the slacks zero."""
        self.backend.warm_start(self.decision_from_plan(plan))
