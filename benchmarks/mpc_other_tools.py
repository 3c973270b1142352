"""The MPC's QP posed to other tools, for ``benchmarks/bench_mpc.py``: python-control's optimal-control
MPC (``control.optimal.solve_ocp``) and do-mpc with IPOPT, each on the same problem without move
blocking and with soft rows on every stage (what they can express), from the same QP parameters.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from controller.mpc.condensed import CondensedQP


def python_control_first_inputs(qp: CondensedQP, seq) -> tuple[np.ndarray, np.ndarray]:
    """The QP of ``qp`` (no blocking, soft rows every stage) through ``control.optimal.solve_ocp``.

    The move penalty is expressed by augmenting the state with the previous input; the slacks are
    extra inputs with the same exact-penalty cost; constraints are linear trajectory constraints on
    the next state (python-control applies them at every time point, the QP on stages 1..N).
    """
    import control
    import control.optimal as opt
    from scipy.optimize import LinearConstraint

    dm, N = qp.dm, qp.N
    nx, nu = dm.A.shape[0], 2
    first = np.empty((len(seq), 2))
    times = np.empty(len(seq))
    for j, (phase, ps) in enumerate(seq):
        dx0, d, xs, us, du_prev = _split(qp, ps)
        w = dm.c + dm.Bd @ d
        # state (dx (n), du_prev (2), 1), input (du (2), s_theta, s_z)
        A = np.zeros((nx + 3, nx + 3))
        A[:nx, :nx] = dm.A
        A[:nx, -1] = w
        A[-1, -1] = 1.0
        B = np.zeros((nx + 3, 4))
        B[:nx, :nu] = dm.B
        B[nx:nx + nu, :nu] = np.eye(nu)
        sys = control.ss(A, B, np.eye(nx + 3), 0, dm.dt)
        stage, terminal = _ocp_costs(qp, xs, us)
        constraints = [LinearConstraint(*_ocp_rows(qp, A, B))]
        x0 = np.r_[dx0, du_prev, 1.0]
        start = time.perf_counter()
        res = opt.solve_ocp(sys, np.arange(N + 1) * dm.dt, x0, stage, constraints, terminal_cost=terminal,
                            initial_guess=np.zeros((4, N + 1)), minimize_method="SLSQP",
                            minimize_options={"maxiter": 500, "ftol": 1e-10}, print_summary=False)
        times[j] = time.perf_counter() - start
        first[j] = np.asarray(res.inputs)[:nu, 0] + dm.u_trim
    return first, times


def _ocp_costs(qp: CondensedQP, xs: np.ndarray, us: np.ndarray) -> tuple[Callable, Callable]:
    """Stage and terminal cost of the python-control problem for the targets ``xs`` (cost states), ``us``.

    Over the augmented state ``(dx (n), du_prev (2), 1)`` and input ``(du (2), s_theta, s_z)``.
    """
    dm, env = qp.dm, qp.settings.envelope
    nx, nu = dm.A.shape[0], 2
    xs7 = np.zeros(nx)
    xs7[qp.cost_idx] = xs

    def stage(x, u):
        e = x[:nx] - xs7
        v = u[:nu] - us
        m = u[:nu] - x[nx:nx + nu]
        s = u[nu:]
        return (e @ qp.Q @ e + v @ qp.R @ v + m @ qp.S @ m
                + env.pitch_penalty * s[0] + env.depth_penalty * s[1] + env.slack_weight * (s @ s) / 2)

    def terminal(x, u):
        xi = np.r_[x[qp.cost_idx] - xs, x[nx:nx + nu] - us]
        return xi @ qp.P_aug @ xi

    return stage, terminal


def _ocp_rows(qp: CondensedQP, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear trajectory constraints of the python-control problem: rows over ``(state, input)`` of
    the augmented system ``A`` (nx + 3 states), ``B`` (4 inputs), and their lower and upper bounds."""
    dm, env = qp.dm, qp.settings.envelope
    nx = dm.A.shape[0]
    ith, iz, idp = dm.index("theta"), dm.index("z"), dm.index("d_p")
    lo_u, hi_u = _input_box(qp)
    rows, lb, ub = [], [], []

    def row(xc, uc, lo, hi):
        r = np.zeros(nx + 3 + 4)
        for i, c in xc:
            r[i] = c
        for i, c in uc:
            r[nx + 3 + i] = c
        rows.append(r)
        lb.append(lo)
        ub.append(hi)

    def next_state(i: int, slack: int = -1, sign: float = 0.0) -> tuple[list, list]:
        # state i one step ahead, A x + B u (+ w through the constant state), as in the QP's rows
        xc = [(j, A[i, j]) for j in range(nx + 3) if A[i, j] != 0]
        uc = [(j, B[i, j]) for j in range(4) if B[i, j] != 0]
        if slack >= 0:
            uc.append((slack, sign))
        return xc, uc

    row([], [(0, 1)], lo_u[0], hi_u[0])
    row([], [(1, 1)], lo_u[1], hi_u[1])
    row([(nx, -1)], [(0, 1)], -qp.rate_steps["delta_cmd"], qp.rate_steps["delta_cmd"])
    stroke = _travel(qp, "d_p")
    row(*next_state(idp), stroke[0] - dm.x_trim[idp], stroke[1] - dm.x_trim[idp])
    row(*next_state(ith, 2, -1.0), -np.inf, env.pitch_max - dm.x_trim[ith])
    row(*next_state(ith, 2, 1.0), env.pitch_min - dm.x_trim[ith], np.inf)
    row(*next_state(iz, 3, -1.0), -np.inf, qp.depth_envelope[1] - dm.x_trim[iz])
    row(*next_state(iz, 3, 1.0), qp.depth_envelope[0] - dm.x_trim[iz], np.inf)
    row([], [(2, 1)], 0.0, np.inf)
    row([], [(3, 1)], 0.0, np.inf)
    return np.array(rows), np.array(lb), np.array(ub)


def _split(qp: CondensedQP, ps: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(dx0, d, xs, us, du_prev)`` of an LTI parameter vector (:meth:`CondensedQP.parameters`)."""
    n, nd, nc, nu = qp.nx, qp.nd, len(qp.cost_idx), qp.nu
    cuts = np.cumsum([n, nd, nc, nu, nu])
    return tuple(np.split(np.asarray(ps)[:cuts[-1]], cuts[:-1]))


def _input_box(qp: CondensedQP) -> tuple[np.ndarray, np.ndarray]:
    """The phase's input bounds in deviations from the trim, in input order."""
    lo = np.array([qp.input_bounds[n][0] for n in qp.dm.inputs]) - qp.dm.u_trim
    hi = np.array([qp.input_bounds[n][1] for n in qp.dm.inputs]) - qp.dm.u_trim
    return lo, hi


def _travel(qp: CondensedQP, state: str) -> tuple[float, float]:
    """Travel limits of an actuator state."""
    return next(a.travel for a in qp.actuators if a.state == state)


def do_mpc_first_inputs(qp: CondensedQP, seq) -> tuple[np.ndarray, np.ndarray]:
    """The QP of ``qp`` (no blocking, soft rows every stage) as a do-mpc problem solved by IPOPT.

    Model: discrete, state ``(dx (n), du_prev (2))``, input ``(du (2), s_theta, s_z)``; the affine
    term and the target are time-varying parameters set each step. The move penalty and the
    terminal cost use the previous input carried in the state, the slacks are inputs with the
    same exact-penalty cost, and the soft rows act on the next state, as in the QP.
    """
    import casadi as ca
    import do_mpc

    dm, N = qp.dm, qp.N
    n, nc = dm.A.shape[0], len(qp.cost_idx)
    env = qp.settings.envelope
    model = do_mpc.model.Model("discrete")
    x = model.set_variable("_x", "x", (n, 1))
    up = model.set_variable("_x", "up", (2, 1))
    u = model.set_variable("_u", "u", (4, 1))
    w = model.set_variable("_tvp", "w", (n, 1))
    xs = model.set_variable("_tvp", "xs", (nc, 1))
    us = model.set_variable("_tvp", "us", (2, 1))
    x_next = ca.DM(dm.A) @ x + ca.DM(dm.B) @ u[:2] + w
    model.set_rhs("x", x_next)
    model.set_rhs("up", u[:2])
    model.setup()
    # after setup the model holds its own symbols: rebuild the expressions from them
    x, up, u = model.x["x"], model.x["up"], model.u["u"]
    w, xs, us = model.tvp["w"], model.tvp["xs"], model.tvp["us"]
    x_next = ca.DM(dm.A) @ x + ca.DM(dm.B) @ u[:2] + w
    Q, R, S, P = (ca.DM(m) for m in (qp.Q, qp.R, qp.S, qp.P_aug))
    cost = ca.DM(np.eye(dm.A.shape[0])[qp.cost_idx])  # picks the cost states (all but the depth)
    e = x - cost.T @ xs
    v = u[:2] - us
    mv = u[:2] - up
    lterm = (e.T @ Q @ e + v.T @ R @ v + mv.T @ S @ mv + env.pitch_penalty * u[2] + env.depth_penalty * u[3]
             + env.slack_weight * (u[2] ** 2 + u[3] ** 2) / 2)
    xi = ca.vertcat(cost @ x - xs, up - us)
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = N
    mpc.settings.t_step = dm.dt
    mpc.settings.store_full_solution = False
    mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "ipopt.tol": 1e-10, "print_time": 0,
                                "ipopt.sb": "yes"}
    mpc.set_objective(lterm=lterm, mterm=xi.T @ P @ xi)
    lo_u, hi_u = _input_box(qp)
    mpc.bounds["lower", "_u", "u"] = np.r_[lo_u, 0.0, 0.0]
    mpc.bounds["upper", "_u", "u"] = np.r_[hi_u, np.inf, np.inf]
    idp, ith, iz = dm.index("d_p"), dm.index("theta"), dm.index("z")
    lo_x, hi_x = np.full(n, -np.inf), np.full(n, np.inf)
    stroke = _travel(qp, "d_p")
    lo_x[idp], hi_x[idp] = stroke[0] - dm.x_trim[idp], stroke[1] - dm.x_trim[idp]
    mpc.bounds["lower", "_x", "x"] = lo_x
    mpc.bounds["upper", "_x", "x"] = hi_x
    mpc.set_nl_cons("rate_hi", u[0] - up[0], ub=qp.rate_steps["delta_cmd"])
    mpc.set_nl_cons("rate_lo", up[0] - u[0], ub=qp.rate_steps["delta_cmd"])
    mpc.set_nl_cons("pitch_hi", x_next[ith] - u[2], ub=env.pitch_max - dm.x_trim[ith])
    mpc.set_nl_cons("pitch_lo", -x_next[ith] - u[2], ub=-(env.pitch_min - dm.x_trim[ith]))
    mpc.set_nl_cons("depth_hi", x_next[iz] - u[3], ub=qp.depth_envelope[1] - dm.x_trim[iz])
    mpc.set_nl_cons("depth_lo", -x_next[iz] - u[3], ub=-(qp.depth_envelope[0] - dm.x_trim[iz]))
    template = mpc.get_tvp_template()
    current = {"w": np.zeros(n), "xs": np.zeros(nc), "us": np.zeros(2)}

    def tvp_fun(t_now):
        for k in range(N + 1):
            template["_tvp", k, "w"] = current["w"]
            template["_tvp", k, "xs"] = current["xs"]
            template["_tvp", k, "us"] = current["us"]
        return template

    mpc.set_tvp_fun(tvp_fun)
    mpc.setup()
    first = np.empty((len(seq), 2))
    times = np.empty(len(seq))
    for j, (phase, ps) in enumerate(seq):
        dx0, d, xs_v, us_v, du_prev = _split(qp, ps)
        current.update(w=dm.c + dm.Bd @ d, xs=xs_v, us=us_v)
        x0 = np.r_[dx0, du_prev]
        mpc.x0 = x0
        if j == 0:
            mpc.set_initial_guess()
        start = time.perf_counter()
        u0 = np.asarray(mpc.make_step(x0)).ravel()
        times[j] = time.perf_counter() - start
        first[j] = u0[:2] + dm.u_trim
    return first, times
