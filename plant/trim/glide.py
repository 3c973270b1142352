"""The public trim of a steady glide: :func:`steady_glide` with any two quantities fixed."""

from __future__ import annotations

import math

from plant.errors import ParameterError, TrimError
from plant.model import GliderModel
from plant.params import VEHICLES, Vehicle
from plant.trim.explain import LIMIT_NAMES, boundary, describe, fmt, reach
from plant.trim.point import TrimPoint
from plant.trim.scale import check_trim_depth, naming_extremes
from plant.trim.solve import min_glide_angle, solve_unbounded, violated_limit
from plant.validate import check_finite


@naming_extremes
def steady_glide(model: GliderModel, *, glide_angle: float | None = None, climb: bool = False,
                 pitch: float | None = None, speed: float | None = None, net_buoyancy: float | None = None,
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
    pitch : float, optional
        Pitch angle theta (rad, positive nose-up), in (-pi/2, pi/2): what gliders log.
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
        Depth of the glide (m): the net buoyancy (and, in the 'coefficients' hydrodynamic form, the
        forces) follow the water column there; in a uniform column it does not affect the glide.

    Returns
    -------
    TrimPoint

    Raises
    ------
    ParameterError
        If the combination of fixed quantities is not two (any two of glide angle, pitch, speed, net
        buoyancy or piston, elevator or slider), or a value is out of its domain; if the water column
        is not physical down to ``depth``; if the glide fails with parameters of a magnitude no vehicle
        has (:mod:`plant.trim.scale`), naming them.
    TrimError
        If no steady glide exists (the glide angle is shallower than the hydrodynamics allow,
        or the glide needs an actuator beyond its limit), or the root finder does not converge.
    """
    check_trim_depth(model, check_finite("depth", depth))
    vehicle = model.vehicle
    knobs = {"piston": piston, "slider": slider, "elevator": elevator}  # in the order checked and fixed
    fixed: dict[str, float] = {}
    if glide_angle is not None:
        _check_range("glide_angle", glide_angle, 0.0, math.pi / 2, "rad")
        fixed["zeta"] = glide_angle if climb else -glide_angle
    if pitch is not None:
        _check_range("pitch", pitch, -math.pi / 2, math.pi / 2, "rad")
        fixed["theta"] = pitch
    if speed is not None:
        _check_range("speed", speed, 0.0, 20.0, "m/s")
        fixed["V"] = speed
    for arg, value in knobs.items():
        if value is not None and arg not in vehicle.glide_knobs:
            raise ParameterError(_foreign_knob(model, arg))
    buoyancy_knob = vehicle.glide_knob(model.buoyancy_state)
    if net_buoyancy is not None and buoyancy_knob is not None and knobs[buoyancy_knob] is not None:
        raise ParameterError(f"give 'net_buoyancy' or '{buoyancy_knob}', not both: the {buoyancy_knob} sets the "
                             "net buoyancy")
    if net_buoyancy is not None:
        check_finite("net_buoyancy", net_buoyancy)
        if net_buoyancy == 0.0:
            raise TrimError("no steady glide at zero net buoyancy: the vehicle hovers")
        if (net_buoyancy < 0) != climb:
            raise TrimError(f"net buoyancy {net_buoyancy!r} kg {'sinks' if net_buoyancy > 0 else 'rises'}: "
                            f"it cannot {'climb' if climb else 'dive'} (pass climb="
                            f"{net_buoyancy < 0})")
        fixed[model.buoyancy_state] = model.buoyancy_actuator(net_buoyancy, check_finite("depth", depth))
    for arg, value in knobs.items():
        if value is not None:
            check_finite(arg, value)
            fixed[vehicle.glide_knobs[arg]] = value
    if not model.has_elevator and "theta" in fixed and "zeta" in fixed:
        raise ParameterError("'pitch' and 'glide_angle' together fix the angle of attack, and without an "
                             "elevator the glide angle alone sets it: give either with speed, net_buoyancy or "
                             f"{', '.join(vehicle.glide_knobs)}")
    if model.has_elevator and len(fixed) == 1 and "delta" not in fixed:
        fixed["delta"] = 0.0
    if len(fixed) != 2:
        raise ParameterError(f"a steady glide needs exactly 2 fixed quantities out of ({_choices(vehicle)}); "
                             f"got {len(fixed)}: {', '.join(sorted(fixed)) or 'none'}")
    for name, (lo, hi) in model.actuator_state_bounds.items():
        if name in fixed and not lo <= fixed[name] <= hi:
            extra = f" (net buoyancy {net_buoyancy:.4g} kg)" if net_buoyancy is not None else ""
            raise TrimError(f"{describe(model, name, fixed[name])}{extra} is beyond the {LIMIT_NAMES[name]} "
                            f"limit [{fmt(model, name, lo)}, {fmt(model, name, hi)}]")
    if "zeta" in fixed:
        _check_glide_angle_feasible(model, fixed, climb)
    return _solve(model, fixed, climb, check_finite("depth", depth))


def _foreign_knob(model: GliderModel, arg: str) -> str:
    """The message for an actuator argument of another vehicle: who takes it, and what this one takes."""
    owners = " and ".join(v.kind for v in VEHICLES.values() if arg in v.glide_knobs)
    own = [f"'{a}'" for a in model.vehicle.glide_knobs] + ["'net_buoyancy'"]
    return (f"'{arg}' applies to the {owners} kind; the {model.kind} vehicle has no {arg}: it takes "
            f"{', '.join(own[:-1])} and {own[-1]}")


def _choices(vehicle: Vehicle) -> str:
    """The quantities a glide of ``vehicle`` may fix, the argument that is its buoyancy actuator beside the
    net buoyancy it sets."""
    buoyancy_knob = vehicle.glide_knob(vehicle.buoyancy_state)
    others = [a for a in vehicle.glide_knobs if a != buoyancy_knob]
    return ", ".join(["glide_angle", "pitch", "speed",
                      "net_buoyancy" + (f" or {buoyancy_knob}" if buoyancy_knob else ""), *others])


def _check_range(name: str, value: float, low: float, high: float, unit: str) -> None:
    check_finite(name, value)
    if not low < value < high:
        raise ParameterError(f"The '{name}' argument must be in ({low}, {high}) {unit}. Got {value!r} instead.")


def _check_glide_angle_feasible(model: GliderModel, fixed: dict[str, float], climb: bool) -> None:
    # The climb mirrors the dive (alpha, delta change sign), so one check serves both.
    elevator = fixed.get("delta")
    if elevator is not None and climb:
        elevator = -elevator
    zmin = min_glide_angle(model, elevator)
    if abs(fixed["zeta"]) < zmin:
        with_elev = "" if not model.has_elevator else (
            " at any elevator angle" if elevator is None
            else f" with the elevator at {math.degrees(fixed['delta']):.2f} deg")
        within = reach(model, fixed, climb, 0.0)
        feasible = within.span() if within is not None else "no steady glide exists within the actuator limits"
        raise TrimError(f"no steady glide at a glide angle of {math.degrees(abs(fixed['zeta'])):.2f} deg: "
                        f"the shallowest the hydrodynamics allow{with_elev} is {math.degrees(zmin):.2f} deg "
                        f"(max L/D = {1 / math.tan(zmin):.2f}); {feasible}")


def _solve(model: GliderModel, fixed: dict[str, float], climb: bool, depth: float) -> TrimPoint:
    """Solve, check the actuator limits, and on failure explain which limit is in the way."""
    trim = solve_unbounded(model, fixed, climb, depth)
    violated = violated_limit(model, trim) if trim is not None else None
    if trim is not None and violated is None:
        return trim
    given = ", ".join(describe(model, n, v) for n, v in fixed.items())
    what = f"no steady {'climb' if climb else 'dive'} with {given}"
    if violated is not None:
        name, value, lo, hi = violated
        reason = (f"it needs {name} = {fmt(model, name, value)}, beyond the {LIMIT_NAMES[name]} limit "
                  f"[{fmt(model, name, lo)}, {fmt(model, name, hi)}]")
    else:
        reason = "no glide within the actuator limits balances forces and moment there"
    reachable = boundary(model, fixed, climb, depth)
    if reachable:
        reason += "; " + reachable
    raise TrimError(f"{what}: {reason}")
