"""The hybrid trade-off: energy per kilometre of gliding against propelled level flight.

Gliding spends energy only on the buoyancy engine (pumping water out at the deep turns), but covers
ground slowly; the thrusters cost power all the time, but fly faster. The hotel load is paid per
second, so per kilometre it favours the faster mode::

    glide:  e_g(H) = E_b / d_g + H t_g        level:  e_l(H) = P_T / V + H / V

with ``E_b / d_g`` the buoyancy engine's energy per metre over ground of a closed-loop sawtooth under the
MPC (its energy outputs; the transients of the turns included), ``t_g`` its time per metre, ``P_T`` the
thrusters' power in steady level flight at speed ``V`` (:func:`plant.trim.steady_level`). The hotel load
below which gliding is cheaper per km is ``H* = (P_T / V - E_b / d_g) / (t_g - 1 / V)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controller.missions.closed_loop import run_mission
from controller.mpc.controller import MpcController
from controller.settings import Settings
from plant.model import GliderModel
from plant.trim import steady_level

J_PER_WH = 3600.0


@dataclass(frozen=True)
class Tradeoff:
    """Energy per km of the two modes (SI units unless named).

    Attributes
    ----------
    speed : float
        Level-flight speed (m/s).
    depth : float
        Level-flight depth (m).
    propulsion_power : float
        Thrusters' electric power in steady level flight (W).
    glide_buoyancy_per_km : float
        Buoyancy engine's energy per km over ground of the sawtooth (J/km).
    glide_time_per_km, level_time_per_km : float
        s/km of each mode.
    breakeven_hotel_load : float
        W: below it gliding is cheaper per km (negative: never; inf: always).
    """

    speed: float
    depth: float
    propulsion_power: float
    glide_buoyancy_per_km: float
    glide_time_per_km: float
    level_time_per_km: float
    breakeven_hotel_load: float

    def per_km_Wh(self, hotel_load: float) -> tuple[float, float]:
        """``(glide, level)`` energy per km (Wh/km) at a hotel load (W)."""
        glide = self.glide_buoyancy_per_km + hotel_load * self.glide_time_per_km
        level = (self.propulsion_power + hotel_load) * self.level_time_per_km
        return glide / J_PER_WH, level / J_PER_WH

    def describe(self) -> str:
        """Two lines: the figures and the break-even hotel load."""
        g, lv = self.per_km_Wh(0.0)
        head = (f"gliding (the sawtooth under the MPC): {g:.2f} Wh/km for the buoyancy engine, "
                f"{self.glide_time_per_km / 3600:.2f} h/km; level flight at {self.speed:g} m/s and {self.depth:g} m: "
                f"{self.propulsion_power:.2f} W of thrust power, {lv:.2f} Wh/km, "
                f"{self.level_time_per_km / 3600:.2f} h/km")
        H = self.breakeven_hotel_load
        if not math.isfinite(H) or H <= 0:
            tail = ("gliding is cheaper per km at any hotel load" if H == math.inf
                    else "propelled flight is cheaper per km at any hotel load")
        else:
            tail = f"gliding is cheaper per km below a hotel load of {H:.2f} W; propelled flight above it"
        return head + "\n" + tail


def glide_level_tradeoff(model: GliderModel, settings: Settings, speed: float = 1.0, depth: float = 30.0,
                         seed: int = 0) -> Tradeoff:
    """The trade-off of a model: a closed-loop sawtooth of ``settings.mission`` under the MPC (noise seed
    ``seed``) against steady level flight at ``speed`` (m/s) and ``depth`` (m)."""
    glide = run_mission(MpcController(model, settings), seed=seed)
    distance = float(glide["x"][-1] - glide["x"][0]) / 1000.0  # km
    buoyancy = float(glide["E_buoyancy"][-1] - glide["E_buoyancy"][0])
    level = steady_level(model, depth, speed)
    level_time = 1000.0 / (level["V"] * math.cos(level["zeta"]))
    glide_time = float(glide.t[-1] - glide.t[0] + glide.sample_time) / distance
    per_km = buoyancy / distance
    extra_time = glide_time - level_time
    gap = level["P_propulsion"] * level_time - per_km
    breakeven = gap / extra_time if extra_time > 0 else (math.inf if gap > 0 else -math.inf)
    return Tradeoff(speed, depth, level["P_propulsion"], per_km, glide_time, level_time, breakeven)
