"""The condensing algebra of :class:`controller.mpc.condensed.CondensedQP`: the stacked prediction, the
Hessian and linear-term map over the blocked inputs, and the constraint rows with their bounds.

The decision-vector and constraint-row orders are documented in :mod:`controller.mpc.condensed`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

if TYPE_CHECKING:
    from controller.mpc.condensed import CondensedQP

SLACK_UNIT = 0.3
"""Unit of the envelope slacks in the decision vector (rad for the pitch, m for the depth): a slack
``s`` is ``SLACK_UNIT * v`` for its decision variable ``v``. The exact penalty (1e3 per rad or m)
makes the slacks' duals large next to the inputs'; in this unit OSQP needs fewer iterations where
an envelope row is active (over a 3600 s mission 9 % fewer in all, the largest count 870 -> 360)."""


def prediction(A_seq: np.ndarray, B_seq: np.ndarray) -> tuple[np.ndarray, ...]:
    """Stacked prediction ``X = Sx x0 + Su U + Se E`` over stages 1..N of a model per stage
    (``A_seq (N, nx, nx)``, ``B_seq (N, nx, nu)``)."""
    N, nx, nu = B_seq.shape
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


def assemble(qp: CondensedQP, A_seq: np.ndarray, B_seq: np.ndarray) -> tuple[np.ndarray, ...]:
    """Hessian (blocked inputs), linear-term map, constraint rows and bound map for one model
    sequence. The linear term is ``Fq @ p`` and the bounds are ``l0 + Lmap @ p``, ``u0 + Lmap @ p``."""
    N, nx, nu, nb = qp.N, qp.nx, qp.nu, qp.nb
    Sx, Su, Se = prediction(A_seq, B_seq)
    nc = len(qp.cost_idx)
    npar = qp.n_params
    o_x, o_e = 0, nx
    o_xs, o_us, o_up = nx + N * nx, nx + N * nx + nc, nx + N * nx + nc + nu
    # Signals Z = [X (N nx); U (N nu)] = Gz U + Gp p (the reference subtracted), weight Wz.
    Gz = np.vstack([Su, np.eye(N * nu)])
    Gp = np.zeros((N * nx + N * nu, npar))
    Gp[:N * nx, o_x:o_x + nx] = Sx
    Gp[:N * nx, o_e:o_e + N * nx] = Se
    pad = np.zeros((nx, nc))
    pad[qp.cost_idx, np.arange(nc)] = 1.0
    Gp[:N * nx, o_xs:o_xs + nc] = -np.tile(pad, (N, 1))
    Gp[N * nx:, o_us:o_us + nu] = -np.tile(np.eye(nu), (N, 1))
    iN, iu = (N - 1) * nx, N * nx + (N - 1) * nu  # offsets of x_N and u_{N-1}
    Wz = scipy.linalg.block_diag(np.kron(np.eye(N), qp.Q), np.kron(np.eye(N), qp.R))
    Wz[iN:iN + nx, iN:iN + nx] = qp.Pxx
    Wz[iu:iu + nu, iu:iu + nu] += qp.Puu
    Wz[iN:iN + nx, iu:iu + nu] += qp.Pxu
    Wz[iu:iu + nu, iN:iN + nx] += qp.Pxu.T
    # Moves dU = D U - E0 u_prev, weight S.
    D = np.eye(N * nu) - np.eye(N * nu, k=-nu)
    Sbar = np.kron(np.eye(N), qp.S)
    E0p = np.zeros((N * nu, npar))
    E0p[:nu, o_up:o_up + nu] = np.eye(nu)
    H = 2.0 * (Gz.T @ Wz @ Gz + D.T @ Sbar @ D)
    Fq = 2.0 * (Gz.T @ Wz @ Gp - D.T @ Sbar @ E0p)
    # Decision inputs in units of their half range (elevator 25 deg, piston 2 mm/s): both O(1).
    Mb = qp.Mb * np.tile(qp.input_scale, nb)[None, :]
    Hb = Mb.T @ H @ Mb
    Hb = 0.5 * (Hb + Hb.T)
    Fqb = Mb.T @ Fq

    # Constraint rows over the decision vector [Ub (nb nu); s_theta (ns); s_z (ns)].
    nv = nb * nu + 2 * qp.ns
    ns = qp.ns
    rows, lmap = [], []
    # input box
    rows.append(np.hstack([np.diag(np.tile(qp.input_scale, nb)), np.zeros((nb * nu, 2 * ns))]))
    lmap.append(np.zeros((nb * nu, npar)))
    # moves of each rate-limited input between blocks (the first relative to the previous command)
    for j in qp.rate_inputs:
        mv = np.zeros((nb, nv))
        for b in range(nb):
            mv[b, b * nu + j] = qp.input_scale[j]
            if b > 0:
                mv[b, (b - 1) * nu + j] = -qp.input_scale[j]
        rows.append(mv)
        lm = np.zeros((nb, npar))
        lm[0, o_up + j] = 1.0
        lmap.append(lm)

    def predicted(name: str, stages: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # rows of one predicted state at some stages: value = Su U + (Sx dx0 + Se E), so the
        # bounds move by minus the free response (the x_s columns of Gp are not part of it)
        sel = (stages - 1) * nx + qp.dm.index(name)
        free = -Gp[sel]
        free[:, o_xs:] = 0.0
        return Su[sel] @ Mb, free

    # travel of each rate-driven actuator state at block ends
    for a in qp.travel_actuators:
        r, lm = predicted(a.state, qp.block_ends)
        rows.append(np.hstack([r, np.zeros((nb, 2 * ns))]))
        lmap.append(lm)
    eye_s, zer_s = np.eye(ns), np.zeros((ns, ns))
    for j, name in enumerate(("theta", "z")):
        r, lm = predicted(name, qp.soft_stages)
        slack = [zer_s, zer_s]
        slack[j] = SLACK_UNIT * eye_s
        rows.append(np.hstack([r, -slack[0], -slack[1]]))  # upper: x - s <= hi
        rows.append(np.hstack([r, slack[0], slack[1]]))    # lower: x + s >= lo
        lmap += [lm, lm]
    rows.append(np.hstack([np.zeros((2 * ns, nb * nu)), SLACK_UNIT * np.eye(2 * ns)]))
    lmap.append(np.zeros((2 * ns, npar)))
    return Hb, Fqb, np.vstack(rows), np.vstack(lmap)


def const_bounds(qp: CondensedQP) -> tuple[np.ndarray, np.ndarray]:
    """Parameter-independent parts ``l0, u0`` of the bounds (deviations from the trim)."""
    dm, nb, ns = qp.dm, qp.nb, qp.ns
    ut = dm.u_trim
    lo_u = np.array([qp.input_bounds[a.input][0] for a in qp.actuators]) - ut
    hi_u = np.array([qp.input_bounds[a.input][1] for a in qp.actuators]) - ut
    ith, iz = dm.index("theta"), dm.index("z")
    env = qp.settings.envelope
    inf = np.inf
    l0 = [np.tile(lo_u, nb)]
    u0 = [np.tile(hi_u, nb)]
    for j in qp.rate_inputs:
        r = qp.rate_steps[qp.actuators[j].input]
        l0.append(np.full(nb, -r))
        u0.append(np.full(nb, r))
    for a in qp.travel_actuators:
        i = dm.index(a.state)
        l0.append(np.full(nb, a.travel[0] - dm.x_trim[i]))
        u0.append(np.full(nb, a.travel[1] - dm.x_trim[i]))
    l0 += [np.full(ns, -inf), np.full(ns, env.pitch_min - dm.x_trim[ith]),
           np.full(ns, -inf), np.full(ns, qp.depth_envelope[0] - dm.x_trim[iz]), np.zeros(2 * ns)]
    u0 += [np.full(ns, env.pitch_max - dm.x_trim[ith]), np.full(ns, inf),
           np.full(ns, qp.depth_envelope[1] - dm.x_trim[iz]), np.full(ns, inf), np.full(2 * ns, inf)]
    return np.concatenate(l0), np.concatenate(u0)


def small_param_map(qp: CondensedQP) -> np.ndarray:
    """``T`` with ``p = T @ ps`` for the LTI parameter ``ps = (dx0 (nx), d (nd), xs (nc), us (nu),
    u_prev (nu), 1)``: the affine term is ``c + Bd d`` at every stage."""
    N, nx, nu = qp.N, qp.nx, qp.nu
    nc = len(qp.cost_idx)
    nd = qp.nd
    nps = nx + nd + nc + 2 * nu + 1
    T = np.zeros((qp.n_params, nps))
    T[:nx, :nx] = np.eye(nx)
    T[nx:nx + N * nx, nx:nx + nd] = np.tile(qp.dm.Bd, (N, 1))
    T[nx:nx + N * nx, -1] = np.tile(qp.dm.c, N)
    T[nx + N * nx:, nx + nd:nx + nd + nc + 2 * nu] = np.eye(nc + 2 * nu)
    return T


def fixed_rows(qp: CondensedQP) -> int:
    """Number of constraint rows that do not depend on the model (input box and input moves)."""
    return qp.nb * qp.nu + qp.nb * len(qp.rate_inputs)


def prediction_rows(qp: CondensedQP) -> int:
    """Number of constraint rows on predicted states (travel at block ends, envelopes)."""
    return qp.nb * len(qp.travel_actuators) + 4 * qp.ns


def full_params(qp: CondensedQP, ps: np.ndarray, e_seq: np.ndarray) -> np.ndarray:
    """The full parameter vector ``p`` from the LTI one and the affine terms ``e_seq (N, nx)`` per stage."""
    nx, nd = qp.nx, qp.nd
    d = ps[nx:nx + nd]
    E = (e_seq + (qp.dm.Bd @ d)[None, :]).ravel()
    return np.concatenate([ps[:nx], E, ps[nx + nd:-1]])


def predict_states(qp: CondensedQP, ps: np.ndarray, dU: np.ndarray, lti_pred: tuple[np.ndarray, ...],
                    ltv: tuple | None) -> np.ndarray:
    """Predicted absolute prediction states, stages 1..N, shape (N, nx)."""
    nx, nu = qp.nx, qp.nu
    x = ps[:nx].copy()
    d = ps[nx:nx + qp.nd]
    if ltv is None:
        Sx, Su, Sw = lti_pred
        return (Sx @ x + Su @ dU + Sw @ (qp.dm.c + qp.dm.Bd @ d)).reshape(qp.N, nx) + qp.dm.x_trim
    A_seq, B_seq, p = ltv
    E = p[nx:nx + qp.N * nx].reshape(qp.N, nx)
    out = np.empty((qp.N, nx))
    for k in range(qp.N):
        x = A_seq[k] @ x + B_seq[k] @ dU[k * nu:(k + 1) * nu] + E[k]
        out[k] = x
    return out + qp.dm.x_trim
