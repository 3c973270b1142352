"""The condensed QP of one mission phase on OSQP, built once and updated each step.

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

with ``Q``, ``R``, ``S`` diagonal from the weights by signal name (``mpc.weights``, or the phase's
``mpc.level.weights`` / ``mpc.hover.weights``: a state, an input, ``<input>_move``), ``P`` the
discrete Riccati solution of the model augmented with the previous input
(``scipy.linalg.solve_discrete_are``), and the slacks ``s_j >= 0`` of the soft pitch and depth
envelope rows (one per soft stage and quantity, an exact penalty ``rho``). The states are
eliminated (condensed form, :mod:`controller.mpc.condensed`). Hard constraints: every input within the
phase's bounds, the moves of each rate-limited input (the elevator) within its rate, and the travel
of each rate-driven actuator state (the piston stroke) at every block end.

Decision-vector order (OSQP ``x``); the inputs are deviations from the trim in units of their half
range (elevator: half its phase's bound span, piston: its speed limit), so all are O(1) (the replay
benchmark: 100 % of first inputs within 1e-3 instead of 98 %)::

    [ u_b0 (the inputs in model order), u_b1, ..., u_b(nb-1),         # one input vector per move block
      s_theta_0, ..., s_theta_(ns-1),                                 # pitch-envelope slacks, soft stages
      s_z_0, ..., s_z_(ns-1) ]                                        # depth-envelope slacks

The slacks are in units of :data:`controller.mpc.condensed.SLACK_UNIT`.

Constraint-row order (OSQP ``A``)::

    [ input box (nb*nu) | moves of each rate-limited input (nb each) | travel of each rate-driven
      actuator state at block ends (nb each) | pitch upper, pitch lower (2 ns) | depth upper, depth
      lower (2 ns) | slacks >= 0 (2 ns) ]
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import osqp
import scipy.linalg

from controller.mpc.condensed import SLACK_UNIT, Condensing, block_lengths, csc, pattern
from controller.mpc.phase_model import DiscreteModel
from controller.settings import MOVE_SUFFIX, PATH_STATES, MpcSettings
from plant.errors import ParameterError, SolverError
from plant.model import POSITION, Actuator

STATUS_SOLVED = int(osqp.SolverStatus.OSQP_SOLVED)
_OSQP_INF = float(osqp.constant("OSQP_INFTY"))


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
    status : int
        OSQP ``info.status_val``.
    iterations : int
    solve_time : float
        Wall time of the vector updates and the solve (s).
    """

    u0: np.ndarray
    plan: np.ndarray
    slack_pitch: float
    slack_depth: float
    status: int
    iterations: int
    solve_time: float
    predict: Callable[[], np.ndarray] = field(repr=False, compare=False, default=lambda: np.zeros((0, 0)))

    @property
    def solved(self) -> bool:
        return self.status == STATUS_SOLVED

    @functools.cached_property
    def states(self) -> np.ndarray:
        """Predicted absolute prediction states, stages 1..N, shape (N, nx) (computed when first asked)."""
        return self.predict()


class PhaseQP(Condensing):
    """The condensed QP of one phase, built once and updated each step.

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
        self._setup_weights()
        self._setup_target(setpoints)
        blocking = np.zeros((self.N, self.nb))
        for b, (start, n) in enumerate(zip(np.r_[0, self.block_ends[:-1]], self.lengths)):
            blocking[start:start + n, b] = 1.0
        self.Mb = np.kron(blocking, np.eye(self.nu))  # (N nu, nb nu)
        A_seq = np.repeat(dm.A[None], self.N, axis=0)
        B_seq = np.repeat(dm.B[None], self.N, axis=0)
        self._scale_tiled = np.tile(self.input_scale, self.nb)
        Sx, Su, Se = self._prediction(A_seq, B_seq)
        # LTI state prediction X = Sx dx0 + Su dU + Sw (c + Bd d), for the logs and the LTV trajectory
        self._lti_pred = (Sx, Su, Se @ np.tile(np.eye(self.nx), (self.N, 1)))
        H, Fq, Arows, Lmap = self._assemble(A_seq, B_seq)
        self._lti_maps(Fq, Lmap)
        self._H_lti = H
        self._Fq_lti = Fq
        self._setup_osqp(H, Arows)
        self.last: QpSolution | None = None

    # ------------------------------------------------------------ cost pieces
    def _setup_weights(self) -> None:
        w = self.weights
        dm = self.dm
        self.Q = np.diag([w.get(n, 0.0) if n in self.cost_states else 0.0 for n in dm.states])
        self.R = np.diag([w.get(n, 0.0) for n in dm.inputs])
        self.S = np.diag([w.get(n + MOVE_SUFFIX, 0.0) for n in dm.inputs])
        Aa, Ba, Qa, Ra, Na = self.augmented_lqr_problem()
        reason = ""
        try:
            P = scipy.linalg.solve_discrete_are(Aa, Ba, Qa, Ra, s=Na)
            K = np.linalg.solve(Ra + Ba.T @ P @ Ba, Ba.T @ P @ Aa + Na.T)
            radius = float(np.max(np.abs(np.linalg.eigvals(Aa - Ba @ K))))
            if radius >= 1.0 - 1e-9:
                reason = f"the closed loop keeps an eigenvalue of modulus {radius:.6f}"
        except (np.linalg.LinAlgError, ValueError) as exc:
            reason = str(exc)
        if reason:
            raise ParameterError("no terminal cost: the discrete Riccati equation has no stabilising solution "
                                 "for these weights (every drifting state needs weight, e.g. "
                                 f"'mpc.weights.d_p' > 0): {reason}")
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
        """``(A, B, Q, R, N)`` of the infinite-horizon problem the QP's terminal cost solves.

        State ``xi = (x - x_s over the cost states, u_prev - u_s)``, input ``u - u_s``, stage cost
        ``xi' Q xi + v' R v + 2 xi' N v``, equal to the MPC stage cost with the move penalty.
        """
        dm = self.dm
        c = self.cost_idx
        A, B = dm.A[np.ix_(c, c)], dm.B[c, :]
        nc, nu = len(c), self.nu
        Aa = np.block([[A, np.zeros((nc, nu))], [np.zeros((nu, nc + nu))]])
        Ba = np.vstack([B, np.eye(nu)])
        Qa = scipy.linalg.block_diag(self.Q[np.ix_(c, c)], self.S)
        Ra = self.R + self.S
        Na = np.vstack([np.zeros((nc, nu)), -self.S])
        return Aa, Ba, Qa, Ra, Na

    def _setup_target(self, setpoints: Mapping[str, float]) -> None:
        dm = self.dm
        c = self.cost_idx
        nc, nu = len(c), self.nu
        tracked = list(setpoints)
        Cr = np.zeros((len(tracked), nc))
        for i, name in enumerate(tracked):
            Cr[i, self.cost_states.index(name)] = 1.0
        K = np.block([[dm.A[np.ix_(c, c)] - np.eye(nc), dm.B[c, :]], [Cr, np.zeros((len(tracked), nu))]])
        if K.shape[0] != K.shape[1] or np.linalg.matrix_rank(K) < K.shape[0]:
            raise SolverError(f"no steady-state target: the phase model cannot hold {', '.join(tracked)} "
                              "independently (singular target equations)")
        self._target_inv = np.linalg.inv(K)
        self._target_Bd = dm.Bd[self.cost_idx]
        self._target_ref = np.array([setpoints[n] for n in tracked]) - dm.x_trim[[dm.index(n) for n in tracked]]

    def target(self, d_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Steady-state target deviations ``(x_s over the cost states, u_s (nu))`` against ``d_hat``."""
        rhs = np.concatenate([-(self._target_Bd @ d_hat), self._target_ref])
        sol = self._target_inv @ rhs
        nc = len(self.cost_idx)
        return sol[:nc], sol[nc:]

    # ------------------------------------------------------------ solver set-up
    def _lti_maps(self, Fq: np.ndarray, Lmap: np.ndarray) -> None:
        T = self._small_param_map()
        self._Fq_s = Fq @ T
        self._L_s = Lmap @ T
        self._l0, self._u0 = self._const_bounds()
        # OSQP's infinity in place of inf: a finite bias added to it stays OSQP's infinity
        self._l0_osqp = np.maximum(self._l0, -_OSQP_INF)
        self._u0_osqp = np.minimum(self._u0, _OSQP_INF)
        env = self.settings.envelope
        self._q_slack = SLACK_UNIT * np.concatenate([np.full(self.ns, env.pitch_penalty),
                                                     np.full(self.ns, env.depth_penalty)])

    def _setup_osqp(self, H: np.ndarray, Arows: np.ndarray) -> None:
        nbu = self.nb * self.nu
        nv = nbu + 2 * self.ns
        Pfull = np.zeros((nv, nv))
        Pfull[:nbu, :nbu] = H
        Pfull[nbu:, nbu:] = np.eye(2 * self.ns) * (self.settings.envelope.slack_weight * SLACK_UNIT ** 2)
        # Structural patterns (kept for LTV updates of the values): dense upper triangle of the
        # input block, slack diagonal; every input column of the prediction rows.
        p_mask = np.zeros((nv, nv), dtype=bool)
        p_mask[:nbu, :nbu] = np.triu(np.ones((nbu, nbu), dtype=bool))
        p_mask[np.arange(nbu, nv), np.arange(nbu, nv)] = True
        a_mask = Arows != 0
        n_fixed = self._fixed_rows()
        a_mask[n_fixed:n_fixed + self._prediction_rows(), :nbu] = True
        self._P_pattern = pattern(p_mask)
        self._A_pattern = pattern(a_mask)
        P = csc(Pfull, self._P_pattern)
        A = csc(Arows, self._A_pattern)
        o = self.settings.osqp
        self.solver = osqp.OSQP()
        ps0 = np.zeros(self._Fq_s.shape[1])
        ps0[-1] = 1.0
        self.solver.setup(P, np.concatenate([self._Fq_s @ ps0, self._q_slack]), A,
                          self._l0 + self._L_s @ ps0, self._u0 + self._L_s @ ps0,
                          eps_abs=o.eps_abs, eps_rel=o.eps_rel, rho=o.rho, max_iter=o.max_iter,
                          time_limit=o.time_limit, polishing=o.polishing,
                          polish_refine_iter=o.polish_refine_iter, scaling=o.scaling,
                          check_termination=o.check_termination,
                          adaptive_rho_interval=o.adaptive_rho_interval,
                          adaptive_rho_tolerance=o.adaptive_rho_tolerance,
                          warm_starting=True, verbose=False, adaptive_rho=True)
        self._Pfull = Pfull
        self._Arows = Arows

    # ------------------------------------------------------------ per step
    def parameters(self, dx0: np.ndarray, d_hat: np.ndarray, xs: np.ndarray, us: np.ndarray,
                   du_prev: np.ndarray) -> np.ndarray:
        """The LTI parameter vector ``ps`` (deviations from the trim)."""
        return np.concatenate([dx0, d_hat, xs, us, du_prev, [1.0]])

    def qp_data(self, ps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(P, q, A, l, u)`` of the LTI QP at parameter ``ps`` (dense), for independent solvers."""
        q = np.concatenate([self._Fq_s @ ps, self._q_slack])
        bias = self._L_s @ ps
        return self._Pfull.copy(), q, self._Arows.copy(), self._l0 + bias, self._u0 + bias

    def _solve_vectors(self, q: np.ndarray, l: np.ndarray, u: np.ndarray) -> tuple[int, int, np.ndarray]:
        """Update ``q, l, u``, solve warm-started, and return ``(status, iterations, x)``.

        OSQP 1.x's extension object (``OSQP._solver``) skips the 20-60 us of result packing that the
        public ``solve()`` adds per call; where an OSQP release lacks it, the public API is used.
        """
        core = getattr(self.solver, "_solver", None)
        if core is not None and hasattr(core, "update_data_vec") and hasattr(core, "solution"):
            core.update_data_vec(q=q, l=l, u=u)
            core.solve()
            info = core.info
            return int(info.status_val), int(info.iter), np.array(core.solution.x, dtype=float)
        self.solver.update(q=q, l=l, u=u)
        result = self.solver.solve(raise_error=False)  # the status is checked by the caller
        return int(result.info.status_val), int(result.info.iter), np.array(result.x, dtype=float)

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
            q = np.concatenate([self._Fq_s @ ps, self._q_slack])
            bias = self._L_s @ ps
            pred = None
        else:
            A_seq, B_seq, e_seq = ltv
            H, Fq, Arows, Lmap = self._assemble(A_seq, B_seq)
            p = self._full_params(ps, e_seq)
            nbu = self.nb * self.nu
            self._Pfull[:nbu, :nbu] = H
            q = np.concatenate([Fq @ p, self._q_slack])
            bias = Lmap @ p
            self.solver.update(Px=self._Pfull[self._P_pattern[0], self._P_pattern[1]],
                               Ax=Arows[self._A_pattern[0], self._A_pattern[1]])
            pred = (A_seq, B_seq, p)
        status, iterations, v = self._solve_vectors(q, self._l0_osqp + bias, self._u0_osqp + bias)
        elapsed = time.perf_counter() - start
        nbu = self.nb * self.nu
        if v.size != nbu + 2 * self.ns or not np.isfinite(v).all():
            v = np.zeros(nbu + 2 * self.ns)
            status = status if status != STATUS_SOLVED else -1
        plan = self.plan_from_decision(v)
        dU = (plan - self.dm.u_trim).ravel()
        sol = QpSolution(u0=plan[0].copy(), plan=plan,
                         predict=functools.partial(self._predict_states, ps, dU, self._lti_pred, pred),
                         slack_pitch=SLACK_UNIT * _largest(v[nbu:nbu + self.ns]),
                         slack_depth=SLACK_UNIT * _largest(v[nbu + self.ns:]),
                         status=status, iterations=iterations, solve_time=elapsed)
        self.last = sol
        return sol

    def warm_start(self, plan: np.ndarray) -> None:
        """Start the next solve from a plan of absolute inputs over this QP's inputs (at least ``N``
        rows; e.g. another phase's plan shifted by one step): each block takes the plan's value at its
        first stage, the slacks zero."""
        plan = np.asarray(plan, dtype=float)
        starts = np.r_[0, self.block_ends[:-1]]
        blocks = (plan[starts] - self.dm.u_trim) / self.input_scale
        self.solver.warm_start(x=np.concatenate([blocks.ravel(), np.zeros(2 * self.ns)]))

    def plan_from_decision(self, v: np.ndarray) -> np.ndarray:
        """Absolute inputs over the horizon, shape (N, nu), from a decision vector (any solver's)."""
        nbu = self.nb * self.nu
        dU = self.Mb @ (np.asarray(v)[:nbu] * self._scale_tiled)
        return dU.reshape(self.N, self.nu) + self.dm.u_trim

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
