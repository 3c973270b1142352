"""Steady glides by a CasADi Newton root finder on the model's own right-hand side.

Five quantities describe a glide (angle of attack, glide angle, speed and the two actuator
positions; the pitch is ``alpha + zeta``); the surge, heave and pitch balances leave two to be fixed.
:func:`solve_unbounded` returns the forward-glide root of smallest |alpha| for any two, at a given
depth of the water column, ignoring the actuator limits, which :func:`violated_limit` checks.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from plant.model import GliderModel
from plant.trim.point import TRIM_RESIDUAL_TOL, TrimPoint

_ALPHA_SEEDS = (0.03, 0.06, 0.01, 0.1, 0.15)
_BALANCE_STATES = ("v1", "v3", "q")
"""States whose rates are the surge, heave and pitch balance of a steady glide."""
_MIN_SPEED = 1e-3  # m/s: slower roots are the hovering solution V = 0, m_0 = 0


_ALPHA_GRID = np.linspace(1e-4, 0.5, 2000)
"""Angles of attack (rad) over which the glide-angle bounds and the trim's first guesses are searched."""


def basis(model: GliderModel, fixed_names: tuple[str, ...] | set[str]) -> tuple[str, ...]:
    """The five trim variables the root finder works in: ``alpha, zeta, V`` and the actuators, with the
    pitch ``theta`` in place of ``zeta`` (or, with both fixed, of ``alpha``) when the pitch is fixed."""
    angles = ("alpha", "zeta")
    if "theta" in fixed_names:
        angles = ("zeta", "theta") if "zeta" in fixed_names else ("alpha", "theta")
    return (*angles, "V", *model.glide_actuator_bounds)


def drag_over_lift(model: GliderModel, delta: np.ndarray) -> np.ndarray:
    """``D/L`` of the model's hydrodynamics over :data:`_ALPHA_GRID` (rows) and the elevator angles
    ``delta`` (columns); inf where the lift is not positive. In either hydrodynamic form the ratio does
    not depend on the density."""
    CL, CD, _ = model.force_coefficients(_ALPHA_GRID[:, None], delta[None, :])
    return np.where(CL > 0, CD / np.where(CL > 0, CL, 1.0), np.inf)


def min_glide_angle(model: GliderModel, elevator: float | None = None) -> float:
    """Shallowest glide angle magnitude (rad) the hydrodynamics allow: ``atan(min D/L)``.

    With ``elevator=None`` the minimum is over every elevator angle within its limit.
    """
    if "delta" in model.actuator_state_bounds:
        lim = model.actuator_state_bounds["delta"][1]
        delta = np.linspace(-lim, lim, 101) if elevator is None else np.array([elevator])
    else:
        delta = np.zeros(1)
    return float(np.arctan(drag_over_lift(model, delta).min()))


@lru_cache(maxsize=64)
def _rootfinder(model: GliderModel, fixed_names: tuple[str, ...]) -> tuple[ca.Function, ca.Function]:
    """Root finder in the free trim variables with the fixed ones and the depth as parameters, and the
    map from the five trim variables of :func:`basis` and the depth to ``(x, u)``."""
    names = basis(model, fixed_names)
    w = ca.SX.sym("w", 5)
    depth = ca.SX.sym("depth")
    W = dict(zip(names, (w[i] for i in range(5))))
    if "theta" not in W:
        W["theta"] = W["alpha"] + W["zeta"]
    elif "alpha" not in W:
        W["alpha"] = W["theta"] - W["zeta"]
    alpha, V = W["alpha"], W["V"]
    x = ca.SX.zeros(model.nx)
    x[model.state_index("z")] = depth
    x[model.state_index("theta")] = W["theta"]
    x[model.state_index("v1")] = V * ca.cos(alpha)
    x[model.state_index("v3")] = V * ca.sin(alpha)
    for name in model.glide_actuator_bounds:  # the glider's actuator positions are trim variables; no thrust
        x[model.state_index(name)] = W[name]
    u = ca.SX.zeros(model.nu)
    if "delta_cmd" in model.input_names:  # the servo holds the elevator at its command
        u[model.input_index("delta_cmd")] = W["delta"]
    xu = ca.Function("trim_xu", [w, depth], [x, u])
    xdot = model.f(x, u, model.p0)
    residual = ca.vertcat(*(xdot[model.state_index(n)] for n in _BALANCE_STATES))
    free = [n for n in names if n not in fixed_names]
    w_free = ca.vertcat(*(W[n] for n in free))
    w_fixed = ca.vertcat(*(W[n] for n in fixed_names), depth)
    G = ca.Function("trim_residual", [w_free, w_fixed], [residual])
    # A Newton step may leave the attached flow, where the elevator has no effect and the Jacobian is
    # singular: that start fails (NaN), quietly, and the next one is tried.
    solver = ca.rootfinder("trim", "newton", G, {"error_on_fail": False, "abstol": 1e-13, "max_iter": 60,
                                                  "print_iteration": False, "show_eval_warnings": False})
    return solver, xu


def _complete(values: dict[str, float]) -> dict[str, float]:
    """``values`` with the one of ``alpha``, ``zeta``, ``theta = alpha + zeta`` that follows from the others."""
    if "theta" not in values:
        values["theta"] = values["alpha"] + values["zeta"]
    elif "zeta" not in values:
        values["zeta"] = values["theta"] - values["alpha"]
    elif "alpha" not in values:
        values["alpha"] = values["theta"] - values["zeta"]
    return values


def _initial_guesses(model: GliderModel, fixed: dict[str, float], climb: bool,
                     depth: float) -> list[dict[str, float]]:
    """Starting points for Newton's method. In the wind frame a steady glide has ``D/L = tan|zeta|``,
    which gives alpha (the smallest such angle of the hydrodynamics on :data:`_ALPHA_GRID`), and the
    net buoyancy balances the resultant of lift and drag, which gives the speed."""
    sgn = -1.0 if climb else 1.0
    delta = sgn * fixed.get("delta", 0.0)  # the climb mirrors the dive: dive-sign elevator
    guesses = []
    alphas = list(_ALPHA_SEEDS)
    if "zeta" in fixed:
        ratio = drag_over_lift(model, np.array([delta]))[:, 0]
        reach = np.flatnonzero(ratio <= math.tan(abs(fixed["zeta"])))
        if reach.size:
            alphas.insert(0, float(_ALPHA_GRID[reach[0]]))
    for a in alphas:
        g = {"alpha": sgn * a, "zeta": -sgn * 0.4, "V": 0.5}
        g.update(model.vehicle.glide_guess(model.params, model.actuator_state_bounds, sgn))
        g.update(fixed)
        if "theta" in fixed:
            g.pop("zeta" if "zeta" not in fixed else "alpha")
        g = _complete(g)
        if ("zeta" in fixed or "theta" in fixed) and "V" not in fixed:
            # speed from |m_0| g = V^2 sqrt(CL^2 + CD^2), with |m_0| either fixed or a guess.
            m0 = abs(model.net_buoyancy(g[model.buoyancy_state], depth))
            CL, CD, _ = (float(c) for c in model.force_coefficients(abs(g["alpha"]), delta, depth=depth))
            g["V"] = max(0.05, math.sqrt(max(m0, 1e-3) * model.params.environment.g / math.hypot(CL, CD)))
        guesses.append(g)
    return guesses


def solve_unbounded(model: GliderModel, fixed: dict[str, float], climb: bool,
                     depth: float) -> TrimPoint | None:
    """The forward-glide root of smallest |alpha| at ``depth`` (m), ignoring actuator limits, or None.

    ``fixed`` holds two of ``alpha, zeta, theta, V`` and the actuator states, by name (SI units).
    """
    names = basis(model, set(fixed))
    fixed_names = tuple(n for n in names if n in fixed)
    solver, xu = _rootfinder(model, fixed_names)
    free = [n for n in names if n not in fixed]
    w_fixed = np.array([*(fixed[n] for n in fixed_names), depth])
    sgn = -1.0 if climb else 1.0
    attitude = [model.state_index(n) for n in ("theta", *_BALANCE_STATES)]
    steady = [model.state_index(n) for n in model.steady_states]
    best: TrimPoint | None = None
    for guess in _initial_guesses(model, fixed, climb, depth):
        sol = np.asarray(solver(np.array([guess[n] for n in free]), w_fixed)).ravel()
        if not solver.stats().get("success", False) or not np.all(np.isfinite(sol)):
            continue
        values = dict(zip(free, sol))
        values.update(fixed)
        values = _complete(values)
        # Reject roots on the wrong branch: hovering, backwards flight, lift of the wrong sign.
        if values["V"] < _MIN_SPEED or sgn * values["alpha"] <= 0 or sgn * values["zeta"] >= 0:
            continue
        if abs(values["alpha"]) > math.pi / 4 or (model.has_elevator and abs(values["delta"]) > math.pi / 2):
            continue
        w = np.array([values[n] for n in names])
        x, u = (np.asarray(v).ravel() for v in xu(w, depth))
        xdot = model.rhs(x, u)
        # Beyond a stroke end the end stop moves the actuator, so judge the root by the
        # attitude and velocity rates alone; the limit check reports such a root.
        if np.max(np.abs(xdot[attitude])) > TRIM_RESIDUAL_TOL:
            continue
        trim = TrimPoint(model, x, u, model.output(x, u), float(np.max(np.abs(xdot[steady]))), climb)
        if (best is None or abs(values["alpha"]) < abs(best["alpha"])):
            best = trim
    return best


def violated_limit(model: GliderModel, trim: TrimPoint,
                   names: tuple[str, ...] | None = None) -> tuple[str, float, float, float] | None:
    """The first actuator state of ``trim`` beyond its travel, as ``(name, value, low, high)``, or None.

    ``names`` sets the states checked and their order (default every actuator state, in state order).
    """
    bounds = model.actuator_state_bounds
    for name in bounds if names is None else names:
        lo, hi = bounds[name]
        value = trim[name]
        if not lo - 1e-12 <= value <= hi + 1e-12:
            return name, value, lo, hi
    return None
