"""OSQP (ADMM, sparse) as a QP backend: the default, with the ``[mpc.osqp]`` settings."""

from __future__ import annotations

import ctypes
import signal
import time
from collections.abc import Callable
from typing import Any, cast

import numpy as np
import osqp
import scipy.sparse as sp

from controller.mpc.backends.base import BackendResult, QpProblem, QpStatus
from controller.settings import MpcSettings
from plant import interrupts

_OSQP_INF = float(osqp.constant("OSQP_INFTY"))
_OSQP_SIGINT = int(osqp.SolverStatus["OSQP_SIGINT"])


def _interrupt_record() -> Callable[[], int] | None:
    """OSQP's record of a SIGINT during the last solve (``osqp_is_interrupted`` of its extension), or None
    where the extension does not export it.

    OSQP sets its own SIGINT handler for the whole of a solve but gives up only between iterations: a
    Ctrl-C during the polish or after the last iteration ends the solve "solved", with the signal taken
    from Python all the same; the record says it came.
    """
    try:
        from osqp import ext_builtin

        record = ctypes.CDLL(ext_builtin.__file__).osqp_is_interrupted
    except (ImportError, OSError, AttributeError):
        return None
    record.restype, record.argtypes = ctypes.c_int, []
    return cast(Callable[[], int], record)


_INTERRUPTED = _interrupt_record()

_STATUSES = {"OSQP_SOLVED": QpStatus.SOLVED, "OSQP_SOLVED_INACCURATE": QpStatus.INACCURATE,
             "OSQP_PRIMAL_INFEASIBLE": QpStatus.INFEASIBLE, "OSQP_PRIMAL_INFEASIBLE_INACCURATE": QpStatus.INFEASIBLE,
             "OSQP_DUAL_INFEASIBLE": QpStatus.UNBOUNDED, "OSQP_DUAL_INFEASIBLE_INACCURATE": QpStatus.UNBOUNDED,
             "OSQP_MAX_ITER_REACHED": QpStatus.ITERATION_LIMIT, "OSQP_TIME_LIMIT_REACHED": QpStatus.TIME_LIMIT,
             "OSQP_NON_CVX": QpStatus.NON_CONVEX}
STATUS_OF_OSQP = {int(osqp.SolverStatus[name]): status for name, status in _STATUSES.items()}
"""The project's status of each OSQP ``info.status_val`` (any other value: ``FAILED``)."""


def csc(M: np.ndarray, entries: tuple[np.ndarray, np.ndarray]) -> sp.csc_matrix:
    """A CSC matrix holding exactly the ``entries`` of ``M`` (explicit zeros kept)."""
    rows, cols = entries
    n_cols = M.shape[1]
    indptr = np.zeros(n_cols + 1, dtype=np.int64)
    np.add.at(indptr, cols + 1, 1)
    indptr = np.cumsum(indptr)
    return sp.csc_matrix((M[rows, cols], rows, indptr), shape=M.shape)


class OsqpBackend:
    """OSQP set up once on the problem (sparse, with the structural entries kept for LTV updates).

    Parameters
    ----------
    problem : QpProblem
    settings : MpcSettings
        Its ``osqp`` table; OSQP warm-starts from its previous solution and adapts rho.

    Attributes
    ----------
    solver : osqp.OSQP
        The OSQP object.
    """

    name = "osqp"

    def __init__(self, problem: QpProblem, settings: MpcSettings) -> None:
        o = settings.osqp
        self._P_entries, self._A_entries = problem.P_entries, problem.A_entries
        self.solver: Any = osqp.OSQP()
        self.solver.setup(csc(problem.P, problem.P_entries), problem.q, csc(problem.A, problem.A_entries),
                          problem.l, problem.u,
                          eps_abs=o.eps_abs, eps_rel=o.eps_rel, rho=o.rho, max_iter=o.max_iter,
                          time_limit=o.time_limit, polishing=o.polishing,
                          polish_refine_iter=o.polish_refine_iter, scaling=o.scaling,
                          check_termination=o.check_termination,
                          adaptive_rho_interval=o.adaptive_rho_interval,
                          adaptive_rho_tolerance=o.adaptive_rho_tolerance,
                          warm_starting=True, verbose=False, adaptive_rho=True)

    def _core(self) -> Any:
        """OSQP 1.x's extension object (``OSQP._solver``), which skips the 20-60 us of result packing
        that the public ``solve()`` adds per call; None where an OSQP release lacks it."""
        core = getattr(self.solver, "_solver", None)
        if core is not None and hasattr(core, "update_data_vec") and hasattr(core, "solution"):
            return core
        return None

    def update(self, q: np.ndarray, l: np.ndarray, u: np.ndarray) -> None:
        # OSQP's infinity in place of inf
        l, u = np.maximum(l, -_OSQP_INF), np.minimum(u, _OSQP_INF)
        core = self._core()
        if core is not None:
            core.update_data_vec(q=q, l=l, u=u)
        else:
            self.solver.update(q=q, l=l, u=u)

    def update_matrices(self, P: np.ndarray, A: np.ndarray) -> None:
        self.solver.update(Px=P[self._P_entries[0], self._P_entries[1]],
                           Ax=A[self._A_entries[0], self._A_entries[1]])

    def warm_start(self, x: np.ndarray) -> None:
        self.solver.warm_start(x=x)

    def solve(self) -> BackendResult:
        core = self._core()
        start = time.perf_counter()
        if core is not None:
            core.solve()
            info = core.info
            x = np.array(core.solution.x, dtype=float)
        else:
            result = self.solver.solve(raise_error=False)  # the status is checked by the caller
            info = result.info
            x = np.array(result.x, dtype=float)
        elapsed = time.perf_counter() - start
        if int(info.status_val) == _OSQP_SIGINT or (_INTERRUPTED is not None and _INTERRUPTED()):
            # OSQP takes Ctrl-C itself while it solves (Python's handler never runs): stop, as Python would have
            interrupts.interrupt(signal.SIGINT)
        return BackendResult(STATUS_OF_OSQP.get(int(info.status_val), QpStatus.FAILED), int(info.iter), x, elapsed)
