"""The condensed form of the phase QP: predictions, Hessian, linear-term map and constraint rows.

The states are eliminated: over ``N`` stages the stacked prediction is ``X = Sx dx0 + Su U + Se E``
(:meth:`Condensing._prediction`), and the cost and every constraint row become functions of the
blocked, scaled inputs alone. :class:`Condensing` holds this algebra; :class:`controller.mpc.qp.PhaseQP`
owns the solver. The decision-vector and constraint-row orders are documented in :mod:`controller.mpc.qp`.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from controller.mpc.phase_model import DiscreteModel
from controller.settings import MpcSettings
from plant.errors import ParameterError
from plant.model import RATE, Actuator

SLACK_UNIT = 0.3
"""Unit of the envelope slacks in the decision vector (rad for the pitch, m for the depth): a slack
``s`` is ``SLACK_UNIT * v`` for its decision variable ``v``. The exact penalty (1e3 per rad or m)
makes the slacks' duals large next to the inputs'; in this unit OSQP needs fewer iterations where
an envelope row is active (over a 3600 s mission 9 % fewer in all, the largest count 870 -> 360)."""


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


def csc(M: np.ndarray, entries: tuple[np.ndarray, np.ndarray]) -> sp.csc_matrix:
    """A CSC matrix holding exactly the ``entries`` of ``M`` (explicit zeros kept)."""
    rows, cols = entries
    n_cols = M.shape[1]
    indptr = np.zeros(n_cols + 1, dtype=np.int64)
    np.add.at(indptr, cols + 1, 1)
    indptr = np.cumsum(indptr)
    return sp.csc_matrix((M[rows, cols], rows, indptr), shape=M.shape)


class Condensing:
    """The condensed-QP algebra of a phase (see :class:`controller.mpc.qp.PhaseQP` for the attributes)."""

    dm: DiscreteModel
    settings: MpcSettings
    actuators: tuple[Actuator, ...]
    input_bounds: dict[str, tuple[float, float]]
    rate_steps: dict[str, float]
    depth_envelope: tuple[float, float]
    N: int
    nx: int
    nu: int
    nd: int
    nb: int
    ns: int
    lengths: list[int]
    block_ends: np.ndarray
    soft_stages: np.ndarray
    input_scale: np.ndarray
    Mb: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    S: np.ndarray
    Pxx: np.ndarray
    Pxu: np.ndarray
    Puu: np.ndarray
    cost_idx: list[int]

    @property
    def rate_inputs(self) -> list[int]:
        """Positions of the inputs whose moves are rate limited (a position command with a rate limit)."""
        return [j for j, a in enumerate(self.actuators) if a.input in self.rate_steps]

    @property
    def travel_actuators(self) -> list[Actuator]:
        """Actuators whose input is a rate: their state's travel is a constraint at every block end."""
        return [a for a in self.actuators if a.kind == RATE]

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
        """Length of the full parameter vector ``p = (dx0 (nx), E (N*nx), xs (nc), us (nu), u_prev (nu))``."""
        return self.nx + self.N * self.nx + len(self.cost_idx) + 2 * self.nu

    def _assemble(self, A_seq: np.ndarray, B_seq: np.ndarray) -> tuple[np.ndarray, ...]:
        """Hessian (blocked inputs), linear-term map, constraint rows and bound map for one model
        sequence. The linear term is ``Fq @ p`` and the bounds are ``l0 + Lmap @ p``, ``u0 + Lmap @ p``."""
        N, nx, nu, nb = self.N, self.nx, self.nu, self.nb
        Sx, Su, Se = self._prediction(A_seq, B_seq)
        nc = len(self.cost_idx)
        npar = self.n_params
        o_x, o_e = 0, nx
        o_xs, o_us, o_up = nx + N * nx, nx + N * nx + nc, nx + N * nx + nc + nu
        # Signals Z = [X (N nx); U (N nu)] = Gz U + Gp p (the reference subtracted), weight Wz.
        Gz = np.vstack([Su, np.eye(N * nu)])
        Gp = np.zeros((N * nx + N * nu, npar))
        Gp[:N * nx, o_x:o_x + nx] = Sx
        Gp[:N * nx, o_e:o_e + N * nx] = Se
        pad = np.zeros((nx, nc))
        pad[self.cost_idx, np.arange(nc)] = 1.0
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
        # moves of each rate-limited input between blocks (the first relative to the previous command)
        for j in self.rate_inputs:
            mv = np.zeros((nb, nv))
            for b in range(nb):
                mv[b, b * nu + j] = self.input_scale[j]
                if b > 0:
                    mv[b, (b - 1) * nu + j] = -self.input_scale[j]
            rows.append(mv)
            lm = np.zeros((nb, npar))
            lm[0, o_up + j] = 1.0
            lmap.append(lm)

        def predicted(name: str, stages: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            # rows of one predicted state at some stages: value = Su U + (Sx dx0 + Se E), so the
            # bounds move by minus the free response (the x_s columns of Gp are not part of it)
            sel = (stages - 1) * nx + self.dm.index(name)
            free = -Gp[sel]
            free[:, o_xs:] = 0.0
            return Su[sel] @ Mb, free

        # travel of each rate-driven actuator state at block ends
        for a in self.travel_actuators:
            r, lm = predicted(a.state, self.block_ends)
            rows.append(np.hstack([r, np.zeros((nb, 2 * ns))]))
            lmap.append(lm)
        eye_s, zer_s = np.eye(ns), np.zeros((ns, ns))
        for j, name in enumerate(("theta", "z")):
            r, lm = predicted(name, self.soft_stages)
            slack = [zer_s, zer_s]
            slack[j] = SLACK_UNIT * eye_s
            rows.append(np.hstack([r, -slack[0], -slack[1]]))  # upper: x - s <= hi
            rows.append(np.hstack([r, slack[0], slack[1]]))    # lower: x + s >= lo
            lmap += [lm, lm]
        rows.append(np.hstack([np.zeros((2 * ns, nb * nu)), SLACK_UNIT * np.eye(2 * ns)]))
        lmap.append(np.zeros((2 * ns, npar)))
        return Hb, Fqb, np.vstack(rows), np.vstack(lmap)

    def _const_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Parameter-independent parts ``l0, u0`` of the bounds (deviations from the trim)."""
        dm, nb, ns = self.dm, self.nb, self.ns
        ut = dm.u_trim
        lo_u = np.array([self.input_bounds[a.input][0] for a in self.actuators]) - ut
        hi_u = np.array([self.input_bounds[a.input][1] for a in self.actuators]) - ut
        ith, iz = dm.index("theta"), dm.index("z")
        env = self.settings.envelope
        inf = np.inf
        l0 = [np.tile(lo_u, nb)]
        u0 = [np.tile(hi_u, nb)]
        for j in self.rate_inputs:
            r = self.rate_steps[self.actuators[j].input]
            l0.append(np.full(nb, -r))
            u0.append(np.full(nb, r))
        for a in self.travel_actuators:
            i = dm.index(a.state)
            l0.append(np.full(nb, a.travel[0] - dm.x_trim[i]))
            u0.append(np.full(nb, a.travel[1] - dm.x_trim[i]))
        l0 += [np.full(ns, -inf), np.full(ns, env.pitch_min - dm.x_trim[ith]),
               np.full(ns, -inf), np.full(ns, self.depth_envelope[0] - dm.x_trim[iz]), np.zeros(2 * ns)]
        u0 += [np.full(ns, env.pitch_max - dm.x_trim[ith]), np.full(ns, inf),
               np.full(ns, self.depth_envelope[1] - dm.x_trim[iz]), np.full(ns, inf), np.full(2 * ns, inf)]
        return np.concatenate(l0), np.concatenate(u0)

    def _small_param_map(self) -> np.ndarray:
        """``T`` with ``p = T @ ps`` for the LTI parameter ``ps = (dx0 (nx), d (nd), xs (nc), us (nu),
        u_prev (nu), 1)``: the affine term is ``c + Bd d`` at every stage."""
        N, nx, nu = self.N, self.nx, self.nu
        nc = len(self.cost_idx)
        nd = self.nd
        nps = nx + nd + nc + 2 * nu + 1
        T = np.zeros((self.n_params, nps))
        T[:nx, :nx] = np.eye(nx)
        T[nx:nx + N * nx, nx:nx + nd] = np.tile(self.dm.Bd, (N, 1))
        T[nx:nx + N * nx, -1] = np.tile(self.dm.c, N)
        T[nx + N * nx:, nx + nd:nx + nd + nc + 2 * nu] = np.eye(nc + 2 * nu)
        return T

    def _fixed_rows(self) -> int:
        """Number of constraint rows that do not depend on the model (input box and input moves)."""
        return self.nb * self.nu + self.nb * len(self.rate_inputs)

    def _prediction_rows(self) -> int:
        """Number of constraint rows on predicted states (travel at block ends, envelopes)."""
        return self.nb * len(self.travel_actuators) + 4 * self.ns

    def _full_params(self, ps: np.ndarray, e_seq: np.ndarray) -> np.ndarray:
        nx, nd = self.nx, self.nd
        d = ps[nx:nx + nd]
        E = (e_seq + (self.dm.Bd @ d)[None, :]).ravel()
        return np.concatenate([ps[:nx], E, ps[nx + nd:-1]])

    def _predict_states(self, ps: np.ndarray, dU: np.ndarray, lti_pred: tuple[np.ndarray, ...],
                        ltv: tuple | None) -> np.ndarray:
        """Predicted absolute prediction states, stages 1..N, shape (N, nx)."""
        nx, nu = self.nx, self.nu
        x = ps[:nx].copy()
        d = ps[nx:nx + self.nd]
        if ltv is None:
            Sx, Su, Sw = lti_pred
            return (Sx @ x + Su @ dU + Sw @ (self.dm.c + self.dm.Bd @ d)).reshape(self.N, nx) + self.dm.x_trim
        A_seq, B_seq, p = ltv
        E = p[nx:nx + self.N * nx].reshape(self.N, nx)
        out = np.empty((self.N, nx))
        for k in range(self.N):
            x = A_seq[k] @ x + B_seq[k] @ dU[k * nu:(k + 1) * nu] + E[k]
            out[k] = x
        return out + self.dm.x_trim
