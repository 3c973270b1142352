"""DAQP (dual active set, dense) as a QP backend: ``[mpc] solver = "daqp"``, settings in ``[mpc.daqp]``.

DAQP takes the bounds of single variables apart from its general rows (they cost no row of the
factorisation); here every variable has one, the input boxes and the slacks' ``s >= 0``, so its
general rows are the moves, the travel and the envelope rows. Each solve starts from the active set
the previous one ended with (DAQP keeps its working set between solves); after a failure the next
solve starts cold. An active-set solve is bounded by its iteration limit: this build of DAQP has no
time limit, and a run does not depend on the machine's load.
"""

from __future__ import annotations

import time
from typing import Any

import daqp
import numpy as np

from controller.mpc.backends.base import BackendResult, QpProblem, QpStatus
from controller.settings import MpcSettings
from plant.errors import SolverError

STATUS_OF_DAQP = {1: QpStatus.SOLVED, 2: QpStatus.INACCURATE, 4: QpStatus.INACCURATE, -1: QpStatus.INFEASIBLE,
                  -2: QpStatus.FAILED, -3: QpStatus.UNBOUNDED, -4: QpStatus.ITERATION_LIMIT,
                  -5: QpStatus.NON_CONVEX, -7: QpStatus.TIME_LIMIT}
"""The project's status of each DAQP exit flag (any other flag: ``FAILED``). 2 (optimal with a soft
constraint relaxed) and 4 (optimal, a row violated by more than the tolerance) are not applied; -2 is
cycling."""

_ACTIVE, _LOWER = 1, 2
"""DAQP's constraint-state bits: in the working set, and (with it) held at the lower bound."""

ACTIVE_TOL = 1e-9
"""A simple bound is active at a warm-start point within this distance (decision units, O(1))."""


class DaqpBackend:
    """DAQP set up once on the problem, its simple bounds first.

    Parameters
    ----------
    problem : QpProblem
    settings : MpcSettings
        Its ``daqp`` table.

    Attributes
    ----------
    solver : daqp.Model
        The DAQP workspace.
    """

    name = "daqp"

    def __init__(self, problem: QpProblem, settings: MpcSettings) -> None:
        nv, m = problem.P.shape[0], problem.A.shape[0]
        general = np.setdiff1d(np.arange(m), problem.bound_rows)
        # DAQP's constraint order: one simple bound per variable (in variable order), then the general rows
        self._order = np.concatenate([problem.bound_rows, general])
        self._scale = np.concatenate([1.0 / problem.bound_scale, np.ones(general.size)])
        self._general = general
        self._nv = nv
        self._pending: np.ndarray | None = None
        self._bounds = (np.empty(0), np.empty(0))
        self.solver: Any = daqp.Model()
        upper, lower = self._row_bounds(problem.l, problem.u)
        flag, _ = self.solver.setup(np.ascontiguousarray(problem.P), problem.q,
                                    np.ascontiguousarray(problem.A[general]), upper, lower)
        if flag < 0:
            raise SolverError(f"DAQP could not be set up on the QP: exit flag {flag}, expected >= 0")
        self.solver.settings = {"iter_limit": settings.daqp.iter_limit}

    def _row_bounds(self, l: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(upper, lower)`` in DAQP's constraint order, the simple bounds divided by their coefficient."""
        upper, lower = u[self._order] * self._scale, l[self._order] * self._scale
        self._bounds = (lower[:self._nv], upper[:self._nv])
        return upper, lower

    def update(self, q: np.ndarray, l: np.ndarray, u: np.ndarray) -> None:
        upper, lower = self._row_bounds(l, u)
        if self._pending is None:
            self.solver.update(f=q, bupper=upper, blower=lower)
        else:
            self.solver.update(f=q, bupper=upper, blower=lower, sense=self._pending)
            self._pending = None

    def update_matrices(self, P: np.ndarray, A: np.ndarray) -> None:
        self.solver.update(H=np.ascontiguousarray(P), A=np.ascontiguousarray(A[self._general]))

    def warm_start(self, x: np.ndarray) -> None:
        """The next solve starts with the simple bounds (of the last update) active at ``x`` in its
        working set, the general rows out of it."""
        lower, upper = self._bounds
        sense = np.zeros(self._order.size, dtype=np.int32)
        sense[:self._nv][x >= upper - ACTIVE_TOL] = _ACTIVE
        sense[:self._nv][x <= lower + ACTIVE_TOL] = _ACTIVE | _LOWER
        self._pending = sense

    def solve(self) -> BackendResult:
        start = time.perf_counter()
        x, _, flag, info = self.solver.solve()
        elapsed = time.perf_counter() - start
        status = STATUS_OF_DAQP.get(int(flag), QpStatus.FAILED)
        if status != QpStatus.SOLVED:
            self._pending = np.zeros(self._order.size, dtype=np.int32)  # the failed working set is no start
        return BackendResult(status, int(info["iterations"]), np.asarray(x, dtype=float), elapsed)
