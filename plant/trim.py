"""Steady glides (trim points) of the glide model.

In a steady glide the velocities, pitch and actuators are constant. For either
vehicle five quantities describe one: the angle of attack ``alpha``, the glide
angle ``zeta``, the speed ``V`` and two actuator positions (HTAUV: piston
``d_p`` and elevator ``delta``; Slocum: sliding mass ``r_p1`` and ballast
``m_b``). The three balance equations (surge, heave, pitch) leave two to be
chosen: fix any two of glide angle, speed, net buoyancy / piston position,
elevator angle (HTAUV) or sliding-mass position (Slocum), and :func:`steady_glide`
solves for the rest with a CasADi Newton root finder on the model's own
right-hand side, so the trim is exact for the model (residual ~1e-12).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from plant.errors import ParameterError, TrimError
from plant.hydro import force_coefficients
from plant.model import GliderModel
from plant.params import HtauvParams
from plant.validate import check_finite

TRIM_RESIDUAL_TOL = 1e-9
"""Largest accepted rate of the velocity, attitude and actuator states at a trim point."""

_VARIABLES = {"htauv": ("alpha", "zeta", "V", "d_p", "delta"),
              "slocum": ("alpha", "zeta", "V", "r_p1", "m_b")}
_ALPHA_SEEDS = (0.03, 0.06, 0.01, 0.1, 0.15)
_BALANCE_STATES = ("v1", "v3", "q")
"""States whose rates are the surge, heave and pitch balance of a steady glide."""
_PATH_STATES = ("x", "z")
"""States that move along a steady glide."""
_MIN_SPEED = 1e-3  # m/s: slower roots are the hovering solution V = 0, m_0 = 0


@dataclass(frozen=True)
class TrimPoint:
    """One steady glide.

    Attributes
    ----------
    x : numpy.ndarray
        State, shape (nx,), in the model's state order (SI units).
    u : numpy.ndarray
        Input holding the glide, shape (nu,).
    y : numpy.ndarray
        Outputs, shape (ny,).
    residual : float
        Largest absolute rate of the velocity, attitude and actuator states.
    climb : bool
        True for a climb (net buoyancy negative), False for a dive.
    """

    model: GliderModel
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    residual: float
    climb: bool

    def __getitem__(self, name: str) -> float:
        """A state, input or output by name, e.g. ``trim["alpha"]``."""
        m = self.model
        if name in m.output_names:
            return float(self.y[m.output_index(name)])
        if name in m.state_names:
            return float(self.x[m.state_index(name)])
        if name in m.input_names:
            return float(self.u[m.input_index(name)])
        raise KeyError(f"unknown signal '{name}'; expected one of: "
                       f"{', '.join(dict.fromkeys(m.output_names + m.state_names + m.input_names))}")

    def as_dict(self) -> dict[str, float]:
        """``{name: value}`` of every state, input and output (SI units), plus the residual."""
        m = self.model
        out = {n: float(v) for n, v in zip(m.state_names, self.x)}
        out.update({n: float(v) for n, v in zip(m.output_names, self.y)})
        out.update({n: float(v) for n, v in zip(m.input_names, self.u)})
        out["residual"] = self.residual
        out["climb"] = self.climb
        return out


def steady_glide(model: GliderModel, *, glide_angle: float | None = None, climb: bool = False,
                 speed: float | None = None, net_buoyancy: float | None = None,
                 piston: float | None = None, elevator: float | None = None,
                 slider: float | None = None, depth: float = 0.0) -> TrimPoint:
    """Solve for a steady glide with two of its quantities fixed.

    Parameters
    ----------
    model : GliderModel
    glide_angle : float, optional
        Magnitude of the glide angle ``|zeta|`` (rad), in (0, pi/2). Its sign follows ``climb``.
    climb : bool, default False
        Climb instead of dive (ignored for the sign of an explicit ``net_buoyancy``, which must
        agree with it).
    speed : float, optional
        Glide speed V (m/s), > 0.
    net_buoyancy : float, optional
        Net buoyancy m_0 (kg), positive while diving.
    piston : float, optional
        HTAUV only: piston displacement d_p (m). The same degree of freedom as ``net_buoyancy``.
    elevator : float, optional
        HTAUV only: elevator angle delta (rad). Defaults to 0 when only one other quantity is given.
    slider : float, optional
        Slocum only: sliding-mass position r_p1 (m).
    depth : float, default 0
        Depth of the returned state (m); it does not affect the glide.

    Returns
    -------
    TrimPoint

    Raises
    ------
    ParameterError
        If the combination of fixed quantities is not two, or a value is out of its domain.
    TrimError
        If no steady glide exists (the glide angle is shallower than the hydrodynamics allow,
        or the glide needs an actuator beyond its limit), or the root finder does not converge.
    """
    htauv = isinstance(model.params, HtauvParams)
    fixed: dict[str, float] = {}
    if glide_angle is not None:
        _check_range("glide_angle", glide_angle, 0.0, math.pi / 2, "rad")
        fixed["zeta"] = glide_angle if climb else -glide_angle
    if speed is not None:
        _check_range("speed", speed, 0.0, 20.0, "m/s")
        fixed["V"] = speed
    if piston is not None and not htauv:
        raise ParameterError("'piston' applies to the htauv kind; the slocum glider has 'slider' and "
                             "'net_buoyancy'")
    if slider is not None and htauv:
        raise ParameterError("'slider' applies to the slocum kind; the htauv has 'piston'")
    if elevator is not None and not htauv:
        raise ParameterError("'elevator' applies to the htauv kind; the slocum glider has no elevator")
    if net_buoyancy is not None and piston is not None:
        raise ParameterError("give 'net_buoyancy' or 'piston', not both: the piston sets the net buoyancy")
    if net_buoyancy is not None:
        check_finite("net_buoyancy", net_buoyancy)
        if net_buoyancy == 0.0:
            raise TrimError("no steady glide at zero net buoyancy: the vehicle hovers")
        if (net_buoyancy < 0) != climb:
            raise TrimError(f"net buoyancy {net_buoyancy!r} kg {'sinks' if net_buoyancy > 0 else 'rises'}: "
                            f"it cannot {'climb' if climb else 'dive'} (pass climb="
                            f"{net_buoyancy < 0})")
        if isinstance(model.params, HtauvParams):
            p = model.params
            fixed["d_p"] = (net_buoyancy - p.net_buoyancy_offset) / p.piston_buoyancy_gain
        else:
            fixed["m_b"] = net_buoyancy - model.params.net_buoyancy_offset
    if piston is not None:
        check_finite("piston", piston)
        fixed["d_p"] = piston
    if slider is not None:
        check_finite("slider", slider)
        fixed["r_p1"] = slider
    if elevator is not None:
        check_finite("elevator", elevator)
        fixed["delta"] = elevator
    if htauv and len(fixed) == 1 and "delta" not in fixed:
        fixed["delta"] = 0.0
    if len(fixed) != 2:
        choices = ("glide_angle, speed, net_buoyancy or piston, elevator" if htauv
                   else "glide_angle, speed, net_buoyancy, slider")
        raise ParameterError(f"a steady glide needs exactly 2 fixed quantities out of ({choices}); "
                             f"got {len(fixed)}: {', '.join(sorted(fixed)) or 'none'}")
    for name, (lo, hi) in model.actuator_state_bounds.items():
        if name in fixed and not lo <= fixed[name] <= hi:
            extra = f" (net buoyancy {net_buoyancy:.4g} kg)" if net_buoyancy is not None else ""
            raise TrimError(f"{_describe(model, name, fixed[name])}{extra} is beyond the {_LIMIT_NAMES[name]} "
                            f"limit [{_fmt(model, name, lo)}, {_fmt(model, name, hi)}]")
    if "zeta" in fixed:
        _check_glide_angle_feasible(model, fixed, climb)
    return _solve(model, fixed, climb, depth)


def _check_range(name: str, value: float, low: float, high: float, unit: str) -> None:
    check_finite(name, value)
    if not low < value < high:
        raise ParameterError(f"The '{name}' argument must be in ({low}, {high}) {unit}. Got {value!r} instead.")


_ALPHA_GRID = np.linspace(1e-4, 0.5, 2000)
"""Angles of attack (rad) over which the glide-angle bounds and the trim's first guesses are searched."""


def _drag_over_lift(model: GliderModel, delta: np.ndarray) -> np.ndarray:
    """``D/L`` of the hydrodynamics (:func:`plant.hydro.force_coefficients`) over :data:`_ALPHA_GRID`
    (rows) and the elevator angles ``delta`` (columns); inf where the lift is not positive."""
    CL, CD, _ = force_coefficients(_ALPHA_GRID[:, None], delta[None, :], 0.0, model.hydro_coefficients())
    CL, CD = np.broadcast_arrays(CL, CD)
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
    return float(np.arctan(_drag_over_lift(model, delta).min()))


def _check_glide_angle_feasible(model: GliderModel, fixed: dict[str, float], climb: bool) -> None:
    # The climb mirrors the dive (alpha, delta change sign), so one check serves both.
    elevator = fixed.get("delta")
    if elevator is not None and climb:
        elevator = -elevator
    zmin = min_glide_angle(model, elevator)
    if abs(fixed["zeta"]) < zmin:
        with_elev = "" if model.kind != "htauv" else (
            " at any elevator angle" if elevator is None
            else f" with the elevator at {math.degrees(fixed['delta']):.2f} deg")
        raise TrimError(f"no steady glide at a glide angle of {math.degrees(abs(fixed['zeta'])):.2f} deg: "
                        f"the shallowest the hydrodynamics allow{with_elev} is {math.degrees(zmin):.2f} deg "
                        f"(max L/D = {1 / math.tan(zmin):.2f}); feasible range {math.degrees(zmin):.2f}..90 deg")


@lru_cache(maxsize=64)
def _rootfinder(model: GliderModel, fixed_names: tuple[str, ...]) -> tuple[ca.Function, ca.Function]:
    """Root finder in the free trim variables with the fixed ones as parameters, and the
    map from the five trim variables to ``(x, u)``."""
    names = _VARIABLES[model.kind]
    w = ca.SX.sym("w", 5)
    W = dict(zip(names, (w[i] for i in range(5))))
    alpha, zeta, V = W["alpha"], W["zeta"], W["V"]
    x = ca.SX.zeros(model.nx)
    x[model.state_index("theta")] = zeta + alpha
    x[model.state_index("v1")] = V * ca.cos(alpha)
    x[model.state_index("v3")] = V * ca.sin(alpha)
    for name in model.actuator_state_bounds:  # the actuator positions are trim variables
        x[model.state_index(name)] = W[name]
    u = ca.SX.zeros(model.nu)
    if "delta_cmd" in model.input_names:  # the servo holds the elevator at its command
        u[model.input_index("delta_cmd")] = W["delta"]
    xu = ca.Function("trim_xu", [w], [x, u])
    xdot = model.f(x, u, model.p0)
    residual = ca.vertcat(*(xdot[model.state_index(n)] for n in _BALANCE_STATES))
    free = [n for n in names if n not in fixed_names]
    w_free = ca.vertcat(*(W[n] for n in free))
    w_fixed = ca.vertcat(*(W[n] for n in fixed_names))
    G = ca.Function("trim_residual", [w_free, w_fixed], [residual])
    solver = ca.rootfinder("trim", "newton", G, {"error_on_fail": False, "abstol": 1e-13,
                                                  "max_iter": 60, "print_iteration": False})
    return solver, xu


def _initial_guesses(model: GliderModel, fixed: dict[str, float], climb: bool) -> list[dict[str, float]]:
    """Starting points for Newton's method. In the wind frame a steady glide has ``D/L = tan|zeta|``,
    which gives alpha (the smallest such angle of the hydrodynamics on :data:`_ALPHA_GRID`), and the
    net buoyancy balances the resultant of lift and drag, which gives the speed."""
    sgn = -1.0 if climb else 1.0
    htauv = model.kind == "htauv"
    delta = sgn * fixed.get("delta", 0.0)  # the climb mirrors the dive: dive-sign elevator
    guesses = []
    alphas = list(_ALPHA_SEEDS)
    if "zeta" in fixed:
        ratio = _drag_over_lift(model, np.array([delta]))[:, 0]
        reach = np.flatnonzero(ratio <= math.tan(abs(fixed["zeta"])))
        if reach.size:
            alphas.insert(0, float(_ALPHA_GRID[reach[0]]))
    k = model.hydro_coefficients()
    for a in alphas:
        g = {"alpha": sgn * a, "zeta": -sgn * 0.4, "V": 0.5}
        if htauv:
            g.update(d_p=sgn * 0.5 * model.actuator_state_bounds["d_p"][1], delta=0.0)
        else:
            g.update(r_p1=sgn * 0.01, m_b=-model.params.net_buoyancy_offset + sgn * 0.05)
        g.update(fixed)
        if "zeta" in fixed and "V" not in fixed:
            # speed from |m_0| g = V^2 sqrt(CL^2 + CD^2), with |m_0| either fixed or a guess.
            m0 = abs(model.net_buoyancy(g["d_p"] if htauv else g["m_b"]))
            CL, CD, _ = force_coefficients(a, delta, 0.0, k)
            g["V"] = max(0.05, math.sqrt(max(m0, 1e-3) * model.params.environment.g / math.hypot(CL, CD)))
        guesses.append(g)
    return guesses


def _solve(model: GliderModel, fixed: dict[str, float], climb: bool, depth: float) -> TrimPoint:
    """Solve, check the actuator limits, and on failure explain which limit is in the way."""
    trim = _solve_unbounded(model, fixed, climb, depth)
    violated = _violated_limit(model, trim) if trim is not None else None
    if trim is not None and violated is None:
        return trim
    given = ", ".join(_describe(model, n, v) for n, v in fixed.items())
    what = f"no steady {'climb' if climb else 'dive'} with {given}"
    if violated is not None:
        name, value, lo, hi = violated
        reason = (f"it needs {name} = {_fmt(model, name, value)}, beyond the {_LIMIT_NAMES[name]} limit "
                  f"[{_fmt(model, name, lo)}, {_fmt(model, name, hi)}]")
    else:
        reason = "no glide within the actuator limits balances forces and moment there"
    boundary = _boundary(model, fixed, climb)
    if boundary:
        reason += "; " + boundary
    raise TrimError(f"{what}: {reason}")


def _solve_unbounded(model: GliderModel, fixed: dict[str, float], climb: bool,
                     depth: float) -> TrimPoint | None:
    """The forward-glide root of smallest |alpha|, ignoring actuator limits, or None."""
    names = _VARIABLES[model.kind]
    fixed_names = tuple(n for n in names if n in fixed)
    solver, xu = _rootfinder(model, fixed_names)
    free = [n for n in names if n not in fixed]
    w_fixed = np.array([fixed[n] for n in fixed_names])
    sgn = -1.0 if climb else 1.0
    attitude = [model.state_index(n) for n in ("theta", *_BALANCE_STATES)]
    steady = [i for i, n in enumerate(model.state_names) if n not in _PATH_STATES]
    best: TrimPoint | None = None
    for guess in _initial_guesses(model, fixed, climb):
        sol = np.asarray(solver(np.array([guess[n] for n in free]), w_fixed)).ravel()
        if not solver.stats().get("success", False) or not np.all(np.isfinite(sol)):
            continue
        values = dict(zip(free, sol))
        values.update(fixed)
        # Reject roots on the wrong branch: hovering, backwards flight, lift of the wrong sign.
        if values["V"] < _MIN_SPEED or sgn * values["alpha"] <= 0 or sgn * values["zeta"] >= 0:
            continue
        if abs(values["alpha"]) > math.pi / 4 or (model.kind == "htauv" and abs(values["delta"]) > math.pi / 2):
            continue
        w = np.array([values[n] for n in names])
        x, u = (np.asarray(v).ravel() for v in xu(w))
        x[model.state_index("z")] = depth
        xdot = model.rhs(x, u)
        # Beyond a stroke end the end stop moves the actuator, so judge the root by the
        # attitude and velocity rates alone; the limit check reports such a root.
        if np.max(np.abs(xdot[attitude])) > TRIM_RESIDUAL_TOL:
            continue
        trim = TrimPoint(model, x, u, model.output(x, u), float(np.max(np.abs(xdot[steady]))), climb)
        if (best is None or abs(values["alpha"]) < abs(best["alpha"])):
            best = trim
    return best


def _boundary(model: GliderModel, fixed: dict[str, float], climb: bool) -> str:
    """What the request reaches at the actuator limits: pin each free actuator at each of its
    limits, free one of the requested quantities instead, and report the reachable value."""
    release = "zeta" if "zeta" in fixed else ("V" if "V" in fixed else None)
    if release is None:
        return ""
    kept = {n: v for n, v in fixed.items() if n != release}
    sgn = -1.0 if climb else 1.0
    found = []
    for name, (lo, hi) in model.actuator_state_bounds.items():
        if name in fixed:
            continue
        for limit in (lo, hi):
            trial = dict(kept, **{name: limit})
            trim = _solve_unbounded(model, trial, climb, 0.0)
            if trim is None or _violated_limit(model, trim) is not None:
                continue
            reached = trim["zeta"] if release == "zeta" else trim["V"]
            found.append((abs(reached - fixed[release]), name, limit, reached))
    if not found:
        return "no steady glide exists for these values within the actuator limits"
    _, name, limit, reached = min(found)
    label = "glide angle" if release == "zeta" else "speed"
    value = (f"{math.degrees(abs(reached)):.2f} deg" if release == "zeta" else f"{reached:.4g} m/s")
    text = (f"at the {_LIMIT_NAMES[name]} limit ({_describe(model, name, limit)}) the {label} is {value}")
    if release == "zeta":
        # min_glide_angle works in dive signs; the climb mirrors the elevator angle.
        delta = fixed.get("delta")
        zmin = math.degrees(min_glide_angle(model, None if delta is None else sgn * delta))
        text += f"; feasible glide angles lie between {zmin:.2f} deg and {math.degrees(abs(reached)):.2f} deg"
    return text


def _violated_limit(model: GliderModel, trim: TrimPoint) -> tuple[str, float, float, float] | None:
    for name, (lo, hi) in model.actuator_state_bounds.items():
        value = trim[name]
        if not lo - 1e-12 <= value <= hi + 1e-12:
            return name, value, lo, hi
    return None


def _fmt(model: GliderModel, name: str, value: float) -> str:
    if name == "zeta":
        return f"{math.degrees(abs(value)):.4g} deg"
    if name in ("alpha", "delta"):
        return f"{math.degrees(value):.4g} deg"
    unit = {"V": "m/s"}.get(name) or model.states[model.state_index(name)].unit
    return f"{value:.4g} {unit}"


def _describe(model: GliderModel, name: str, value: float) -> str:
    label = {"zeta": "glide angle", "V": "speed", "d_p": "piston d_p", "delta": "elevator",
             "r_p1": "sliding mass r_p1", "m_b": "ballast m_b"}[name]
    return f"{label} {_fmt(model, name, value)}"


_LIMIT_NAMES = {"d_p": "piston stroke", "delta": "elevator angle", "r_p1": "sliding-mass travel",
                "m_b": "ballast capacity"}
