"""The cost pieces of a phase's QP, solver-free: stage weights, the Riccati terminal cost and the
steady-state target.

The stage cost weighs the cost states' deviations from the target ``x_s`` (``Q``), the inputs'
from ``u_s`` (``R``) and their moves (``S``), all diagonal from the weights by signal name. The
terminal cost ``xi_N' P xi_N`` is the discrete Riccati solution of the model augmented with the
previous input (:func:`augmented_lqr_problem`), so that without constraints the MPC is the
infinite-horizon LQR law. The target ``(x_s, u_s)`` holds the phase's set points in steady state
against the estimated disturbance (:class:`SteadyStateTarget`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import scipy.linalg

from controller.mpc.ordered import matvec
from controller.mpc.phase_model import DiscreteModel
from controller.settings import MOVE_SUFFIX
from plant.errors import ParameterError, SolverError

STABLE_MARGIN = 1e-9
"""The terminal cost's closed loop must have every eigenvalue's modulus below ``1 - STABLE_MARGIN``."""


def stage_weights(dm: DiscreteModel, weights: Mapping[str, float],
                  cost_states: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Q (nx, nx), R (nu, nu), S (nu, nu))``, diagonal, from the weights by signal name (states out of
    ``cost_states`` weigh nothing; ``<input>_move`` names a move weight)."""
    Q = np.diag([weights.get(n, 0.0) if n in cost_states else 0.0 for n in dm.states])
    R = np.diag([weights.get(n, 0.0) for n in dm.inputs])
    S = np.diag([weights.get(n + MOVE_SUFFIX, 0.0) for n in dm.inputs])
    return Q, R, S


def augmented_lqr_problem(dm: DiscreteModel, cost_idx: list[int], Q: np.ndarray, R: np.ndarray,
                          S: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(A, B, Q, R, N)`` of the infinite-horizon problem the terminal cost solves.

    State ``xi = (x - x_s over the cost states, u_prev - u_s)``, input ``u - u_s``, stage cost
    ``xi' Q xi + v' R v + 2 xi' N v``, equal to the MPC stage cost with the move penalty.
    """
    c = cost_idx
    A, B = dm.A[np.ix_(c, c)], dm.B[c, :]
    nc, nu = len(c), dm.B.shape[1]
    Aa = np.block([[A, np.zeros((nc, nu))], [np.zeros((nu, nc + nu))]])
    Ba = np.vstack([B, np.eye(nu)])
    Qa = scipy.linalg.block_diag(Q[np.ix_(c, c)], S)
    Ra = R + S
    Na = np.vstack([np.zeros((nc, nu)), -S])
    return Aa, Ba, Qa, Ra, Na


def terminal_cost(Aa: np.ndarray, Ba: np.ndarray, Qa: np.ndarray, Ra: np.ndarray, Na: np.ndarray) -> np.ndarray:
    """The stabilising solution ``P`` of the discrete Riccati equation of :func:`augmented_lqr_problem`.

    Raises
    ------
    ParameterError
        If there is none for these weights (a drifting state without weight).
    """
    reason = ""
    try:
        P = scipy.linalg.solve_discrete_are(Aa, Ba, Qa, Ra, s=Na)
        K = np.linalg.solve(Ra + Ba.T @ P @ Ba, Ba.T @ P @ Aa + Na.T)
        radius = float(np.max(np.abs(np.linalg.eigvals(Aa - Ba @ K))))
        if radius >= 1.0 - STABLE_MARGIN:
            reason = f"the closed loop keeps an eigenvalue of modulus {radius:.6f}"
    except (np.linalg.LinAlgError, ValueError) as exc:
        reason = str(exc)
    if reason:
        raise ParameterError("no terminal cost: the discrete Riccati equation has no stabilising solution "
                             "for these weights (every drifting state needs weight, e.g. "
                             f"'mpc.weights.d_p' > 0): {reason}")
    return P


class SteadyStateTarget:
    """The steady state ``(x_s, u_s)`` that holds the set points against a constant disturbance.

    It solves ``[[A - I, B], [C_r, 0]] (x_s, u_s) = (-Bd d, r)`` over the cost states, ``C_r``
    selecting the set-point states and ``r`` their set points (deviations from the trim).

    Parameters
    ----------
    dm : DiscreteModel
    cost_idx : list of int
        Positions of the cost states among the model's.
    setpoints : mapping of str to float
        Absolute set point of each held state, one per input.

    Raises
    ------
    SolverError
        If the model cannot hold the set points independently (singular equations).
    """

    def __init__(self, dm: DiscreteModel, cost_idx: list[int], setpoints: Mapping[str, float]) -> None:
        c = cost_idx
        nc, nu = len(c), dm.B.shape[1]
        tracked = list(setpoints)
        cost_states = [dm.states[i] for i in c]
        Cr = np.zeros((len(tracked), nc))
        for i, name in enumerate(tracked):
            Cr[i, cost_states.index(name)] = 1.0
        equations = np.block([[dm.A[np.ix_(c, c)] - np.eye(nc), dm.B[c, :]], [Cr, np.zeros((len(tracked), nu))]])
        if equations.shape[0] != equations.shape[1] or np.linalg.matrix_rank(equations) < equations.shape[0]:
            raise SolverError(f"no steady-state target: the phase model cannot hold {', '.join(tracked)} "
                              "independently (singular target equations)")
        self._inverse = np.linalg.inv(equations)
        self._Bd = dm.Bd[c]
        self._ref = np.array([setpoints[n] for n in tracked]) - dm.x_trim[[dm.index(n) for n in tracked]]
        self._nc = nc

    def __call__(self, d_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Target deviations ``(x_s over the cost states (nc), u_s (nu))`` against ``d_hat`` (nd)."""
        sol = matvec(self._inverse, np.concatenate([-matvec(self._Bd, d_hat), self._ref]))
        return sol[:self._nc], sol[self._nc:]
