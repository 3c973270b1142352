"""The condensed QP of one mission phase, solver-free: its matrices, built once, and its vectors each step.

The QP
------
Prediction states (deviations from the phase trim): the model's states without the horizontal
position and the energies (:func:`controller.mpc.phase_model.prediction_states`; htauv ``(z, theta, v1,
v3, q, d_p, delta, thrust)``). In a glide ``z`` is the depth along the nominal glide path, used only by
the depth envelope (it does not feed back); level flight and hover hold it (``tracked``). Inputs
``u``: the inputs the phase moves (a glide: ``(delta_cmd, piston_speed_cmd)``, the thrust held at
zero; level flight: all three; hover: the piston alone). Over ``N`` steps the cost is::

    sum_{k=0}^{N-1} (x_k - x_s)' Q (x_k - x_s) + (u_k - u_s)' R (u_k - u_s) + (u_k - u_{k-1})' S (u_k - u_{k-1})
      + xi_N' P xi_N + sum_j rho_j s_j + w_s s_j^2,       xi_N = (x_N - x_s, u_{N-1} - u_s)

with ``Q``, ``R``, ``S``, ``P`` and the target ``(x_s, u_s)`` from :mod:`controller.mpc.costs`, and the
slacks ``s_j >= 0`` of the soft pitch and depth envelope rows (one per soft stage and quantity, an
exact penalty ``rho``). The states are eliminated: over ``N`` stages the stacked prediction is
``X = Sx dx0 + Su U + Se E``, and the cost and every row become functions of the blocked, scaled
inputs alone. Hard constraints: every input within the phase's bounds, the moves of each
rate-limited input (the elevator) within its rate, and the travel of each rate-driven actuator state
(the piston stroke) at every block end. A backend (:mod:`controller.mpc.backends`) solves it.

Decision-vector order (``v``); the inputs are deviations from the trim in units of their half
range (elevator: half its phase's bound span, piston: its speed limit), so all are O(1) (the replay
benchmark: 100 % of first inputs within 1e-3 instead of 98 %)::

    [ u_b0 (the inputs in model order), u_b1, ..., u_b(nb-1),         # one input vector per move block
      s_theta_0, ..., s_theta_(ns-1),                                 # pitch-envelope slacks, soft stages
      s_z_0, ..., s_z_(ns-1) ]                                        # depth-envelope slacks

The slacks are in units of :data:`SLACK_UNIT` (:mod:`controller.mpc.condensing`).

Constraint-row order (``A``)::

    [ input box (nb*nu) | moves of each rate-limited input (nb each) | travel of each rate-driven
      actuator state at block ends (nb each) | pitch upper, pitch lower (2 ns) | depth upper, depth
      lower (2 ns) | slacks >= 0 (2 ns) ]

The input-box and slack rows bound one variable each (:attr:`QpProblem.bound_rows`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from controller.mpc import condensing
from controller.mpc.backends.base import QpProblem
from controller.mpc.condensing import SLACK_UNIT
from controller.mpc.costs import SteadyStateTarget, augmented_lqr_problem, stage_weights, terminal_cost
from controller.mpc.ordered import matvec
from controller.mpc.phase_model import DiscreteModel
from controller.settings import PATH_STATES, MpcSettings
from plant.errors import ParameterError
from plant.model import POSITION, RATE, Actuator

__all__ = ["SLACK_UNIT", "CondensedQP", "block_lengths", "pattern"]


def block_lengths(horizon: int, blocks: int) -> list[int]:
    """Move-blocking lengths: ``blocks`` blocks over ``horizon`` steps, short first, growing
    quadratically (block ``i`` ends near ``horizon * (i / blocks)^2``)."""
    if not 1 <= blocks <= horizon:
        raise ParameterError(f"The 'blocks' setting must be in [1, horizon = {horizon}]. Got {blocks} instead.")
    ends, prev = [], 0
    for i in range(1, blocks + 1):
        end = max(prev + 1, round(horizon * (i / blocks) ** 2))
        end = min(end, horizon - (blocks - i))
        ends.append(end)
        prev = end
    return [b - a for a, b in zip([0, *ends[:-1]], ends)]


def pattern(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of a mask in CSC (column-major) order."""
    cols, rows = np.nonzero(mask.T)
    return rows, cols


class CondensedQP:
    """The condensed QP of one phase: matrices built once, vectors from the parameters each step.

    Parameters
    ----------
    dm : DiscreteModel
        The phase model.
    settings : MpcSettings
    actuators : tuple of Actuator
        The model's actuators, in input order (:attr:`plant.model.GliderModel.actuators`).
    input_bounds : mapping of str to (float, float)
        The phase's bounds of each input (e.g. the elevator's sign bound); inputs left out keep
        their actuator limits.
    depth_envelope : tuple of float
        ``(top, bottom)`` depths (m).
    setpoints : mapping of str to float
        Absolute values of the states the phase holds in steady state (one per input, e.g. pitch
        and piston position).
    tracked : tuple of str
        Path states the cost weighs all the same (the depth of level flight and hover).
    weights : mapping of str to float, optional
        The stage-cost weights by signal name; default ``settings.weights``.
    cost_states : tuple of str, optional
        The states of the stage and terminal costs, if not every state but the path states (and the
        ``tracked`` ones): a subset the others do not feed (a hover's heave and piston, decoupled at
        rest from the undamped pitch the piston cannot steer).
    """

    def __init__(self, dm: DiscreteModel, settings: MpcSettings, *, actuators: tuple[Actuator, ...],
                 input_bounds: Mapping[str, tuple[float, float]], depth_envelope: tuple[float, float],
                 setpoints: Mapping[str, float], tracked: tuple[str, ...] = (),
                 weights: Mapping[str, float] | None = None, cost_states: tuple[str, ...] | None = None) -> None:
        self.dm = dm
        self.settings = settings
        self.weights = dict(settings.weights if weights is None else weights)
        self.actuators = actuators
        bounds = {a.input: input_bounds.get(a.input, (a.low, a.high)) for a in actuators}
        self.input_bounds = {name: (low, high) for name, (low, high) in bounds.items()}
        self.rate_steps = {a.input: float(a.rate_limit) * dm.dt for a in actuators
                           if a.kind == POSITION and a.rate_limit is not None}
        self.depth_envelope = depth_envelope
        self.N = settings.horizon
        self.nx, self.nu, self.nd = dm.A.shape[0], dm.B.shape[1], dm.Bd.shape[1]
        self.lengths = block_lengths(self.N, settings.blocks)
        self.nb = len(self.lengths)
        self.block_ends = np.cumsum(self.lengths)  # stage index (1..N) at each block's end
        stride = settings.soft_stride
        self.soft_stages = np.arange(stride, self.N + 1, stride)
        self.ns = len(self.soft_stages)
        self.input_scale = np.array([0.5 * (hi - lo) for lo, hi in self.input_bounds.values()])
        self.cost_states = (tuple(n for n in dm.states if n not in PATH_STATES or n in tracked)
                            if cost_states is None else tuple(n for n in dm.states if n in cost_states))
        self.cost_idx = [dm.index(n) for n in self.cost_states]
        self.Q, self.R, self.S = stage_weights(dm, self.weights, self.cost_states)
        self._terminal_cost()
        self._target = SteadyStateTarget(dm, self.cost_idx, setpoints)
        blocking = np.zeros((self.N, self.nb))
        for b, (start, n) in enumerate(zip(np.r_[0, self.block_ends[:-1]], self.lengths)):
            blocking[start:start + n, b] = 1.0
        self.Mb = np.kron(blocking, np.eye(self.nu))  # (N nu, nb nu)
        A_seq = np.repeat(dm.A[None], self.N, axis=0)
        B_seq = np.repeat(dm.B[None], self.N, axis=0)
        self._scale_tiled = np.tile(self.input_scale, self.nb)
        Sx, Su, Se = condensing.prediction(A_seq, B_seq)
        # LTI state prediction X = Sx dx0 + Su dU + Sw (c + Bd d), for the logs and the LTV trajectory
        self._lti_pred = (Sx, Su, Se @ np.tile(np.eye(self.nx), (self.N, 1)))
        H, Fq, Arows, Lmap = condensing.assemble(self, A_seq, B_seq)
        self._H_lti, self._Fq_lti = H, Fq
        T = condensing.small_param_map(self)
        self._Fq_s, self._L_s = Fq @ T, Lmap @ T
        self._l0, self._u0 = condensing.const_bounds(self)
        env = settings.envelope
        self._q_slack = SLACK_UNIT * np.concatenate([np.full(self.ns, env.pitch_penalty),
                                                     np.full(self.ns, env.depth_penalty)])
        self._setup_matrices(H, Arows)

    # ------------------------------------------------------------ layout
    @property
    def rate_inputs(self) -> list[int]:
        """Positions of the inputs whose moves are rate limited (a position command with a rate limit)."""
        return [j for j, a in enumerate(self.actuators) if a.input in self.rate_steps]

    @property
    def travel_actuators(self) -> list[Actuator]:
        """Actuators whose input is a rate: their state's travel is a constraint at every block end."""
        return [a for a in self.actuators if a.kind == RATE]

    @property
    def n_params(self) -> int:
        """Length of the full parameter vector ``p = (dx0 (nx), E (N*nx), xs (nc), us (nu), u_prev (nu))``."""
        return self.nx + self.N * self.nx + len(self.cost_idx) + 2 * self.nu

    @property
    def n_variables(self) -> int:
        """Length of the decision vector (blocked inputs and slacks)."""
        return self.nb * self.nu + 2 * self.ns

    # ------------------------------------------------------------ costs
    def _terminal_cost(self) -> None:
        P = terminal_cost(*self.augmented_lqr_problem())
        nc, nx, nu = len(self.cost_idx), self.nx, self.nu
        ci = self.cost_idx
        self.P_aug = P
        # P over (x (nx, the path state padded with zeros), u_prev)
        self.Pxx = np.zeros((nx, nx))
        self.Pxx[np.ix_(ci, ci)] = P[:nc, :nc]
        self.Pxu = np.zeros((nx, nu))
        self.Pxu[ci, :] = P[:nc, nc:]
        self.Puu = P[nc:, nc:]

    def augmented_lqr_problem(self) -> tuple[np.ndarray, ...]:
        """``(A, B, Q, R, N)`` of the infinite-horizon problem the terminal cost solves
        (:func:`controller.mpc.costs.augmented_lqr_problem`)."""
        return augmented_lqr_problem(self.dm, self.cost_idx, self.Q, self.R, self.S)

    def target(self, d_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Steady-state target deviations ``(x_s over the cost states, u_s (nu))`` against ``d_hat``."""
        return self._target(d_hat)

    # ------------------------------------------------------------ matrices
    def _setup_matrices(self, H: np.ndarray, Arows: np.ndarray) -> None:
        nbu, nv = self.nb * self.nu, self.n_variables
        Pfull = np.zeros((nv, nv))
        Pfull[:nbu, :nbu] = H
        Pfull[nbu:, nbu:] = np.eye(2 * self.ns) * (self.settings.envelope.slack_weight * SLACK_UNIT ** 2)
        # Structural patterns (kept for LTV updates of the values): dense upper triangle of the
        # input block, slack diagonal; every input column of the prediction rows.
        p_mask = np.zeros((nv, nv), dtype=bool)
        p_mask[:nbu, :nbu] = np.triu(np.ones((nbu, nbu), dtype=bool))
        p_mask[np.arange(nbu, nv), np.arange(nbu, nv)] = True
        a_mask = Arows != 0
        n_fixed = condensing.fixed_rows(self)
        a_mask[n_fixed:n_fixed + condensing.prediction_rows(self), :nbu] = True
        self._P_pattern = pattern(p_mask)
        self._A_pattern = pattern(a_mask)
        self._Pfull = Pfull
        self._Arows = Arows
        m = Arows.shape[0]
        self._bound_rows = np.r_[np.arange(nbu), np.arange(m - 2 * self.ns, m)]
        self._bound_scale = np.r_[self._scale_tiled, np.full(2 * self.ns, SLACK_UNIT)]

    def problem(self) -> QpProblem:
        """The LTI QP a backend is set up on, its vectors at the trim (no deviation, no disturbance)."""
        ps0 = np.zeros(self._Fq_s.shape[1])
        ps0[-1] = 1.0
        bias = self._L_s @ ps0
        return QpProblem(P=self._Pfull.copy(), q=np.concatenate([self._Fq_s @ ps0, self._q_slack]),
                         A=self._Arows.copy(), l=self._l0 + bias, u=self._u0 + bias,
                         P_entries=self._P_pattern, A_entries=self._A_pattern,
                         bound_rows=self._bound_rows, bound_scale=self._bound_scale)

    # ------------------------------------------------------------ per step
    def parameters(self, dx0: np.ndarray, d_hat: np.ndarray, xs: np.ndarray, us: np.ndarray,
                   du_prev: np.ndarray) -> np.ndarray:
        """The LTI parameter vector ``ps`` (deviations from the trim)."""
        return np.concatenate([dx0, d_hat, xs, us, du_prev, [1.0]])

    def vectors(self, ps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, l, u)`` of the LTI QP at parameter ``ps`` (``l``, ``u`` with infinities)."""
        q = np.concatenate([matvec(self._Fq_s, ps), self._q_slack])
        bias = matvec(self._L_s, ps)
        return q, self._l0 + bias, self._u0 + bias

    def ltv_data(self, ps: np.ndarray, A_seq: np.ndarray, B_seq: np.ndarray,
                 e_seq: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(P, A, q, l, u, p)`` of the QP on a model per stage (deviations from the trim; ``e_seq``
        without the disturbance, which ``ps`` carries); ``p`` is the full parameter vector."""
        H, Fq, Arows, Lmap = condensing.assemble(self, A_seq, B_seq)
        p = condensing.full_params(self, ps, e_seq)
        nbu = self.nb * self.nu
        P = self._Pfull.copy()
        P[:nbu, :nbu] = H
        bias = Lmap @ p
        return P, Arows, np.concatenate([Fq @ p, self._q_slack]), self._l0 + bias, self._u0 + bias, p

    def qp_data(self, ps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(P, q, A, l, u)`` of the LTI QP at parameter ``ps`` (dense), for independent solvers."""
        q, l, u = self.vectors(ps)
        return self._Pfull.copy(), q, self._Arows.copy(), l, u

    # ------------------------------------------------------------ decision vector
    def plan_from_decision(self, v: np.ndarray) -> np.ndarray:
        """Absolute inputs over the horizon, shape (N, nu), from a decision vector (any solver's)."""
        nbu = self.nb * self.nu
        dU = self.Mb @ (np.asarray(v)[:nbu] * self._scale_tiled)
        return dU.reshape(self.N, self.nu) + self.dm.u_trim

    def decision_from_plan(self, plan: np.ndarray) -> np.ndarray:
        """A decision vector from a plan of absolute inputs (at least ``N`` rows): each block takes the
        plan's value at its first stage, the slacks zero."""
        plan = np.asarray(plan, dtype=float)
        starts = np.r_[0, self.block_ends[:-1]]
        blocks = (plan[starts] - self.dm.u_trim) / self.input_scale
        return np.concatenate([blocks.ravel(), np.zeros(2 * self.ns)])

    def predicted_states(self, ps: np.ndarray, plan: np.ndarray, ltv: tuple | None = None) -> np.ndarray:
        """Predicted absolute prediction states, stages 1..N, shape (N, nx), under a plan (N, nu);
        ``ltv``: ``(A_seq, B_seq, p)`` of :meth:`ltv_data`."""
        dU = (plan - self.dm.u_trim).ravel()
        return condensing.predict_states(self, ps, dU, self._lti_pred, ltv)

    def unconstrained_gain(self) -> np.ndarray:
        """The linear law the MPC equals while no constraint is active (LTI phase model).

        Returns
        -------
        numpy.ndarray, shape (nu, nc + nu)
            ``K`` with ``u - u_trim - u_s = -K xi``, ``xi = (x - x_trim - x_s over the cost states,
            u_prev - u_trim - u_s)``. Without move blocking and with the Riccati terminal cost it is
            the infinite-horizon LQR gain of :meth:`augmented_lqr_problem` for any horizon.
        """
        # unconstrained (scaled) U* = -sol @ p
        sol = np.linalg.solve(self._H_lti, self._Fq_lti) * np.tile(self.input_scale, self.nb)[:, None]
        nx, N, nc, nu = self.nx, self.N, len(self.cost_idx), self.nu
        cols = list(self.cost_idx) + list(range(nx + N * nx + nc + nu, nx + N * nx + nc + 2 * nu))
        return sol[:nu, cols]
