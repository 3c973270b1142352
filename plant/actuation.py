"""The actuators of a vehicle model: its inputs, the states they drive, their limits, and the
neutral state at rest (a mixin of :class:`plant.model.GliderModel`, which supplies the parameters,
the names and the compiled functions used here)."""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from plant.params import Params, Vehicle
from plant.signals import POSITION, Actuator, ModelNames


class Actuation(ModelNames):
    """Actuator tables, capabilities and buoyancy of a model with ``params``, its ``vehicle``, ``p0``, its
    signal names and the compiled ``net_buoyancy_function`` and ``mass_moment``."""

    params: Params
    vehicle: Vehicle
    p0: np.ndarray
    net_buoyancy_function: ca.Function
    mass_moment: ca.Function

    def _p(self, p: np.ndarray | None) -> np.ndarray:
        return self.p0 if p is None else np.asarray(p, dtype=float).ravel()

    @functools.cached_property
    def actuators(self) -> tuple[Actuator, ...]:
        """The actuators in input order: each input, the state it drives and their limits (the vehicle's own,
        then the thrusters if the parameter set has them)."""
        glider = self.vehicle.actuators(self.params)
        t = self.params.thruster
        if t is None:
            return glider
        return glider + (Actuator("thrust_cmd", "thrust", POSITION, t.min_thrust, t.max_thrust,
                                  (t.min_thrust, t.max_thrust), t.max_rate),)

    def actuator(self, name: str) -> Actuator:
        """The actuator of an input or actuator state by name; ``KeyError`` listing them if unknown."""
        for a in self.actuators:
            if name in (a.input, a.state):
                return a
        raise KeyError(f"unknown actuator '{name}'; expected one of: "
                       f"{', '.join(n for a in self.actuators for n in (a.input, a.state))}")

    @property
    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper limits of the inputs, each shape (nu,)."""
        return (np.array([a.low for a in self.actuators]), np.array([a.high for a in self.actuators]))

    @property
    def actuator_state_bounds(self) -> dict[str, tuple[float, float]]:
        """Travel limits of the actuator states, by state name, in state order."""
        return {a.state: a.travel for a in sorted(self.actuators, key=lambda a: self.state_index(a.state))}

    @property
    def glide_actuator_bounds(self) -> dict[str, tuple[float, float]]:
        """Travel limits of the actuator states a glide trims (the thrust, if any, is zero in a glide)."""
        return {name: lim for name, lim in self.actuator_state_bounds.items() if name != "thrust"}

    @property
    def has_thruster(self) -> bool:
        """Whether the vehicle has thrusters (an input ``thrust_cmd`` and a state ``thrust``): its parameter set
        has a ``thruster`` section."""
        return self.params.thruster is not None

    @property
    def has_elevator(self) -> bool:
        """Whether the vehicle has an elevator (an input ``delta_cmd`` and a state ``delta``)."""
        return self.params.elevator is not None

    @property
    def has_piston(self) -> bool:
        """Whether the vehicle's buoyancy engine is a piston (a state ``d_p`` that sets the ballast and moves the
        piston mass, an input ``piston_speed_cmd``)."""
        return self.params.piston is not None

    @property
    def buoyancy_state(self) -> str:
        """The actuator state that sets the net buoyancy (``d_p`` of the htauv, ``m_b`` of the Slocum)."""
        return self.vehicle.buoyancy_state

    @property
    def buoyancy_input(self) -> str:
        """The input that drives the buoyancy actuator (``piston_speed_cmd`` of the htauv, ``ballast_rate_cmd``
        of the Slocum)."""
        return self.vehicle.buoyancy_input

    @property
    def pitch_state(self) -> str:
        """The actuator state that trims the pitch of a glide (``delta`` of the htauv, ``r_p1`` of the Slocum)."""
        return self.vehicle.pitch_state

    def net_buoyancy(self, actuator: float, depth: float = 0.0, p: np.ndarray | None = None) -> float:
        """Net buoyancy m_0 (kg) at a piston displacement (HTAUV) or ballast mass (Slocum) and a depth (m)."""
        return float(self.net_buoyancy_function(actuator, depth, self._p(p)))

    def buoyancy_actuator(self, net_buoyancy: float, depth: float = 0.0, p: np.ndarray | None = None) -> float:
        """The piston displacement (HTAUV) or ballast mass (Slocum) that gives ``net_buoyancy`` (kg) at ``depth``
        (the inverse of :meth:`net_buoyancy`, which is affine in the actuator)."""
        at0 = self.net_buoyancy(0.0, depth, p)
        return (net_buoyancy - at0) / (self.net_buoyancy(1.0, depth, p) - at0)

    def rest_state(self, depth: float = 0.0) -> np.ndarray:
        """At rest and neutral at ``depth``: zero velocity, the buoyancy actuator where ``m_0 = 0``, the other
        actuators at zero, and the pitch at which gravity's moment vanishes; shape (nx,)."""
        x0 = np.zeros(self.nx)
        x0[self.state_index("z")] = depth
        lo, hi = self.actuator_state_bounds[self.buoyancy_state]
        x0[self.state_index(self.buoyancy_state)] = min(max(self.buoyancy_actuator(0.0, depth), lo), hi)
        m1, m3 = (float(v) for v in self.mass_moment(x0, self.p0))
        x0[self.state_index("theta")] = math.atan2(-m1, m3) if m1 or m3 else 0.0
        return x0

