"""The vehicles, one entry each: what a kind of vehicle is made of and what it can do.

This is the one place that lists the vehicles (:data:`VEHICLES`, keyed by the ``kind`` of a parameter
file). The rest of the toolkit never asks a vehicle's kind: it asks its entry (:func:`vehicle_of`) or
the model (:class:`plant.model.GliderModel`: ``has_elevator``, ``has_thruster``, ``buoyancy_state``,
...) for a capability. Adding a vehicle is one :class:`Vehicle` here, its parameter class
(:mod:`plant.params.sections`), its signal tables (:mod:`plant.signals`), its mechanism's equations
(:mod:`plant.mechanisms`) and its preset file.

Sections a vehicle has not are ``None`` on its parameter set (the slocum's ``piston``, ``elevator``
and ``thruster``; a vehicle's ``thruster`` also when its file has no ``[thruster]`` table).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca

from plant.errors import ParameterError
from plant.mechanisms import Mechanism, piston_and_elevator, slider_and_pump
from plant.params.sections import (
    Ballast,
    Body,
    Elevator,
    Energy,
    Environment,
    HtauvParams,
    Hydrodynamics,
    Params,
    Piston,
    SlidingMass,
    SlocumParams,
    Thruster,
)
from plant.signals import (
    HTAUV_INPUTS,
    HTAUV_OUTPUTS,
    HTAUV_STATES,
    POSITION,
    RATE,
    SLOCUM_INPUTS,
    SLOCUM_OUTPUTS,
    SLOCUM_STATES,
    Actuator,
    Signal,
    vehicle_signals,
)

Panel = tuple[str, str, float]
"""One panel of the standard figure: output name, axis label, scale from SI to the plotted unit."""

_DEG = math.degrees(1.0)
_MOTION_PANELS: tuple[Panel, ...] = (("z", "depth [m]", 1.0), ("theta", "pitch [deg]", _DEG),
                                     ("V", "glide speed [m/s]", 1.0), ("alpha", "angle of attack [deg]", _DEG))


@dataclass(frozen=True)
class Vehicle:
    """What one kind of vehicle is made of and can do (SI units, names as in :mod:`plant.signals`).

    Attributes
    ----------
    kind : str
        The ``kind`` key of its parameter files; its preset has the same name.
    params_class : type
        Its frozen parameter dataclass.
    sections : mapping of str to type
        Its parameter sections (the TOML tables), in file order.
    signals : tuple of (states, inputs, outputs)
        The signals of its glider core, each a tuple of :class:`~plant.signals.Signal`; thrusters and
        energy accumulators are added by :func:`plant.signals.vehicle_signals`.
    buoyancy_state, buoyancy_input : str
        The actuator state that sets the net buoyancy and the input that drives it.
    pitch_state : str
        The actuator state that trims the pitch of a glide.
    pitch_actuator : str
        That actuator in words, as labels say it.
    glide_knobs : mapping of str to str
        The actuator arguments of :func:`plant.trim.steady_glide` the vehicle takes, each with the state
        it fixes, in the order they are checked and fixed.
    plot_panels : tuple of (str, str, float)
        The six panels of its standard figure (:func:`plant.plotting.plot_runs`).
    actuators : callable
        ``actuators(params) -> tuple of Actuator``: the actuators of its glider core, in input order
        (the thrusters, when the parameter set has them, follow).
    mechanism : callable
        ``mechanism(x, u, P) -> Mechanism``: its internal coordinates as CasADi expressions.
    glide_guess : callable
        ``glide_guess(params, travel, sign) -> dict``: starting values of its actuator states for the glide
        trim's Newton iterations, from the travel limits by state and the sign (+1 diving, -1 climbing).
    """

    kind: str
    params_class: type
    sections: Mapping[str, type]
    signals: tuple[tuple[Signal, ...], tuple[Signal, ...], tuple[Signal, ...]]
    buoyancy_state: str
    buoyancy_input: str
    pitch_state: str
    pitch_actuator: str
    glide_knobs: Mapping[str, str]
    plot_panels: tuple[Panel, ...]
    actuators: Callable[[Any], tuple[Actuator, ...]]
    mechanism: Callable[[ca.SX, ca.SX, Mapping[str, ca.SX]], Mechanism]
    glide_guess: Callable[[Any, Mapping[str, tuple[float, float]], float], dict[str, float]]

    @property
    def has_elevator(self) -> bool:
        """Whether the vehicle has an elevator (an ``elevator`` section, a state ``delta``)."""
        return "elevator" in self.sections

    @property
    def may_have_thrusters(self) -> bool:
        """Whether its parameter sets may have thrusters (a ``thruster`` section)."""
        return "thruster" in self.sections

    def glide_knob(self, state: str) -> str | None:
        """The :func:`plant.trim.steady_glide` argument that fixes an actuator state, or None."""
        return next((arg for arg, fixed in self.glide_knobs.items() if fixed == state), None)


def _htauv_actuators(p: HtauvParams) -> tuple[Actuator, ...]:
    e, pis = p.elevator, p.piston
    return (Actuator("delta_cmd", "delta", POSITION, -e.max_angle, e.max_angle, (-e.max_angle, e.max_angle),
                     e.max_rate),
            Actuator("piston_speed_cmd", "d_p", RATE, -pis.max_speed, pis.max_speed, (pis.stroke_min, pis.stroke_max)))


def _slocum_actuators(p: SlocumParams) -> tuple[Actuator, ...]:
    s, b = p.sliding_mass, p.ballast
    return (Actuator("slider_speed_cmd", "r_p1", RATE, -s.max_speed, s.max_speed, (s.position_min, s.position_max)),
            Actuator("ballast_rate_cmd", "m_b", RATE, -b.max_rate, b.max_rate, (b.mass_min, b.mass_max)))


def _htauv_glide_guess(p: HtauvParams, travel: Mapping[str, tuple[float, float]], sign: float) -> dict[str, float]:
    return {"d_p": sign * 0.5 * travel["d_p"][1], "delta": 0.0}


def _slocum_glide_guess(p: SlocumParams, travel: Mapping[str, tuple[float, float]], sign: float) -> dict[str, float]:
    return {"r_p1": sign * 0.01, "m_b": -p.net_buoyancy_offset + sign * 0.05}


_COMMON = {"environment": Environment, "body": Body, "hydrodynamics": Hydrodynamics}

VEHICLES: dict[str, Vehicle] = {v.kind: v for v in (
    Vehicle("htauv", HtauvParams, {**_COMMON, "piston": Piston, "elevator": Elevator, "thruster": Thruster,
                                   "energy": Energy},
            (HTAUV_STATES, HTAUV_INPUTS, HTAUV_OUTPUTS), buoyancy_state="d_p", buoyancy_input="piston_speed_cmd",
            pitch_state="delta", pitch_actuator="elevator", glide_knobs={"piston": "d_p", "elevator": "delta"},
            plot_panels=_MOTION_PANELS + (("delta", "elevator [deg]", _DEG), ("d_p", "piston d_p [mm]", 1000.0)),
            actuators=_htauv_actuators, mechanism=piston_and_elevator, glide_guess=_htauv_glide_guess),
    Vehicle("slocum", SlocumParams, {**_COMMON, "sliding_mass": SlidingMass, "ballast": Ballast, "energy": Energy},
            (SLOCUM_STATES, SLOCUM_INPUTS, SLOCUM_OUTPUTS), buoyancy_state="m_b", buoyancy_input="ballast_rate_cmd",
            pitch_state="r_p1", pitch_actuator="sliding mass", glide_knobs={"slider": "r_p1"},
            plot_panels=_MOTION_PANELS + (("r_p1", "sliding mass r_p1 [cm]", 100.0),
                                          ("m_0", "net buoyancy m_0 [kg]", 1.0)),
            actuators=_slocum_actuators, mechanism=slider_and_pump, glide_guess=_slocum_glide_guess),
)}
"""The vehicles by kind."""

KINDS: tuple[str, ...] = tuple(VEHICLES)
"""The vehicle kinds (the ``kind`` key of a parameter file)."""


def vehicle(kind: Any) -> Vehicle:
    """The vehicle of a ``kind`` key; ParameterError listing the kinds if there is none."""
    if not isinstance(kind, str) or kind not in VEHICLES:
        raise ParameterError(f"The 'kind' key must be one of {sorted(VEHICLES)}. Got {kind!r} instead.")
    return VEHICLES[kind]


def vehicle_of(params: Params) -> Vehicle:
    """The vehicle of a parameter set; ParameterError if ``params`` is no vehicle's parameter set."""
    for v in VEHICLES.values():
        if isinstance(params, v.params_class):
            return v
    names = " or ".join(v.params_class.__name__ for v in VEHICLES.values())
    raise ParameterError(f"params must be {names}, got {type(params).__name__}")


def present_sections(params: Params) -> list[str]:
    """The sections of a parameter set that it holds (a vehicle without thrusters has no ``thruster``)."""
    return [sec for sec in vehicle_of(params).sections if getattr(params, sec) is not None]


def elevator_drag_form(params: Params) -> str:
    """The elevator drag's form, ``"abs"`` or ``"square"`` (``"abs"`` without an elevator)."""
    return params.elevator.drag_form if params.elevator is not None else "abs"


def known_signals(role: str) -> dict[str, Signal]:
    """Every state, input or output (``role`` = ``"states"``, ``"inputs"`` or ``"outputs"``) of any
    vehicle, by name: what a settings file may name before the model is known."""
    position = {"states": 0, "inputs": 1, "outputs": 2}[role]
    out: dict[str, Signal] = {}
    for v in VEHICLES.values():
        for sig in vehicle_signals(v.signals, thruster=True)[position]:
            out.setdefault(sig.name, sig)
    return out
