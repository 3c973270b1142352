"""The internal mechanisms of the vehicles, as CasADi expressions: how their actuator states move the
moving mass and the ballast water, and how the actuators follow their inputs.

Each vehicle's entry (:mod:`plant.params.vehicles`) names its mechanism; :class:`plant.model.GliderModel`
builds the rest of the equations (kinetic energy, hydrodynamics, power) from what it returns.

* :func:`piston_and_elevator` (htauv): the piston displacement ``d_p`` both moves the piston mass
  (``r_p1 = rest_position_x + d_p``) and takes in water (``m_b = rho * 2 pi r^2 * d_p``, at
  ``(piston.water_x, piston.water_z)``); the elevator follows its command through a first-order servo.
* :func:`slider_and_pump` (slocum): the sliding mass ``r_p1`` and the ballast ``m_b`` (at the CB) are
  states of their own, each driven at a commanded rate.

Rate-driven actuators take a speed command, clipped to the speed limit and faded out over the last
:data:`END_STOP_TIME_CONSTANT` seconds of travel before a stroke end (``min(v, (hi - s)/tau)``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import casadi as ca

from plant.propulsion import servo_rate

END_STOP_TIME_CONSTANT = 1.0
"""Time (s) over which a speed command fades out before a stroke end."""


class Mechanism(NamedTuple):
    """The internal coordinates of a vehicle and their rates, as expressions of ``(x, u, p)``.

    Attributes
    ----------
    r_p1, r_p1_dot : casadi.SX
        Moving-mass x position (m) and its speed (m/s).
    m_b, m_b_dot : casadi.SX
        Ballast water mass (kg) and its rate (kg/s).
    r_w1, r_w3 : casadi.SX
        Position of the ballast water's centroid (m).
    accel : casadi.SX
        The moving mass's acceleration along the actuator motion (m/s^2).
    delta : casadi.SX
        Elevator angle (rad); 0 without an elevator.
    actuator_rates : list of casadi.SX
        Time derivatives of the actuator states, in state order (thrusters excluded).
    buoyancy_actuator : casadi.SX
        The actuator state that sets the net buoyancy.
    """

    r_p1: ca.SX
    r_p1_dot: ca.SX
    m_b: ca.SX
    m_b_dot: ca.SX
    r_w1: ca.SX
    r_w3: ca.SX
    accel: ca.SX
    delta: ca.SX
    actuator_rates: list[ca.SX]
    buoyancy_actuator: ca.SX


def gated_speed(cmd: ca.SX, pos: ca.SX, lo: ca.SX, hi: ca.SX, vmax: ca.SX) -> ca.SX:
    """Speed command clipped to ``vmax`` and faded out before the stroke ends ``lo``/``hi``."""
    v = ca.fmin(ca.fmax(cmd, -vmax), vmax)
    return ca.fmax(ca.fmin(v, (hi - pos) / END_STOP_TIME_CONSTANT), (lo - pos) / END_STOP_TIME_CONSTANT)


def piston_and_elevator(x: ca.SX, u: ca.SX, P: Mapping[str, ca.SX]) -> Mechanism:
    """The htauv: states ``x[6] = d_p``, ``x[7] = delta``; inputs ``u[0] = delta_cmd``,
    ``u[1] = piston_speed_cmd``; ``P``: the parameters by ``"section.key"``."""
    d_p, delta = x[6], x[7]
    area = 2.0 * ca.pi * P["piston.radius"] ** 2
    speed = gated_speed(u[1], d_p, P["piston.stroke_min"], P["piston.stroke_max"], P["piston.max_speed"])
    r_p1 = P["piston.rest_position_x"] + d_p
    m_b = P["environment.rho"] * area * d_p  # trapped water: the density it was taken in with
    m_b_dot = P["environment.rho"] * area * speed
    accel = ca.jacobian(speed, d_p) * speed
    max_angle = P["elevator.max_angle"]
    delta_dot = servo_rate(delta, u[0], -max_angle, max_angle, P["elevator.time_constant"], P["elevator.max_rate"])
    return Mechanism(r_p1=r_p1, r_p1_dot=speed, m_b=m_b, m_b_dot=m_b_dot,
                     r_w1=P["piston.water_x"], r_w3=P["piston.water_z"], accel=accel, delta=delta,
                     actuator_rates=[speed, delta_dot], buoyancy_actuator=d_p)


def slider_and_pump(x: ca.SX, u: ca.SX, P: Mapping[str, ca.SX]) -> Mechanism:
    """The slocum: states ``x[6] = r_p1``, ``x[7] = m_b``; inputs ``u[0] = slider_speed_cmd``,
    ``u[1] = ballast_rate_cmd``; no elevator; ``P``: the parameters by ``"section.key"``."""
    r_p1, m_b = x[6], x[7]
    r_p1_dot = gated_speed(u[0], r_p1, P["sliding_mass.position_min"], P["sliding_mass.position_max"],
                           P["sliding_mass.max_speed"])
    m_b_dot = gated_speed(u[1], m_b, P["ballast.mass_min"], P["ballast.mass_max"], P["ballast.max_rate"])
    return Mechanism(
        r_p1=r_p1, r_p1_dot=r_p1_dot, m_b=m_b, m_b_dot=m_b_dot, r_w1=ca.SX(0), r_w3=ca.SX(0),
        accel=ca.jacobian(r_p1_dot, r_p1) * r_p1_dot, delta=ca.SX(0),
        actuator_rates=[r_p1_dot, m_b_dot], buoyancy_actuator=m_b)
