"""Linear MPC of the HTAUV pitch on OSQP, scheduled by mission phase.

Overview
--------
Each mission phase (dive, climb) has its trim point, its ZOH-discretised linear
model and one condensed QP (:class:`PhaseQP`), built once. Each step the
controller (:class:`MpcController`)

1. filters the measurements (``z, theta, q, d_p, delta``) with a steady-state
   Kalman filter augmented with two constant disturbances
   (:mod:`controller.estimator`), for offset-free tracking;
2. advances the mission's phase logic; at a phase change it switches the
   model, trim, QP and filter of the phase;
3. computes the steady-state target ``(x_s, u_s)`` that holds the phase's pitch
   and piston set point against the estimated disturbance;
4. updates only the QP's vectors (linear term, bounds), warm-starts OSQP,
   solves, and checks ``info.status``; in LTV mode it also updates the matrix
   values of a relinearisation along the previous plan (CasADi Jacobians of the
   sample map; slower: ~5 ms per step against ~0.1-0.2 ms);
5. projects the QP's first input onto the hard limits (phase sign bounds of the
   elevator, rate limit, piston speed and stroke), or, when the solver failed,
   applies the shifted previous plan or the clipped unconstrained law
   (:meth:`PhaseQP.unconstrained_gain`), and logs the step.

The QP
------
Prediction states (deviations from the phase trim) ``x = (z, theta, v1, v3, q,
d_p, delta)``; ``z`` is the depth along the nominal glide path, used only by the
depth envelope (it does not feed back). Inputs ``u = (delta_cmd,
piston_speed_cmd)``. Over ``N`` steps the cost is::

    sum_{k=0}^{N-1} (x_k - x_s)' Q (x_k - x_s) + (u_k - u_s)' R (u_k - u_s) + (u_k - u_{k-1})' S (u_k - u_{k-1})
      + xi_N' P xi_N + sum_j rho_j s_j + w_s s_j^2,       xi_N = (x_N - x_s, u_{N-1} - u_s)

with ``P`` the discrete Riccati solution of the model augmented with the
previous input (``scipy.linalg.solve_discrete_are``), and the slacks ``s_j >= 0``
of the soft pitch and depth envelope rows (one per soft stage and quantity, an
exact penalty ``rho``). The states are eliminated (condensed form). Hard
constraints: elevator command in the phase's sign bounds and rate limit, piston
speed limit, piston stroke at every block end.

Decision-vector order (OSQP ``x``); the inputs are deviations from the trim in units of
their half range (elevator: half its phase's bound span, piston: its speed limit), so
both are O(1) (the replay benchmark: 100 % of first inputs within 1e-3 instead of 98 %)::

    [ u_b0 (delta_cmd, piston_speed_cmd), u_b1, ..., u_b(nb-1),     # one input pair per move block
      s_theta_0, ..., s_theta_(ns-1),                                 # pitch-envelope slacks, soft stages
      s_z_0, ..., s_z_(ns-1) ]                                        # depth-envelope slacks

Constraint-row order (OSQP ``A``)::

    [ input box (nb*nu) | elevator moves (nb) | piston stroke at block ends (nb)
      | pitch upper, pitch lower (2 ns) | depth upper, depth lower (2 ns) | slacks >= 0 (2 ns) ]

Co-simulation interface
-----------------------
Any master (e.g. ``fmu.cosim``) drives the controller with::

    ctrl = MpcController(model, settings)
    ctrl.reset()                        # optional; also restarts the mission logic
    u = ctrl.step(t, y)                 # y: measurements, see MpcController.step
    ctrl.done                           # True once the mission's last climb has turned
    ctrl.log()                          # dict of per-step arrays (see LOG_COLUMNS)

``u`` is ``(delta_cmd [rad], piston_speed_cmd [m/s])``, to be held over one
sample time ``ctrl.sample_time``; ``y`` is an array ``(z [m], theta [rad], q [rad/s],
d_p [m], delta [rad])`` (:data:`MEASUREMENTS`), the plant's full output vector, or a
mapping by name. The first call initialises the estimate from the measurement. The
baselines of :mod:`controller.baselines` offer the same interface.

Phase change and the elevator rate: the command-rate limit counts from the previous
command projected onto the new phase's sign bound, so at a phase change the command
steps to zero at once (never to the wrong sign); the servo's own rate limit then
carries the actual elevator through zero.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Optional, Sequence, Union

import casadi as ca
import numpy as np
import osqp
import scipy.linalg
import scipy.signal
import scipy.sparse as sp

from plant.errors import ParameterError, SolverError
from plant.linearize import linearize_trim
from plant.model import GliderModel
from plant.simulate import step_function
from plant.trim import TrimPoint

from controller.estimator import DisturbanceKalmanFilter, FilterModel, filter_model
from controller.mission import Phase, PhaseSpec, SawtoothMission
from controller.settings import MpcSettings, Settings, load_settings

MPC_STATES = ("z", "theta", "v1", "v3", "q", "d_p", "delta")
"""Prediction states of the QP (the model's states without the horizontal position)."""
COST_STATES = MPC_STATES[1:]
"""States the cost weighs (and the Riccati terminal cost covers)."""
MEASUREMENTS = ("z", "theta", "q", "d_p", "delta")
"""What the controller measures, in the order of an array passed to :meth:`MpcController.step`."""
TRACKED = ("theta", "d_p")
"""Outputs held at the phase's set points in steady state (pitch reference, piston set point)."""

STATUS_SOLVED = int(osqp.SolverStatus.OSQP_SOLVED)
_OSQP_INF = float(osqp.constant("OSQP_INFTY"))

FALLBACK_NONE, FALLBACK_PLAN, FALLBACK_LQR = 0, 1, 2
"""Values of the ``fallback`` log column: QP solution, shifted previous plan, clipped LQR law."""

LOG_COLUMNS = (
    ("t", "s"), ("phase", "-"), ("theta_ref", "rad"), ("d_p_ref", "m"),
    ("delta_cmd", "rad"), ("piston_speed_cmd", "m/s"), ("qp_delta_cmd", "rad"), ("qp_piston_speed_cmd", "m/s"),
    ("elevator_low", "rad"), ("elevator_high", "rad"),
    ("slack_pitch", "rad"), ("slack_depth", "m"), ("status", "-"), ("iterations", "-"), ("solve_time", "s"),
    ("fallback", "-"),
    *((f"{n}_meas", u) for n, u in (("z", "m"), ("theta", "rad"), ("q", "rad/s"), ("d_p", "m"), ("delta", "rad"))),
    *((f"{n}_hat", u) for n, u in (("z", "m"), ("theta", "rad"), ("v1", "m/s"), ("v3", "m/s"), ("q", "rad/s"),
                                   ("d_p", "m"), ("delta", "rad"))),
    ("d_pitch_hat", "rad/s^2"), ("d_buoyancy_hat", "m"),
)
"""``(name, unit)`` of the controller log, one row per step."""


# --------------------------------------------------------------------------- models
@dataclass(frozen=True)
class DiscreteModel:
    """ZOH-discretised affine model of one phase in deviations from its trim.

    ``dx[k+1] = A dx[k] + B du[k] + c + Bd d`` over the states :data:`MPC_STATES`.

    Attributes
    ----------
    A, B, c, Bd : numpy.ndarray
        Shapes (7, 7), (7, 2), (7,), (7, 2). ``c`` is the depth travelled along the nominal
        path in one sample; ``Bd`` maps the disturbances of :mod:`controller.estimator`.
    x_trim, u_trim : numpy.ndarray
        Trim state over :data:`MPC_STATES` (7,) and trim input (2,).
    dt : float
        Sample time (s).
    """

    A: np.ndarray
    B: np.ndarray
    c: np.ndarray
    Bd: np.ndarray
    x_trim: np.ndarray
    u_trim: np.ndarray
    dt: float


def _state_indices(model: GliderModel) -> list[int]:
    return [model.state_index(n) for n in MPC_STATES]


def _disturbance_columns(A: np.ndarray) -> np.ndarray:
    """Continuous-time disturbance input matrix over :data:`MPC_STATES`, shape (7, 2)."""
    iq, idp = MPC_STATES.index("q"), MPC_STATES.index("d_p")
    Bd = np.zeros((len(MPC_STATES), 2))
    Bd[iq, 0] = 1.0
    # A buoyancy/trim error acts like an unseen piston offset; the piston position itself is measured.
    Bd[:, 1] = A[:, idp]
    Bd[idp, 1] = 0.0
    return Bd


def discrete_model(model: GliderModel, trim: TrimPoint, dt: float) -> DiscreteModel:
    """The phase model: exact Jacobians at ``trim``, ZOH at ``dt`` seconds, path drift kept."""
    lin = linearize_trim(model, trim)
    idx = _state_indices(model)
    A = lin.A[np.ix_(idx, idx)]
    B = lin.B[idx, :]
    # Only the depth moves at a steady glide: it advances along the nominal path.
    drift = np.zeros(len(idx))
    drift[MPC_STATES.index("z")] = model.rhs(trim.x, trim.u)[model.state_index("z")]
    Bd = _disturbance_columns(A)
    Ad, Bmix, _, _, _ = scipy.signal.cont2discrete(
        (A, np.column_stack([B, drift, Bd]), np.eye(len(idx)), np.zeros((len(idx), 5))), dt, method="zoh")
    return DiscreteModel(A=Ad, B=Bmix[:, :2], c=Bmix[:, 2], Bd=Bmix[:, 3:], x_trim=trim.x[idx].copy(),
                         u_trim=trim.u.copy(), dt=float(dt))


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
    return [b - a for a, b in zip([0] + ends[:-1], ends)]


# --------------------------------------------------------------------------- QP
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
        Predicted absolute states over :data:`MPC_STATES`, stages 1..N, shape (N, 7).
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
    states: np.ndarray
    slack_pitch: float
    slack_depth: float
    status: int
    iterations: int
    solve_time: float

    @property
    def solved(self) -> bool:
        return self.status == STATUS_SOLVED


class PhaseQP:
    """The condensed QP of one phase, built once and updated each step.

    Parameters
    ----------
    dm : DiscreteModel
        The phase model.
    settings : MpcSettings
    elevator_bounds : tuple of float
        The phase's elevator command bounds (rad).
    stroke : tuple of float
        Piston stroke limits (m).
    piston_speed : float
        Piston speed limit (m/s).
    elevator_rate : float
        Elevator rate limit (rad/s).
    depth_envelope : tuple of float
        ``(top, bottom)`` depths (m).
    setpoints : tuple of float
        Absolute ``(theta, d_p)`` the phase holds.
    """

    def __init__(self, dm: DiscreteModel, settings: MpcSettings, *, elevator_bounds: tuple[float, float],
                 stroke: tuple[float, float], piston_speed: float, elevator_rate: float,
                 depth_envelope: tuple[float, float], setpoints: tuple[float, float]) -> None:
        self.dm = dm
        self.settings = settings
        self.N = settings.horizon
        self.nx, self.nu, self.nd = dm.A.shape[0], dm.B.shape[1], dm.Bd.shape[1]
        self.lengths = block_lengths(self.N, settings.blocks)
        self.nb = len(self.lengths)
        self.block_ends = np.cumsum(self.lengths)  # stage index (1..N) at each block's end
        stride = settings.soft_stride
        self.soft_stages = np.arange(stride, self.N + 1, stride)
        self.ns = len(self.soft_stages)
        self.elevator_bounds = elevator_bounds
        self.stroke = stroke
        self.piston_speed = float(piston_speed)
        self.rate_step = float(elevator_rate) * dm.dt
        self.depth_envelope = depth_envelope
        self.input_scale = np.array([0.5 * (elevator_bounds[1] - elevator_bounds[0]), self.piston_speed])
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
        self.last: Optional[QpSolution] = None

    # ------------------------------------------------------------ cost pieces
    def _setup_weights(self) -> None:
        w = self.settings.weights
        nx, nu = self.nx, self.nu
        self.Q = np.diag([0.0, w.theta, w.v1, w.v3, w.q, w.d_p, w.delta])  # over MPC_STATES (z unweighted)
        self.R = np.diag([w.delta_cmd, w.piston_speed_cmd])
        self.S = np.diag([w.delta_cmd_move, w.piston_speed_cmd_move])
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
        nc = len(COST_STATES)
        self.P_aug = P
        # P over (x (7, z padded with zeros), u_prev)
        self.Pxx = np.zeros((nx, nx))
        self.Pxx[1:, 1:] = P[:nc, :nc]
        self.Pxu = np.zeros((nx, nu))
        self.Pxu[1:, :] = P[:nc, nc:]
        self.Puu = P[nc:, nc:]

    def augmented_lqr_problem(self) -> tuple[np.ndarray, ...]:
        """``(A, B, Q, R, N)`` of the infinite-horizon problem the QP's terminal cost solves.

        State ``xi = (x - x_s over COST_STATES, u_prev - u_s)`` (8), input ``u - u_s`` (2), stage cost
        ``xi' Q xi + v' R v + 2 xi' N v``, equal to the MPC stage cost with the move penalty.
        """
        dm = self.dm
        c = [MPC_STATES.index(n) for n in COST_STATES]
        A, B = dm.A[np.ix_(c, c)], dm.B[c, :]
        nc, nu = len(c), self.nu
        Aa = np.block([[A, np.zeros((nc, nu))], [np.zeros((nu, nc + nu))]])
        Ba = np.vstack([B, np.eye(nu)])
        Qa = scipy.linalg.block_diag(self.Q[np.ix_(c, c)], self.S)
        Ra = self.R + self.S
        Na = np.vstack([np.zeros((nc, nu)), -self.S])
        return Aa, Ba, Qa, Ra, Na

    def _setup_target(self, setpoints: tuple[float, float]) -> None:
        dm = self.dm
        c = [MPC_STATES.index(n) for n in COST_STATES]
        nc, nu = len(c), self.nu
        Cr = np.zeros((len(TRACKED), nc))
        for i, name in enumerate(TRACKED):
            Cr[i, COST_STATES.index(name)] = 1.0
        K = np.block([[dm.A[np.ix_(c, c)] - np.eye(nc), dm.B[c, :]], [Cr, np.zeros((len(TRACKED), nu))]])
        if np.linalg.matrix_rank(K) < K.shape[0]:
            raise SolverError("no steady-state target: the phase model cannot hold pitch and piston "
                              "independently (singular target equations)")
        self._target_inv = np.linalg.inv(K)
        self._target_ref = np.array(setpoints) - dm.x_trim[[MPC_STATES.index(n) for n in TRACKED]]
        self._cost_idx = c

    def target(self, d_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Steady-state target deviations ``(x_s over COST_STATES (6), u_s (2))`` against ``d_hat``."""
        rhs = np.concatenate([-(self.dm.Bd[self._cost_idx] @ d_hat), self._target_ref])
        sol = self._target_inv @ rhs
        nc = len(self._cost_idx)
        return sol[:nc], sol[nc:]

    # ------------------------------------------------------------ assembly
    def _prediction(self, A_seq: np.ndarray, B_seq: np.ndarray) -> tuple[np.ndarray, ...]:
        """Stacked prediction ``X = Sx x0 + Su U + Se E`` over stages 1..N."""
        N, nx, nu = self.N, self.nx, self.nu
        Sx = np.zeros((N, nx, nx))
        Su = np.zeros((N, nx, N * nu))
        Se = np.zeros((N, nx, N * nx))
        prev_x, prev_u, prev_e = np.eye(nx), np.zeros((nx, N * nu)), np.zeros((nx, N * nx))
        for k in range(N):
            Sx[k] = A_seq[k] @ prev_x
            Su[k] = A_seq[k] @ prev_u
            Su[k][:, k * nu:(k + 1) * nu] += B_seq[k]
            Se[k] = A_seq[k] @ prev_e
            Se[k][:, k * nx:(k + 1) * nx] += np.eye(nx)
            prev_x, prev_u, prev_e = Sx[k], Su[k], Se[k]
        return Sx.reshape(N * nx, nx), Su.reshape(N * nx, N * nu), Se.reshape(N * nx, N * nx)

    @property
    def n_params(self) -> int:
        """Length of the full parameter vector ``p = (dx0 (7), E (N*7), xs (6), us (2), u_prev (2))``."""
        return self.nx + self.N * self.nx + len(COST_STATES) + 2 * self.nu

    def _assemble(self, A_seq: np.ndarray, B_seq: np.ndarray) -> tuple[np.ndarray, ...]:
        """Hessian (blocked inputs), linear-term map, constraint rows and bound map for one model
        sequence. The linear term is ``Fq @ p`` and the bounds are ``l0 + Lmap @ p``, ``u0 + Lmap @ p``."""
        N, nx, nu, nb = self.N, self.nx, self.nu, self.nb
        Sx, Su, Se = self._prediction(A_seq, B_seq)
        nc = len(COST_STATES)
        npar = self.n_params
        o_x, o_e = 0, nx
        o_xs, o_us, o_up = nx + N * nx, nx + N * nx + nc, nx + N * nx + nc + nu
        # Signals Z = [X (N nx); U (N nu)] = Gz U + Gp p (the reference subtracted), weight Wz.
        Gz = np.vstack([Su, np.eye(N * nu)])
        Gp = np.zeros((N * nx + N * nu, npar))
        Gp[:N * nx, o_x:o_x + nx] = Sx
        Gp[:N * nx, o_e:o_e + N * nx] = Se
        pad = np.zeros((nx, nc))
        pad[1:, :] = np.eye(nc)
        Gp[:N * nx, o_xs:o_xs + nc] = -np.tile(pad, (N, 1))
        Gp[N * nx:, o_us:o_us + nu] = -np.tile(np.eye(nu), (N, 1))
        iN, iu = (N - 1) * nx, N * nx + (N - 1) * nu  # offsets of x_N and u_{N-1}
        Wz = scipy.linalg.block_diag(np.kron(np.eye(N), self.Q), np.kron(np.eye(N), self.R))
        Wz[iN:iN + nx, iN:iN + nx] = self.Pxx
        Wz[iu:iu + nu, iu:iu + nu] += self.Puu
        Wz[iN:iN + nx, iu:iu + nu] += self.Pxu
        Wz[iu:iu + nu, iN:iN + nx] += self.Pxu.T
        # Moves dU = D U - E0 u_prev, weight S.
        D = np.eye(N * nu) - np.eye(N * nu, k=-nu)
        Sbar = np.kron(np.eye(N), self.S)
        E0p = np.zeros((N * nu, npar))
        E0p[:nu, o_up:o_up + nu] = np.eye(nu)
        H = 2.0 * (Gz.T @ Wz @ Gz + D.T @ Sbar @ D)
        Fq = 2.0 * (Gz.T @ Wz @ Gp - D.T @ Sbar @ E0p)
        # Decision inputs in units of their half range (elevator 25 deg, piston 2 mm/s): both O(1).
        Mb = self.Mb * np.tile(self.input_scale, nb)[None, :]
        Hb = Mb.T @ H @ Mb
        Hb = 0.5 * (Hb + Hb.T)
        Fqb = Mb.T @ Fq

        # Constraint rows over the decision vector [Ub (nb nu); s_theta (ns); s_z (ns)].
        nv = nb * nu + 2 * self.ns
        ns = self.ns
        rows, lmap = [], []
        # input box
        rows.append(np.hstack([np.diag(np.tile(self.input_scale, nb)), np.zeros((nb * nu, 2 * ns))]))
        lmap.append(np.zeros((nb * nu, npar)))
        # elevator moves between blocks (first one relative to the previous command)
        mv = np.zeros((nb, nv))
        for b in range(nb):
            mv[b, b * nu] = self.input_scale[0]
            if b > 0:
                mv[b, (b - 1) * nu] = -self.input_scale[0]
        rows.append(mv)
        lm = np.zeros((nb, npar))
        lm[0, o_up] = 1.0
        lmap.append(lm)

        def predicted(name: str, stages: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            # rows of one predicted state at some stages: value = Su U + (Sx dx0 + Se E), so the
            # bounds move by minus the free response (the x_s columns of Gp are not part of it)
            sel = (stages - 1) * nx + MPC_STATES.index(name)
            free = -Gp[sel]
            free[:, o_xs:] = 0.0
            return Su[sel] @ Mb, free

        # piston stroke at block ends
        r, lm = predicted("d_p", self.block_ends)
        rows.append(np.hstack([r, np.zeros((nb, 2 * ns))]))
        lmap.append(lm)
        eye_s, zer_s = np.eye(ns), np.zeros((ns, ns))
        for j, name in enumerate(("theta", "z")):
            r, lm = predicted(name, self.soft_stages)
            slack = [zer_s, zer_s]
            slack[j] = eye_s
            rows.append(np.hstack([r, -slack[0], -slack[1]]))  # upper: x - s <= hi
            rows.append(np.hstack([r, slack[0], slack[1]]))    # lower: x + s >= lo
            lmap += [lm, lm]
        rows.append(np.hstack([np.zeros((2 * ns, nb * nu)), np.eye(2 * ns)]))
        lmap.append(np.zeros((2 * ns, npar)))
        return Hb, Fqb, np.vstack(rows), np.vstack(lmap)

    def _const_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Parameter-independent parts ``l0, u0`` of the bounds (deviations from the trim)."""
        dm, nb, ns = self.dm, self.nb, self.ns
        ut = dm.u_trim
        lo_u = np.array([self.elevator_bounds[0], -self.piston_speed]) - ut
        hi_u = np.array([self.elevator_bounds[1], self.piston_speed]) - ut
        r = self.rate_step
        idp, ith, iz = (MPC_STATES.index(n) for n in ("d_p", "theta", "z"))
        env = self.settings.envelope
        inf = np.inf
        l0 = [np.tile(lo_u, nb), np.full(nb, -r), np.full(nb, self.stroke[0] - dm.x_trim[idp]),
              np.full(ns, -inf), np.full(ns, env.pitch_min - dm.x_trim[ith]),
              np.full(ns, -inf), np.full(ns, self.depth_envelope[0] - dm.x_trim[iz]), np.zeros(2 * ns)]
        u0 = [np.tile(hi_u, nb), np.full(nb, r), np.full(nb, self.stroke[1] - dm.x_trim[idp]),
              np.full(ns, env.pitch_max - dm.x_trim[ith]), np.full(ns, inf),
              np.full(ns, self.depth_envelope[1] - dm.x_trim[iz]), np.full(ns, inf), np.full(2 * ns, inf)]
        return np.concatenate(l0), np.concatenate(u0)

    def _small_param_map(self) -> np.ndarray:
        """``T`` with ``p = T @ ps`` for the LTI parameter ``ps = (dx0 (7), d (2), xs (6), us (2),
        u_prev (2), 1)``: the affine term is ``c + Bd d`` at every stage."""
        N, nx, nu = self.N, self.nx, self.nu
        nc = len(COST_STATES)
        nd = self.nd
        nps = nx + nd + nc + 2 * nu + 1
        T = np.zeros((self.n_params, nps))
        T[:nx, :nx] = np.eye(nx)
        T[nx:nx + N * nx, nx:nx + nd] = np.tile(self.dm.Bd, (N, 1))
        T[nx:nx + N * nx, -1] = np.tile(self.dm.c, N)
        T[nx + N * nx:, nx + nd:nx + nd + nc + 2 * nu] = np.eye(nc + 2 * nu)
        return T

    def _lti_maps(self, Fq: np.ndarray, Lmap: np.ndarray) -> None:
        T = self._small_param_map()
        self._Fq_s = Fq @ T
        self._L_s = Lmap @ T
        self._l0, self._u0 = self._const_bounds()
        env = self.settings.envelope
        self._q_slack = np.concatenate([np.full(self.ns, env.pitch_penalty), np.full(self.ns, env.depth_penalty)])

    def _setup_osqp(self, H: np.ndarray, Arows: np.ndarray) -> None:
        nbu = self.nb * self.nu
        nv = nbu + 2 * self.ns
        Pfull = np.zeros((nv, nv))
        Pfull[:nbu, :nbu] = H
        Pfull[nbu:, nbu:] = np.eye(2 * self.ns) * self.settings.envelope.slack_weight
        # Structural patterns (kept for LTV updates of the values): dense upper triangle of the
        # input block, slack diagonal; every input column of the prediction rows.
        p_mask = np.zeros((nv, nv), dtype=bool)
        p_mask[:nbu, :nbu] = np.triu(np.ones((nbu, nbu), dtype=bool))
        p_mask[np.arange(nbu, nv), np.arange(nbu, nv)] = True
        a_mask = Arows != 0
        n_fixed = nbu + self.nb
        a_mask[n_fixed:n_fixed + self.nb + 4 * self.ns, :nbu] = True
        self._P_pattern = _pattern(p_mask)
        self._A_pattern = _pattern(a_mask)
        P = _csc(Pfull, self._P_pattern)
        A = _csc(Arows, self._A_pattern)
        o = self.settings.osqp
        self.solver = osqp.OSQP()
        ps0 = np.zeros(self._Fq_s.shape[1])
        ps0[-1] = 1.0
        self.solver.setup(P, np.concatenate([self._Fq_s @ ps0, self._q_slack]), A,
                          self._l0 + self._L_s @ ps0, self._u0 + self._L_s @ ps0,
                          eps_abs=o.eps_abs, eps_rel=o.eps_rel, rho=o.rho, max_iter=o.max_iter,
                          time_limit=o.time_limit, polishing=o.polishing, scaling=o.scaling,
                          check_termination=o.check_termination,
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

    def solve(self, ps: np.ndarray, ltv: Optional[tuple[np.ndarray, np.ndarray, np.ndarray]] = None) -> QpSolution:
        """Update the vectors (and in LTV mode the matrices), warm-start and solve.

        Parameters
        ----------
        ps : numpy.ndarray
            LTI parameter vector from :meth:`parameters`.
        ltv : tuple of numpy.ndarray, optional
            ``(A_seq (N, 7, 7), B_seq (N, 7, 2), e_seq (N, 7))``: a model per stage in deviations from
            the trim (``e_seq`` excludes the disturbance, which ``ps`` carries).
        """
        start = time.perf_counter()
        if ltv is None:
            q = np.concatenate([self._Fq_s @ ps, self._q_slack])
            bias = self._L_s @ ps
            Sx_pred = None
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
            Sx_pred = (A_seq, B_seq, p)
        status, iterations, v = self._solve_vectors(q, np.maximum(self._l0 + bias, -_OSQP_INF),
                                                     np.minimum(self._u0 + bias, _OSQP_INF))
        elapsed = time.perf_counter() - start
        nbu = self.nb * self.nu
        if v.size != nbu + 2 * self.ns or not np.all(np.isfinite(v)):
            v = np.zeros(nbu + 2 * self.ns)
            status = status if status != STATUS_SOLVED else -1
        plan = self.plan_from_decision(v)
        dU = (plan - self.dm.u_trim).ravel()
        states = self._predict_states(ps, dU, Sx_pred)
        sol = QpSolution(u0=plan[0].copy(), plan=plan, states=states,
                         slack_pitch=float(np.max(v[nbu:nbu + self.ns], initial=0.0)),
                         slack_depth=float(np.max(v[nbu + self.ns:], initial=0.0)),
                         status=status, iterations=iterations, solve_time=elapsed)
        self.last = sol
        return sol

    def plan_from_decision(self, v: np.ndarray) -> np.ndarray:
        """Absolute inputs over the horizon, shape (N, nu), from a decision vector (any solver's)."""
        nbu = self.nb * self.nu
        dU = self.Mb @ (np.asarray(v)[:nbu] * self._scale_tiled)
        return dU.reshape(self.N, self.nu) + self.dm.u_trim

    def _full_params(self, ps: np.ndarray, e_seq: np.ndarray) -> np.ndarray:
        nx, nd = self.nx, self.nd
        d = ps[nx:nx + nd]
        E = (e_seq + (self.dm.Bd @ d)[None, :]).ravel()
        return np.concatenate([ps[:nx], E, ps[nx + nd:-1]])

    def _predict_states(self, ps: np.ndarray, dU: np.ndarray, ltv: Optional[tuple]) -> np.ndarray:
        """Predicted absolute states over :data:`MPC_STATES`, stages 1..N, shape (N, 7)."""
        nx, nu = self.nx, self.nu
        x = ps[:nx].copy()
        d = ps[nx:nx + self.nd]
        out = np.empty((self.N, nx))
        if ltv is None:
            Sx, Su, Sw = self._lti_pred
            return (Sx @ x + Su @ dU + Sw @ (self.dm.c + self.dm.Bd @ d)).reshape(self.N, nx) + self.dm.x_trim
        else:
            A_seq, B_seq, p = ltv
            E = p[nx:nx + self.N * nx].reshape(self.N, nx)
            for k in range(self.N):
                x = A_seq[k] @ x + B_seq[k] @ dU[k * nu:(k + 1) * nu] + E[k]
                out[k] = x
        return out + self.dm.x_trim

    def unconstrained_gain(self) -> np.ndarray:
        """The linear law the MPC equals while no constraint is active (LTI phase model).

        Returns
        -------
        numpy.ndarray, shape (nu, 8)
            ``K`` with ``u - u_trim - u_s = -K xi``, ``xi = (x - x_trim - x_s over COST_STATES,
            u_prev - u_trim - u_s)``. Without move blocking and with the Riccati terminal cost it is
            the infinite-horizon LQR gain of :meth:`augmented_lqr_problem` for any horizon.
        """
        # unconstrained (scaled) U* = -sol @ p
        sol = np.linalg.solve(self._H_lti, self._Fq_lti) * np.tile(self.input_scale, self.nb)[:, None]
        nx, N, nc, nu = self.nx, self.N, len(COST_STATES), self.nu
        cols = list(range(1, nx)) + list(range(nx + N * nx + nc + nu, nx + N * nx + nc + 2 * nu))
        return sol[:nu, cols]


def _step_jacobians(model: GliderModel, step: ca.Function) -> ca.Function:
    """``(x, u) -> (x_next, dx_next/dx, dx_next/du)`` of a one-sample map at the model's ``p0``."""
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    xn = step(x, u, model.p0)
    return ca.Function("step_jacobians", [x, u], [xn, ca.jacobian(xn, x), ca.jacobian(xn, u)])


def _pattern(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of a mask in CSC (column-major) order."""
    cols, rows = np.nonzero(mask.T)
    return rows, cols


def _csc(M: np.ndarray, pattern: tuple[np.ndarray, np.ndarray]) -> sp.csc_matrix:
    """A CSC matrix holding exactly the entries of ``pattern`` (explicit zeros kept)."""
    rows, cols = pattern
    n_rows, n_cols = M.shape
    indptr = np.zeros(n_cols + 1, dtype=np.int64)
    np.add.at(indptr, cols + 1, 1)
    indptr = np.cumsum(indptr)
    return sp.csc_matrix((M[rows, cols], rows, indptr), shape=M.shape)


# --------------------------------------------------------------------------- controller
@dataclass
class _PhaseData:
    spec: PhaseSpec
    dm: DiscreteModel
    qp: PhaseQP
    kf: FilterModel
    K: np.ndarray


class MpcController:
    """Output-feedback MPC of the HTAUV pitch over a sawtooth mission.

    Parameters
    ----------
    model : GliderModel
        The controller's model (the plant may differ).
    settings : Settings, optional
        Defaults to :func:`controller.settings.load_settings`.
    mission : SawtoothMission, optional
        Built from ``settings.mission`` if not given.

    Raises
    ------
    ParameterError, TrimError
        For invalid settings or a glide angle without a steady glide.
    """

    name = "MPC"

    def __init__(self, model: GliderModel, settings: Optional[Settings] = None,
                 mission: Optional[SawtoothMission] = None) -> None:
        self.model = model
        self.settings = settings if settings is not None else load_settings()
        self.mission = mission if mission is not None else SawtoothMission(model, self.settings.mission)
        s = self.settings.mpc
        self.sample_time = s.sample_time
        self.ltv = s.mode == "ltv"
        lo, hi = model.input_bounds
        self.piston_speed = float(hi[1])
        self.elevator_rate = float(model.params.elevator.max_rate)
        self.stroke = model.actuator_state_bounds["d_p"]
        e = self.settings.estimator
        self._meas_idx = [MPC_STATES.index(n) for n in MEASUREMENTS]
        C = np.zeros((len(MEASUREMENTS), len(MPC_STATES)))
        C[np.arange(len(MEASUREMENTS)), self._meas_idx] = 1.0
        process = np.array([1e-4, 1e-4, e.std_velocity, e.std_velocity, e.std_pitch_rate, 1e-6, 1e-4,
                            e.std_pitch_moment, e.std_buoyancy])
        meas = np.array([e.std_z, e.std_theta, e.std_q, e.std_d_p, e.std_delta])
        self._phases: dict[Phase, _PhaseData] = {}
        for phase, spec in self.mission.phases.items():
            dm = discrete_model(model, spec.trim, s.sample_time)
            qp = PhaseQP(dm, s, elevator_bounds=spec.elevator_bounds, stroke=self.stroke,
                         piston_speed=self.piston_speed, elevator_rate=self.elevator_rate,
                         depth_envelope=self.mission.depth_envelope,
                         setpoints=(spec.pitch_reference, spec.piston_setpoint))
            kf = filter_model(dm.A, dm.B, dm.c, dm.Bd, C, dm.x_trim, dm.u_trim, process, meas)
            self._phases[phase] = _PhaseData(spec, dm, qp, kf, qp.unconstrained_gain())
        self._step = step_function(model, s.sample_time, method="rk4", substeps=5)
        self._ltv_step = _step_jacobians(model, self._step).map(s.horizon) if self.ltv else None
        self._idx = _state_indices(model)
        self.reset()

    # ------------------------------------------------------------------ API
    @property
    def phase(self) -> Phase:
        return self.mission.phase

    @property
    def done(self) -> bool:
        """True once the mission's last climb has turned at the shallow depth."""
        return self.mission.done

    @property
    def failures(self) -> int:
        """Number of steps on which the QP was not solved (fallback applied)."""
        return self._failures

    def phase_qp(self, phase: Phase) -> PhaseQP:
        """The QP of a phase (for analysis and benchmarks)."""
        return self._phases[phase].qp

    def unconstrained_gain(self, phase: Optional[Phase] = None) -> np.ndarray:
        """The LQR-equivalent law of a phase's QP (see :meth:`PhaseQP.unconstrained_gain`)."""
        return self._phases[self.phase if phase is None else phase].qp.unconstrained_gain()

    def reset(self) -> None:
        """Restart the mission logic, the estimator, the plan and the log."""
        self.mission.reset()
        self._filter: Optional[DisturbanceKalmanFilter] = None
        self._u_prev = self._phases[self.phase].spec.trim.u.copy()
        self._plan: Optional[np.ndarray] = None
        self._plan_states: Optional[np.ndarray] = None
        self._plan_age = 0
        self._failures = 0
        self._rows: list[list[float]] = []
        self._params: list[tuple[Phase, np.ndarray]] = []

    def qp_parameters(self) -> list[tuple[Phase, np.ndarray]]:
        """The ``(phase, ps)`` of every step so far (LTI parameter vectors of :meth:`PhaseQP.parameters`),
        for replaying the same QPs to other solvers."""
        return list(self._params)

    def measurement(self, y: Union[np.ndarray, Sequence[float], Mapping[str, float]]) -> np.ndarray:
        """The measurement vector over :data:`MEASUREMENTS` from any accepted form of ``y``."""
        if isinstance(y, Mapping):
            missing = [n for n in MEASUREMENTS if n not in y]
            if missing:
                raise ParameterError(f"the measurement mapping lacks '{missing[0]}'; expected keys "
                                     f"{', '.join(MEASUREMENTS)}")
            v = np.array([float(y[n]) for n in MEASUREMENTS])
        else:
            arr = np.asarray(y, dtype=float).ravel()
            if arr.size == len(MEASUREMENTS):
                v = arr
            elif arr.size == self.model.ny:
                v = arr[[self.model.output_index(n) for n in MEASUREMENTS]]
            else:
                raise ParameterError(f"the measurement must have {len(MEASUREMENTS)} entries "
                                     f"({', '.join(MEASUREMENTS)}) or {self.model.ny} (the plant outputs). "
                                     f"Got {arr.size} instead.")
        if not np.all(np.isfinite(v)):
            raise ParameterError(f"the measurement must be finite. Got {v.tolist()} instead.")
        return v

    def step(self, t: float, y: Union[np.ndarray, Sequence[float], Mapping[str, float]]) -> np.ndarray:
        """One control step.

        Parameters
        ----------
        t : float
            Time (s), logged.
        y : array_like or mapping
            Measurements: shape (5,) in :data:`MEASUREMENTS` order (z [m], theta [rad], q [rad/s],
            d_p [m], delta [rad]), shape (ny,) as the plant's output vector, or a mapping by name.

        Returns
        -------
        numpy.ndarray, shape (2,)
            ``(delta_cmd [rad], piston_speed_cmd [m/s])``, to hold for one sample time.
        """
        ym = self.measurement(y)
        data = self._phases[self.phase]
        if self._filter is None:
            x0 = data.dm.x_trim.copy()
            x0[self._meas_idx] = ym
            nonlinear = self.settings.estimator.prediction == "nonlinear"
            self._filter = DisturbanceKalmanFilter(data.kf, x0, self._predict_nonlinear if nonlinear else None)
        x_hat, d_hat = self._filter.correct(ym)
        if self.mission.update(float(x_hat[0]), self._depth_rate(x_hat)):
            data = self._phases[self.phase]
            self._filter.set_model(data.kf)
            self._plan = None
            self._plan_states = None
        qp, dm, spec = data.qp, data.dm, data.spec
        idp = MPC_STATES.index("d_p")
        x_use = x_hat.copy()
        x_use[idp] = min(max(x_use[idp], self.stroke[0]), self.stroke[1])
        u_prev = self._project_prev(self._u_prev, spec)
        xs, us = qp.target(d_hat)
        ps = qp.parameters(x_use - dm.x_trim, d_hat, xs, us, u_prev - dm.u_trim)
        self._params.append((self.phase, ps))
        sol = qp.solve(ps, self._ltv_models(data, x_use) if self.ltv else None)
        if sol.solved:
            u_raw, fallback = sol.u0, FALLBACK_NONE
            self._plan, self._plan_states, self._plan_age = sol.plan, sol.states, 0
        else:
            self._failures += 1
            self._plan_age += 1
            if self._plan is not None and self._plan_age < len(self._plan):
                u_raw, fallback = self._plan[self._plan_age], FALLBACK_PLAN
            else:
                xi = np.concatenate([(x_use - dm.x_trim)[1:] - xs, u_prev - dm.u_trim - us])
                u_raw, fallback = dm.u_trim + us - data.K @ xi, FALLBACK_LQR
        u = self.project(u_raw, u_prev, float(x_use[idp]), spec)
        self._filter.predict(u)
        self._u_prev = u
        self._rows.append([t, int(self.phase), spec.pitch_reference, spec.piston_setpoint, u[0], u[1],
                           sol.u0[0], sol.u0[1], spec.elevator_bounds[0], spec.elevator_bounds[1],
                           sol.slack_pitch, sol.slack_depth, sol.status, sol.iterations, sol.solve_time,
                           fallback, *ym, *x_hat, *d_hat])
        return u

    def log(self) -> dict[str, np.ndarray]:
        """The per-step log as ``{column: array (n_steps,)}``, columns :data:`LOG_COLUMNS`."""
        data = np.array(self._rows, dtype=float).reshape(-1, len(LOG_COLUMNS))
        return {name: data[:, i] for i, (name, _) in enumerate(LOG_COLUMNS)}

    # ------------------------------------------------------------ helpers
    def _predict_nonlinear(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        full = np.zeros(self.model.nx)
        full[self._idx] = x
        return np.asarray(self._step(full, u, self.model.p0)).ravel()[self._idx]

    def _depth_rate(self, x: np.ndarray) -> float:
        th, v1, v3 = x[1], x[2], x[3]
        return float(-v1 * math.sin(th) + v3 * math.cos(th))

    def _project_prev(self, u_prev: np.ndarray, spec: PhaseSpec) -> np.ndarray:
        """The previous command inside the phase's elevator bounds: across a phase change the
        command-rate limit counts from the new sign bound (the servo's own rate limit carries the
        actual elevator through zero)."""
        out = u_prev.copy()
        out[0] = min(max(out[0], spec.elevator_bounds[0]), spec.elevator_bounds[1])
        return out

    def project(self, u: np.ndarray, u_prev: np.ndarray, d_p: float, spec: PhaseSpec) -> np.ndarray:
        """Projection onto the hard limits: the elevator's phase bounds and rate step, the piston
        speed and the stroke reachable in one sample (boxes, so clipping is the exact projection)."""
        lo_e = max(spec.elevator_bounds[0], u_prev[0] - self.elevator_rate * self.sample_time)
        hi_e = min(spec.elevator_bounds[1], u_prev[0] + self.elevator_rate * self.sample_time)
        dt = self.sample_time
        lo_p = max(-self.piston_speed, (self.stroke[0] - d_p) / dt)
        hi_p = min(self.piston_speed, (self.stroke[1] - d_p) / dt)
        return np.array([min(max(float(u[0]), lo_e), hi_e), min(max(float(u[1]), lo_p), hi_p)])

    def _ltv_models(self, data: _PhaseData, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The one-sample map and its exact Jacobians (CasADi, fixed-step RK4 of the model, one
        call for the whole horizon) along the last plan shifted by one step, or at the current
        estimate when there is no fresh plan; in deviations from the phase trim.

        The actuator rows (piston, elevator) keep the phase model's linear dynamics: the QP keeps
        the piston off its end stops and the elevator commands within its rate, where these are
        exact; relinearising the end-stop fade or the servo's rate clip would only add kinks.
        """
        model, N, dm = self.model, self.settings.mpc.horizon, data.dm
        idx = self._idx
        if self._plan is None or self._plan_states is None or self._plan_age != 0:
            xbar = np.repeat(x0[None], N, axis=0)
            ubar = np.repeat(self._u_prev[None], N, axis=0)
        else:
            xbar = np.vstack([x0[None], self._plan_states[:N - 1]])
            ubar = np.vstack([self._plan[1:], self._plan[-1:]])
        full = np.zeros((N, model.nx))
        full[:, idx] = xbar
        x_next, A, B = self._ltv_step(full.T, ubar.T)
        A = np.asarray(A).reshape(model.nx, N, model.nx).transpose(1, 0, 2)[:, idx][:, :, idx]
        B = np.asarray(B).reshape(model.nx, N, model.nu).transpose(1, 0, 2)[:, idx]
        x_next = np.asarray(x_next).T[:, idx]
        Ad, Bd = A.copy(), B.copy()
        dx = xbar - dm.x_trim
        du = ubar - dm.u_trim
        e = x_next - dm.x_trim - np.einsum("kij,kj->ki", Ad, dx) - np.einsum("kij,kj->ki", Bd, du)
        act = [MPC_STATES.index("d_p"), MPC_STATES.index("delta")]
        Ad[:, act, :] = dm.A[act, :]
        Bd[:, act, :] = dm.B[act, :]
        e[:, act] = dm.c[act]
        return Ad, Bd, e
