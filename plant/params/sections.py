"""The parameter sections of the vehicles: one frozen dataclass per TOML table.

Keys added after the first parameter files are optional: their defaults (or derived values, said
beside the field) reproduce the earlier model wherever that model was physically right. The one
deliberate change is at large angles of attack: beyond the stall angle the forces now fall off
into cross-flow drag instead of following the linear lift of eqs 56-58 (see :mod:`plant.hydro`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from plant.params.fields import INF, Column, coefficient, number, option, table

FORMS = ("dimensional", "coefficients")
"""Choices of ``hydrodynamics.form``."""
DAMPING_FORMS = ("qV2", "qV")
"""Choices of ``hydrodynamics.damping_form``."""
DRAG_FORMS = ("abs", "square")
"""Choices of ``elevator.drag_form``."""

_SQUARE = {"elevator.drag_form": {"square": "kg/m/rad^2"}}


def _cross_flow_drag(values: Mapping[str, Any]) -> float:
    """Default ``KD90``: the drag polar of eq 57 at 90 deg, ``KD0 + KD (pi/2)^2``."""
    return float(values["KD0"] + values["KD"] * (math.pi / 2) ** 2)


def _cross_flow_moment(values: Mapping[str, Any]) -> float:
    """Default ``KM90``: the cross-flow drag acting at the attached flow's centre of pressure ``KM/KL``."""
    return float(values["KD90"] * values["KM"] / values["KL"])


@dataclass(frozen=True)
class Environment:
    """Gravity and the water column: density profile, temperature gradient and currents.

    The density at depth ``z`` is ``rho + density_gradient * z``, or, with a ``density_table``, the
    linear interpolation through ``(0, rho)`` and the table's rows (constant below the last row).
    The current is horizontal ``current_x + current_x_gradient * z`` (earth x) plus a vertical water
    velocity ``current_z`` (positive down).
    """

    g: float = number("m/s^2", 0.0, 100.0, low_open=True, doc="gravitational acceleration")
    rho: float = number("kg/m^3", 0.0, 2000.0, low_open=True, tunable=True,
                        doc="water density at the surface (the density displaced_mass refers to)")
    density_gradient: float = number("kg/m^4", -10.0, 10.0, default=0.0, tunable=True,
                                     doc="density increase per m of depth (linear profile)")
    density_table: tuple = table((Column("depth", "m", 0.0, 11000.0, low_open=True, doc="depth"),
                                  Column("density", "kg/m^3", 0.0, 2000.0, low_open=True, tunable=True,
                                         doc="water density at that depth")),
                                 doc="rows [depth, density] below the surface, depths increasing "
                                     "(instead of density_gradient)")
    temperature_gradient: float = number("K/m", -1.0, 1.0, default=0.0, tunable=True,
                                         doc="temperature change per m of depth (hull thermal expansion)")
    current_x: float = number("m/s", -10.0, 10.0, default=0.0, tunable=True,
                              doc="horizontal water velocity at the surface (earth x)")
    current_x_gradient: float = number("1/s", -1.0, 1.0, default=0.0, tunable=True,
                                       doc="change of the horizontal water velocity per m of depth")
    current_z: float = number("m/s", -1.0, 1.0, default=0.0, tunable=True,
                              doc="vertical water velocity, positive down")


@dataclass(frozen=True)
class Body:
    """Rigid-body and added-mass properties in the body frame (origin at the centre of buoyancy,
    x forward, z down), and how the hull's volume changes with pressure and temperature."""

    displaced_mass: float = number("kg", 0.0, low_open=True, doc="mass of the displaced water at the surface")
    static_mass: float = number("kg", 0.0, low_open=True,
                                doc="hull and fixed equipment, excluding moving mass and ballast")
    cg_x: float = number("m", -1.0, 1.0, doc="static-mass centre of gravity, x (forward of the CB)")
    cg_z: float = number("m", -1.0, 1.0, doc="static-mass centre of gravity, z (below the CB)")
    moving_mass: float = number("kg", 0.0, low_open=True,
                                doc="internal moving mass (piston pair, or sliding battery)")
    moving_mass_z: float = number("m", -1.0, 1.0, doc="moving-mass z position (below the CB)")
    added_mass_x: float = number("kg", 0.0, doc="surge added mass m_f1")
    added_mass_z: float = number("kg", 0.0, doc="heave added mass m_f3")
    pitch_inertia: float = number("kg m^2", 0.0, low_open=True,
                                  doc="J2: static-mass pitch inertia about the CB plus added inertia")
    compressibility: float = number("m s^2/kg", 0.0, 1e-7, default=0.0, tunable=True,
                                    doc="hull compressibility (1/Pa): relative volume lost per Pa of pressure")
    thermal_expansion: float = number("1/K", -1e-3, 1e-3, default=0.0, tunable=True,
                                      doc="hull volumetric thermal expansion: relative volume gained per K")


@dataclass(frozen=True)
class Hydrodynamics:
    """Lift, drag and moment of the body (seed eqs 56-58 without the elevator terms), pitch damping
    and the large-angle model.

    Inside the stall angle ``L = (KL0 + KL*alpha) V^2``, ``D = (KD0 + KD*alpha^2) V^2``,
    ``M = (KM0 + KM*alpha) V^2``; beyond it the forces blend into cross-flow drag (``KD90``, ``KM90``)
    and the separated flow's correction of the Munk moment (``KMsep``, default 0: none);
    pitch damping ``Kq*q*V^2`` (``damping_form = "qV"``: ``Kq*q*V*damping_speed``) plus ``Kqq*q*|q|``, the
    damping that remains at rest (default 0: none). With
    ``form = "coefficients"`` the K values are dimensionless coefficients, scaled by
    ``rho/2 * reference_area`` (``* reference_length`` for moments) at the vehicle's depth.
    """

    KL0: float = coefficient("kg/m", doc="lift at zero angle of attack", force="L")
    KL: float = coefficient("kg/m/rad", 0.0, low_open=True, doc="lift slope", force="L")
    KD0: float = coefficient("kg/m", 0.0, low_open=True, doc="drag at zero angle of attack", force="D")
    KD: float = coefficient("kg/m/rad^2", 0.0, doc="induced-drag coefficient", force="D")
    KM0: float = coefficient("kg", doc="moment at zero angle of attack", force="M")
    KM: float = coefficient("kg/rad", doc="moment slope (negative: nose-down for positive alpha)", force="M")
    Kq: float = coefficient("kg s/rad", -INF, 0.0, doc="pitch damping (times V^2), <= 0", force="M",
                            fitted=False, not_fitted="a steady-flow table has no pitch rate")
    form: str = option(FORMS, "dimensional",
                       doc="'dimensional': the K values in kg/m, kg (density fixed by them); 'coefficients': "
                           "dimensionless, scaled by the density at depth")
    damping_form: str = option(DAMPING_FORMS, "qV2",
                               doc="pitch damping Kq*q*V^2 ('qV2') or, as strip theory gives, "
                                   "Kq*q*V*damping_speed ('qV')")
    damping_speed: float = number("m/s", 0.0, 100.0, low_open=True, default=0.5,
                                  doc="speed at which the 'qV' damping equals the 'qV2' one")
    Kqq: float = coefficient("kg m^2/rad^2", -INF, 0.0, default=0.0, force="M", fitted=False,
                             doc="pitch damping at rest (times q|q|, N m s^2/rad^2), <= 0: the cross-flow "
                                 "drag of a pitch rate",
                             not_fitted="a steady-flow table has no pitch rate")
    KD90: float = coefficient("kg/m", 0.0, doc="cross-flow drag at 90 deg angle of attack", force="D",
                              fitted=False, derived=_cross_flow_drag,
                              not_fitted="the table does not reach separated flow")
    KM90: float = coefficient("kg", doc="moment of the cross-flow drag at 90 deg (negative: nose-down)", force="M",
                              fitted=False, derived=_cross_flow_moment,
                              not_fitted="the table does not reach separated flow")
    KMsep: float = coefficient("kg", -INF, 0.0, default=0.0, force="M", fitted=False,
                               doc="separated-flow share of the Munk moment that is not developed (times "
                                   "sin(a) cos(a)), <= 0: stalled plates and separated after-bodies",
                               not_fitted="the table does not reach separated flow")
    stall_angle: float = number("rad", 0.0, math.pi / 2, low_open=True, default=0.3491,
                                doc="angle of attack where the flow starts to separate (eqs 56-58 hold below)")
    stall_width: float = number("rad", 0.0, math.pi / 2, low_open=True, default=0.1745,
                                doc="angle over which the forces blend into cross-flow drag past the stall angle")
    fit_alpha_max: float = number("rad", 0.0, math.pi / 2, low_open=True, default=0.2094,
                                  doc="largest |alpha| of the data the coefficients were fitted to")
    fit_speed_min: float = number("m/s", 0.0, 100.0, default=0.25,
                                  doc="lowest speed of the data the coefficients were fitted to")
    fit_speed_max: float = number("m/s", 0.0, 100.0, low_open=True, default=1.5,
                                  doc="highest speed of the data the coefficients were fitted to")
    reference_area: float = number("m^2", 0.0, 1000.0, low_open=True, default=1.0,
                                   doc="reference area of the 'coefficients' form")
    reference_length: float = number("m", 0.0, 100.0, low_open=True, default=1.0,
                                     doc="reference length of the 'coefficients' form's moments")


@dataclass(frozen=True)
class Elevator:
    """Tail elevator pair: effectiveness (seed eqs 56-58) and servo."""

    KL_delta: float = coefficient("kg/m/rad", doc="lift per elevator angle", force="L")
    KD_delta: float = coefficient("kg/m/rad", 0.0, doc="drag per |elevator angle| (per angle squared with "
                                                       "drag_form 'square')", force="D", unit_by=_SQUARE)
    KM_delta: float = coefficient("kg/rad", doc="moment per elevator angle (negative: trailing edge down "
                                                "pitches nose down)", force="M")
    max_angle: float = number("rad", 0.0, math.pi / 2, low_open=True, doc="angle limit |delta|")
    max_rate: float = number("rad/s", 0.0, 10.0, low_open=True, doc="rate limit |d delta/dt|")
    time_constant: float = number("s", 0.0, 10.0, low_open=True, doc="first-order servo lag")
    drag_form: str = option(DRAG_FORMS, "abs", doc="elevator drag KD_delta*|delta| ('abs', as fitted in the "
                                                   "seed) or KD_delta*delta^2 ('square', smooth at 0)")


@dataclass(frozen=True)
class Piston:
    """Synchronised piston buoyancy engines (both hulls as one)."""

    radius: float = number("m", 0.0, 1.0, low_open=True, doc="piston radius r (seed: 0.05 m)")
    rest_position_x: float = number("m", -1.0, 1.0, doc="r_pi1, piston x position at d_p = 0")
    stroke_min: float = number("m", -1.0, 1.0, doc="lowest displacement d_p (buoyant end)")
    stroke_max: float = number("m", -1.0, 1.0, doc="highest displacement d_p (heavy end)")
    max_speed: float = number("m/s", 0.0, 1.0, low_open=True, doc="piston speed limit |d d_p/dt|")
    water_x: float = number("m", -1.0, 1.0, default=0.0,
                            doc="x of the ballast water's centroid (default: at the CB, the paper's assumption)")
    water_z: float = number("m", -1.0, 1.0, default=0.0,
                            doc="z of the ballast water's centroid (default: at the CB, the paper's assumption)")


@dataclass(frozen=True)
class SlidingMass:
    """Sliding battery mass of the Slocum-like glider (moves along x)."""

    position_min: float = number("m", -1.0, 1.0, doc="lowest r_p1")
    position_max: float = number("m", -1.0, 1.0, doc="highest r_p1")
    max_speed: float = number("m/s", 0.0, 1.0, low_open=True, doc="speed limit |d r_p1/dt|")


@dataclass(frozen=True)
class Ballast:
    """Ballast pump of the Slocum-like glider (water mass at the CB)."""

    mass_min: float = number("kg", 0.0, doc="least ballast mass m_b")
    mass_max: float = number("kg", 0.0, doc="largest ballast mass m_b")
    max_rate: float = number("kg/s", 0.0, 1.0, low_open=True, doc="pump rate limit |d m_b/dt|")


@dataclass(frozen=True)
class Thruster:
    """The two thrusters of the HTAUV, one per hull, synchronised: one surge force ``thrust`` along body x.

    Thrust acts at ``z`` below the centre of buoyancy, so it also pitches the vehicle (``z * thrust``,
    nose-up for a thrust line below the CB). It follows its command with a first-order lag and a rate
    limit, within ``[min_thrust, max_thrust]`` (``min_thrust = 0``: forward only; negative: reversible).
    Electric power from momentum theory of the two disks, ``T (V/2 + sqrt(V^2/4 + T / (2 rho A))) / eta``:
    the induced loss (the ideal efficiency ``T V`` over the disks' power, 0.86 at 1 m/s for the htauv) is
    in momentum theory, so ``efficiency`` holds only the rest -- motor and drive times the blades' profile
    and swirl losses, an open-water propeller efficiency over the ideal one -- and each loss counts once.
    """

    max_thrust: float = number("N", 0.0, 1e4, low_open=True, doc="largest thrust of both thrusters together")
    max_rate: float = number("N/s", 0.0, 1e5, low_open=True, doc="rate limit |d thrust/dt|")
    time_constant: float = number("s", 0.0, 60.0, low_open=True, doc="first-order lag of the thrust")
    disk_area: float = number("m^2", 0.0, 10.0, low_open=True, doc="swept area of both propeller disks")
    efficiency: float = number("", 0.0, 1.0, low_open=True,
                               doc="what momentum theory leaves out (motor, drive, blade profile losses): the "
                                   "disks' ideal power over the electric power")
    min_thrust: float = number("N", -1e4, 0.0, default=0.0, doc="smallest thrust (0: forward only; negative: "
                                                                "reversible)")
    z: float = number("m", -1.0, 1.0, default=0.0, doc="height of the thrust line below the CB")


@dataclass(frozen=True)
class Energy:
    """What the vehicle spends besides propulsion: the hotel load and the buoyancy engine's efficiency.

    Pumping water out at depth costs the gauge pressure times the volume rate over the efficiency;
    taking water in costs nothing (the sea pushes the piston).
    """

    hotel_load: float = number("W", 0.0, 1e4, default=0.0, tunable=True,
                               doc="constant electric load of sensors, computer and communications")
    pump_efficiency: float = number("", 0.0, 1.0, low_open=True, default=1.0,
                                    doc="buoyancy engine: hydraulic power over electric power")


class _BuoyancyOffset:
    body: Body

    @property
    def net_buoyancy_offset(self) -> float:
        """Static + moving - displaced mass (kg): the net buoyancy at the surface at d_p = 0 (HTAUV) or
        with no ballast (Slocum)."""
        b = self.body
        return b.static_mass + b.moving_mass - b.displaced_mass


@dataclass(frozen=True)
class HtauvParams(_BuoyancyOffset):
    """Hybrid twin AUV: coupled piston buoyancy engine and tail elevators."""

    name: str
    environment: Environment
    body: Body
    hydrodynamics: Hydrodynamics
    piston: Piston
    elevator: Elevator
    thruster: Thruster | None = None
    energy: Energy = field(default_factory=Energy)
    kind: str = "htauv"

    @property
    def piston_buoyancy_gain(self) -> float:
        """Net buoyancy per piston displacement at the surface, ``2*rho*pi*r^2`` (kg/m), seed eqs 3-4."""
        return 2.0 * self.environment.rho * math.pi * self.piston.radius ** 2


@dataclass(frozen=True)
class SlocumParams(_BuoyancyOffset):
    """Slocum-like reference glider: sliding mass and ballast pump; no piston, elevator or thrusters (those
    sections are ``None``: class attributes, not fields)."""

    name: str
    environment: Environment
    body: Body
    hydrodynamics: Hydrodynamics
    sliding_mass: SlidingMass
    ballast: Ballast
    energy: Energy = field(default_factory=Energy)
    kind: str = "slocum"
    piston: ClassVar[None] = None
    elevator: ClassVar[None] = None
    thruster: ClassVar[None] = None


Params = HtauvParams | SlocumParams

OPTIONAL_SECTIONS: dict[str, str] = {"thruster": "absent", "energy": "defaults"}
"""Sections a file may leave out: ``thruster`` (then the vehicle has none: no thrust input) and
``energy`` (then its defaults: no hotel load, a lossless buoyancy engine)."""
