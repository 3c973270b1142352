"""Propelled level flight and hover: the trims of the AUV mode.

Level flight (:func:`steady_level`) holds a depth at a speed on the thrusters: the surge, heave and
pitch balances and a zero depth rate fix four of the five quantities angle of attack, pitch, thrust,
elevator and piston at the given speed. With the pitch given the four follow from a CasADi Newton
root finder; with the pitch free the trim is the one of least thrust (least drag), from IPOPT on the
same equations. Hover (:func:`hover`) is the vehicle at rest and neutral at a depth: the piston where
the net buoyancy vanishes and the pitch where gravity's moment does.

Both check the actuator limits and name the one in the way; both return a :class:`TrimPoint` whose
residual is the largest rate of the states that are constant there.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np
import scipy.optimize

from plant.errors import ParameterError, TrimError
from plant.model import GliderModel
from plant.trim.point import TRIM_RESIDUAL_TOL, TrimPoint
from plant.trim.scale import check_trim_depth, naming_extremes
from plant.trim.solve import violated_limit
from plant.validate import check_finite

_LEVEL_UNKNOWNS = ("alpha", "theta", "thrust", "delta", "d_p")
"""The variables of a level-flight trim (the speed is given)."""
_BALANCE = ("v1", "v3", "q")
_MAX_SPEED_BISECTIONS = 14
"""Bisections of the fastest level speed: 0.5 m/s / 2^14, about 3e-5 m/s."""
_PITCH_SEARCH_DEG = 30.0
"""Pitch (deg) either side of level over which the least-thrust trim is searched."""


def _require_thruster(model: GliderModel, what: str) -> None:
    if not model.has_thruster:
        raise ParameterError(f"{what} needs a vehicle with thrusters (a [thruster] section); the "
                             f"'{model.params.name}' parameter set has none")


@lru_cache(maxsize=16)
def _level_equations(model: GliderModel) -> tuple[ca.Function, ca.Function]:
    """``(residual(w, speed, depth), xu(w, speed, depth))`` over the unknowns :data:`_LEVEL_UNKNOWNS`."""
    w = ca.SX.sym("w", len(_LEVEL_UNKNOWNS))
    speed, depth = ca.SX.sym("speed"), ca.SX.sym("depth")
    W = dict(zip(_LEVEL_UNKNOWNS, (w[i] for i in range(w.shape[0]))))
    x = ca.SX.zeros(model.nx)
    x[model.state_index("z")] = depth
    x[model.state_index("theta")] = W["theta"]
    x[model.state_index("v1")] = speed * ca.cos(W["alpha"])
    x[model.state_index("v3")] = speed * ca.sin(W["alpha"])
    for name in ("thrust", "delta", "d_p"):
        x[model.state_index(name)] = W[name]
    u = ca.SX.zeros(model.nu)
    u[model.input_index("delta_cmd")] = W["delta"]  # the servos hold their commands
    u[model.input_index("thrust_cmd")] = W["thrust"]
    xdot = model.f(x, u, model.p0)
    residual = ca.vertcat(*(xdot[model.state_index(n)] for n in (*_BALANCE, "z")))
    return (ca.Function("level_residual", [w, speed, depth], [residual]),
            ca.Function("level_xu", [w, speed, depth], [x, u]))


def _guess(model: GliderModel, speed: float, depth: float, pitch: float | None) -> np.ndarray:
    k = model.hydro_coefficients(depth=depth)
    theta = 0.0 if pitch is None else pitch
    return np.array([theta, theta, k["KD0"] * speed ** 2, 0.0, model.buoyancy_actuator(0.0, depth)])


def _solve_fixed_pitch(model: GliderModel, speed: float, depth: float, pitch: float) -> np.ndarray | None:
    residual, _ = _level_equations(model)
    free = [0, 2, 3, 4]  # alpha, thrust, delta, d_p; theta given
    wf = ca.SX.sym("wf", len(free))
    par = ca.SX.sym("par", 3)  # theta, speed, depth
    w = ca.vertcat(wf[0], par[0], wf[1], wf[2], wf[3])
    G = ca.Function("level_fixed_pitch", [wf, par], [residual(w, par[1], par[2])])
    solver = ca.rootfinder("level", "newton", G, {"error_on_fail": False, "abstol": 1e-13, "max_iter": 60,
                                                  "print_iteration": False, "show_eval_warnings": False})
    sol = np.asarray(solver(_guess(model, speed, depth, pitch)[free], [pitch, speed, depth])).ravel()
    if not solver.stats().get("success", False) or not np.all(np.isfinite(sol)):
        return None
    return np.array([sol[0], pitch, sol[1], sol[2], sol[3]])


def _solve_least_thrust(model: GliderModel, speed: float, depth: float) -> np.ndarray | None:
    """The level flight of least thrust over the pitch: the fixed-pitch solutions form a one-parameter
    family, so the least thrust is a scalar minimisation (scipy's bounded Brent, which also handles the
    kink of the elevator drag ``|delta|``), started in the best cell of a grid within the actuator limits."""
    grid = np.radians(np.arange(-_PITCH_SEARCH_DEG, _PITCH_SEARCH_DEG + 0.5, 1.0))
    found = []
    for pitch in grid:
        w = _solve_fixed_pitch(model, speed, depth, float(pitch))
        if w is not None and _within_limits(model, w):
            found.append((w[2], float(pitch)))
    if not found:
        return None
    _, best = min(found)
    step = math.radians(1.0)

    def thrust(pitch: float) -> float:
        w = _solve_fixed_pitch(model, speed, depth, pitch)
        return float(w[2]) if w is not None and _within_limits(model, w) else math.inf

    res = scipy.optimize.minimize_scalar(thrust, bounds=(best - step, best + step), method="bounded",
                                         options={"xatol": 1e-10})
    pitch = float(res.x) if math.isfinite(res.fun) and res.fun <= thrust(best) else best
    w = _solve_fixed_pitch(model, speed, depth, pitch)
    if w is None:
        return None
    polished = _stationary(model, speed, depth, w)
    if polished is not None and _within_limits(model, polished) and polished[2] <= w[2] + 1e-9 * abs(w[2]):
        return polished
    return w


def _stationary(model: GliderModel, speed: float, depth: float, w0: np.ndarray) -> np.ndarray | None:
    """The least-thrust trim near ``w0`` to round-off, or None: Brent's minimum of a smooth thrust is only
    resolved to ~1e-8 rad (the thrust is flat there to sqrt(eps)), so Newton on the stationarity
    conditions of thrust subject to the balances (exact CasADi derivatives, multipliers ``lam``) refines
    it. Not used where the elevator drag's ``|delta|`` kink holds the minimum (not stationary there)."""
    residual, _ = _level_equations(model)
    w, lam = ca.SX.sym("w", len(_LEVEL_UNKNOWNS)), ca.SX.sym("lam", len(_BALANCE) + 1)
    par = ca.SX.sym("par", 2)  # speed, depth
    lagrangian = w[2] - ca.dot(lam, residual(w, par[0], par[1]))
    G = ca.Function("level_least_thrust", [ca.vertcat(w, lam), par],
                    [ca.vertcat(ca.gradient(lagrangian, w), residual(w, par[0], par[1]))])
    jac = np.asarray(ca.Function("J", [w, par], [ca.jacobian(residual(w, par[0], par[1]), w)])(w0, [speed, depth]))
    lam0 = np.linalg.lstsq(jac.T, np.eye(len(_LEVEL_UNKNOWNS))[2], rcond=None)[0]
    solver = ca.rootfinder("least_thrust", "newton", G, {"error_on_fail": False, "abstol": 1e-13, "max_iter": 20,
                                                         "print_iteration": False, "show_eval_warnings": False})
    sol = np.asarray(solver(np.concatenate([w0, lam0]), [speed, depth])).ravel()
    if not solver.stats().get("success", False) or not np.all(np.isfinite(sol)):
        return None
    return sol[:len(_LEVEL_UNKNOWNS)]


def _within_limits(model: GliderModel, w: np.ndarray) -> bool:
    values = dict(zip(_LEVEL_UNKNOWNS, w))
    return all(model.actuator(n).travel[0] <= values[n] <= model.actuator(n).travel[1] for n in ("delta", "d_p"))


def _trim_point(model: GliderModel, w: np.ndarray, speed: float, depth: float, kind: str) -> TrimPoint:
    _, xu = _level_equations(model)
    x, u = (np.asarray(v).ravel() for v in xu(w, speed, depth))
    steady = [model.state_index(n) for n in model.steady_states]
    residual = float(np.max(np.abs(model.rhs(x, u)[steady])))
    return TrimPoint(model, x, u, model.output(x, u), residual, False, kind)


def _limit_error(model: GliderModel, trim: TrimPoint) -> str | None:
    labels = {"thrust": ("thrust", "N", 1.0), "delta": ("elevator angle", "deg", 180 / math.pi),
              "d_p": ("piston stroke", "m", 1.0)}
    violated = violated_limit(model, trim, tuple(labels))
    if violated is None:
        return None
    name, value, lo, hi = violated
    label, unit, scale = labels[name]
    return (f"it needs {name} = {value * scale:.4g} {unit}, beyond the {label} limit "
            f"[{lo * scale:.4g}, {hi * scale:.4g}] {unit}")


def level_solution(model: GliderModel, speed: float, depth: float, pitch: float | None) -> TrimPoint | None:
    """The level-flight trim ignoring the actuator limits, or None if the equations have no root."""
    w = (_solve_least_thrust(model, speed, depth) if pitch is None
         else _solve_fixed_pitch(model, speed, depth, pitch))
    if w is None:
        return None
    trim = _trim_point(model, w, speed, depth, "level")
    # Beyond a stroke end the end stop moves the piston: judge the root by the balances alone; the
    # limit check reports such a root.
    balances = [model.state_index(n) for n in (*_BALANCE, "z")]
    return trim if np.max(np.abs(model.rhs(trim.x, trim.u)[balances])) <= TRIM_RESIDUAL_TOL else None


@naming_extremes
def max_level_speed(model: GliderModel, depth: float = 0.0, pitch: float | None = None) -> float:
    """The fastest level flight (m/s) within every actuator limit, at ``depth`` (m) and ``pitch`` (rad;
    default free, least thrust): a bisection on the speed over :func:`level_solution`."""
    _require_thruster(model, "level flight")
    lo, hi = 0.0, 0.5
    while hi < 50.0:
        trim = level_solution(model, hi, depth, pitch)
        if trim is None or _limit_error(model, trim) is not None:
            break
        lo, hi = hi, 2 * hi
    for _ in range(_MAX_SPEED_BISECTIONS):
        mid = 0.5 * (lo + hi)
        trim = level_solution(model, mid, depth, pitch)
        if trim is not None and _limit_error(model, trim) is None:
            lo = mid
        else:
            hi = mid
    return lo


@naming_extremes
def steady_level(model: GliderModel, depth: float, speed: float, pitch: float | None = None) -> TrimPoint:
    """Propelled level flight at a depth and speed.

    Parameters
    ----------
    model : GliderModel
        A vehicle with thrusters.
    depth : float
        Depth (m, positive down) of the flight, held: zero depth rate.
    speed : float
        Speed through the water V (m/s), > 0.
    pitch : float, optional
        Pitch (rad, positive nose-up), in (-pi/2, pi/2). Without it the trim is the one of least
        thrust over every pitch.

    Returns
    -------
    TrimPoint
        ``kind = "level"``; thrust, elevator and piston hold the flight, their commands in ``u``.

    Raises
    ------
    ParameterError
        If the vehicle has no thrusters, or a value is out of its domain.
    TrimError
        If no level flight exists there, or it needs an actuator beyond its limit (the message names
        the limit and, for the thrust, the fastest level flight the thrusters reach).
    """
    _require_thruster(model, "level flight")
    check_finite("depth", depth)
    check_finite("speed", speed)
    check_trim_depth(model, depth)
    if not 0.0 < speed <= 20.0:
        raise ParameterError(f"The 'speed' argument must be in (0, 20] m/s. Got {speed!r} instead.")
    if pitch is not None:
        check_finite("pitch", pitch)
        if not -math.pi / 2 < pitch < math.pi / 2:
            raise ParameterError(f"The 'pitch' argument must be in (-pi/2, pi/2) rad. Got {pitch!r} instead.")
    given = f"at {speed:g} m/s and {depth:g} m" + ("" if pitch is None else f", pitch {math.degrees(pitch):.4g} deg")
    trim = level_solution(model, speed, depth, pitch)
    if trim is None:
        raise TrimError(f"no level flight {given}: no thrust, elevator and piston balance forces and moment")
    reason = _limit_error(model, trim)
    if reason is not None:
        if "thrust" in reason.split(",")[0]:
            reason += f"; the fastest level flight is {max_level_speed(model, depth, pitch):.3f} m/s"
        raise TrimError(f"no level flight {given}: {reason}")
    return trim


@naming_extremes
def hover(model: GliderModel, depth: float) -> TrimPoint:
    """At rest, neutral and level at a depth: zero velocity, the piston (ballast) where the net buoyancy
    vanishes, the pitch where gravity's moment does, thrust and elevator at zero.

    Raises
    ------
    TrimError
        If neutral buoyancy at that depth needs the buoyancy actuator beyond its travel.
    """
    check_finite("depth", depth)
    if depth < 0:
        raise ParameterError(f"The 'depth' argument must be at least 0 m. Got {depth!r} instead.")
    check_trim_depth(model, depth)
    name = model.buoyancy_state
    needed = model.buoyancy_actuator(0.0, depth)
    lo, hi = model.actuator(name).travel
    if not lo <= needed <= hi:
        raise TrimError(f"no hover at {depth:g} m: neutral buoyancy needs {name} = {needed:.4g} "
                        f"{model.signal(name).unit}, beyond its travel [{lo:g}, {hi:g}]")
    x = model.rest_state(depth)
    u = np.zeros(model.nu)
    steady = [model.state_index(n) for n in model.steady_states]
    residual = float(np.max(np.abs(model.rhs(x, u)[steady])))
    return TrimPoint(model, x, u, model.output(x, u), residual, False, "hover")
