"""Thrusters and the electric power of the vehicle, as CasADi expressions of the model's symbols.

Thrust
------
The two thrusters (one per hull, synchronised) give one surge force ``T`` along body x, acting
``thruster.z`` below the centre of buoyancy: a pitch moment ``z * T`` (nose-up for a thrust line
below the CB). ``T`` follows its command, clipped to ``[min_thrust, max_thrust]``, with a
first-order lag whose rate is clipped to ``max_rate`` -- the same servo law as the elevator's.

Power
-----
* Thrusters: momentum theory of the two disks of total area ``A`` advancing at the surge speed
  through the water ``v1``: the ideal power is ``|T| (|v1|/2 + sqrt(v1^2/4 + |T| / (2 rho A)))``
  (thrust times the flow speed through the disk), over ``eta = thruster.efficiency``. The ideal power
  holds the induced loss (the ideal efficiency ``|T v1|`` over it, ``2 / (1 + sqrt(1 + T / (rho A v1^2 / 2)))``),
  so ``eta`` holds only what momentum theory leaves out: motor and drive times the blades' profile and
  swirl losses (an open-water propeller efficiency, which already contains the induced loss, over the
  ideal efficiency). Each loss counts once.
* Buoyancy engine: pumping water out against the gauge pressure ``p(z)`` at the volume rate ``Q``
  takes ``p Q / eta_pump``; taking water in costs nothing (the sea pushes the piston).
* Hotel load: constant.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca


def servo_rate(state: Any, command: Any, low: Any, high: Any, time_constant: Any, max_rate: Any) -> Any:
    """Rate of a first-order servo: ``(clip(command, low, high) - state) / tau``, clipped to ``max_rate``."""
    target = ca.fmin(ca.fmax(command, low), high)
    return ca.fmin(ca.fmax((target - state) / time_constant, -max_rate), max_rate)


def thrust_rate(thrust: Any, command: Any, P: Mapping[str, Any]) -> Any:
    """``d thrust / dt`` (N/s) of the thrusters following ``command`` (N); ``P``: parameters by name."""
    return servo_rate(thrust, command, P["thruster.min_thrust"], P["thruster.max_thrust"],
                      P["thruster.time_constant"], P["thruster.max_rate"])


def propulsion_power(thrust: Any, v1: Any, rho: Any, P: Mapping[str, Any]) -> Any:
    """Electric power (W) of the thrusters giving ``thrust`` (N) at surge speed ``v1`` (m/s) in water of
    density ``rho`` (kg/m^3); zero, with a zero derivative, when the thrust is zero."""
    magnitude = ca.fabs(thrust)
    induced = ca.sqrt(v1 ** 2 / 4 + magnitude / (2 * rho * P["thruster.disk_area"]))
    ideal = magnitude * (ca.fabs(v1) / 2 + induced)
    return ca.if_else(magnitude > 0, ideal / P["thruster.efficiency"], 0.0)


def pumping_power(volume_rate_in: Any, pressure: Any, P: Mapping[str, Any]) -> Any:
    """Electric power (W) of the buoyancy engine taking in ``volume_rate_in`` (m^3/s, negative pumps out)
    at gauge pressure ``pressure`` (Pa)."""
    # fmax(0, .) rather than fmax(., 0): at rest the power is +0, never -0 (as printed)
    return ca.fmax(0.0, -volume_rate_in) * ca.fmax(0.0, pressure) / P["energy.pump_efficiency"]
