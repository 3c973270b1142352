"""What every QP backend takes and gives: the problem, the protocol, the status and the result.

A backend solves ``min 1/2 v' P v + q' v  subject to  l <= A v <= u`` (:class:`QpProblem`): it is set
up once on the condensed QP of a phase, and each step takes new vectors ``q, l, u`` (and in LTV mode
new values of ``P`` and ``A`` on the same structure), starts from its previous solution unless told
otherwise, and reports one of the project's own statuses (:class:`QpStatus`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Protocol

import numpy as np


class QpStatus(enum.IntEnum):
    """Outcome of one solve, whichever backend ran it (the ``status`` column of the MPC log).

    Only ``SOLVED`` is applied; every other status makes the controller fall back to the shifted
    previous plan or the clipped unconstrained law.
    """

    SOLVED = 1
    """Solved to the backend's tolerances."""
    INACCURATE = 2
    """Stopped near a solution, not within the tolerances."""
    INFEASIBLE = 3
    """The constraints admit no point (the soft envelopes make this a numerical failure)."""
    UNBOUNDED = 4
    """The cost is unbounded below (the QP is strictly convex: a numerical failure)."""
    ITERATION_LIMIT = 5
    """The backend's iteration limit was reached."""
    TIME_LIMIT = 6
    """The backend's time limit was reached."""
    NON_CONVEX = 7
    """The Hessian was found not positive definite."""
    FAILED = 8
    """Any other failure (cycling, a non-finite or missing solution, an interrupted solve)."""


@dataclass(frozen=True)
class QpProblem:
    """One condensed QP, dense, as a backend is set up on it.

    Attributes
    ----------
    P : numpy.ndarray, shape (nv, nv)
        Hessian, symmetric positive definite.
    q : numpy.ndarray, shape (nv,)
        Linear term.
    A : numpy.ndarray, shape (m, nv)
        Constraint rows.
    l, u : numpy.ndarray, shape (m,)
        Row bounds, ``-inf`` / ``inf`` where a side is free.
    P_entries, A_entries : tuple of numpy.ndarray
        ``(rows, cols)`` of the structural entries of ``P`` (upper triangle) and ``A``, in CSC order:
        every entry an LTV update may make non-zero.
    bound_rows : numpy.ndarray of int, shape (nv,)
        The row of ``A`` that bounds each variable alone (``bound_scale[j] * v_j``), for backends that
        take simple bounds apart from the general rows.
    bound_scale : numpy.ndarray, shape (nv,)
        The positive coefficient of each variable in its bound row.
    """

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray
    l: np.ndarray
    u: np.ndarray
    P_entries: tuple[np.ndarray, np.ndarray]
    A_entries: tuple[np.ndarray, np.ndarray]
    bound_rows: np.ndarray
    bound_scale: np.ndarray


@dataclass(frozen=True)
class BackendResult:
    """What one solve returned.

    Attributes
    ----------
    status : QpStatus
    iterations : int
        The backend's own count (ADMM iterations of OSQP, active-set changes of DAQP).
    x : numpy.ndarray, shape (nv,)
        The solution, or the backend's last iterate when not solved.
    solve_time : float
        Wall time of the solve call alone (s).
    """

    status: QpStatus
    iterations: int
    x: np.ndarray
    solve_time: float


class QpBackend(Protocol):
    """A QP solver set up once on a :class:`QpProblem` and updated each step."""

    name: str

    def update(self, q: np.ndarray, l: np.ndarray, u: np.ndarray) -> None:
        """New linear term and bounds (row order and infinities as in :class:`QpProblem`)."""
        ...

    def update_matrices(self, P: np.ndarray, A: np.ndarray) -> None:
        """New values of ``P`` and ``A`` (dense, same shapes), non-zero only on the structural entries."""
        ...

    def warm_start(self, x: np.ndarray) -> None:
        """Start the next solve from ``x`` (nv,) instead of the previous solution."""
        ...

    def solve(self) -> BackendResult:
        """Solve the current problem."""
        ...
