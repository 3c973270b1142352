"""Body-axis hydrodynamic derivatives of a vehicle from its geometry, in the notation of AUV papers
(Prestero 2001; Fossen 2021): ``X_uu`` is the surge force per ``u|u|``, ``Z_uw`` the heave force per
``u w``, and so on; body axes x forward, z down, origin at the centre of buoyancy; elevator angle
positive trailing edge down.

Methods, each named in :attr:`Derivative.method`:

* added masses: strip theory for the hulls (a circle's ``rho pi r^2`` per length in heave, its moments for
  ``M_qdot`` and ``Z_qdot``), Lamb's k-factor of the hulls' equivalent spheroid in surge; plates: a
  rectangular plate's ``rho pi c^2/4`` per span with a finite-aspect-ratio factor, the elevators as fins on
  a circular body (Prestero eq. 3.9, per fin);
* axial drag: ITTC 1957 friction times Hoerner's form factor on the hulls' wetted area, the plates'
  friction on both faces with a thickness factor;
* body lift and moment: slender-body theory up to Hopkins' separation station (NACA RM A51C14) with
  Lamb's ``k2 - k1``; aft of it no potential lift;
* plates' lift: Helmbold's finite-aspect-ratio slope (end plates for the wing between hulls, the hull as
  reflection plane for an elevator) acting at each plate's quarter chord, so that lever arms follow
  from the stations; a pitch rate adds the local incidence ``-x q / u`` there;
* cross-flow (quadratic) terms: strip integrals of the viscous cross-flow drag, the hulls' with the
  Allen-Perkins finite-length factor, the plates' with a flat plate's normal-force coefficient;
  ``Z_qq`` and ``M_qq`` are the heave force and pitch damping of a pitch rate at rest.

``Z_uq`` and ``M_uq`` include the added-mass cross terms ``-X_udot`` and ``-Z_qdot`` as Prestero's table
does; the parameter mapping (:mod:`plant.geometry.mapping`) uses the lift parts alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from plant.geometry import empirical as emp
from plant.geometry.hull import MyringHull
from plant.geometry.schema import Geometry, Plate

UNITS = {"X_udot": "kg", "Z_wdot": "kg", "M_qdot": "kg m^2", "Z_qdot": "kg m", "X_uu": "kg/m",
         "Z_uw": "kg/m", "M_uw": "kg", "Z_uq": "kg/rad", "M_uq": "kg m/rad", "Z_ww": "kg/m", "M_ww": "kg",
         "Z_qq": "kg m/rad^2", "M_qq": "kg m^2/rad^2", "Z_uudelta": "kg/(m rad)", "M_uudelta": "kg/rad"}
"""The derivatives in the order of the printed table, with their SI units."""


@dataclass(frozen=True)
class Derivative:
    """One derivative: its value (SI, :data:`UNITS`) and the method that gave it."""

    name: str
    value: float
    unit: str
    method: str


@dataclass
class Layout:
    """Where the parts sit: the centre of buoyancy's station and height (m), the displaced volume (m^3)."""

    x_cb: float
    z_cb: float
    volume: float

    def x(self, station: float) -> float:
        """Body x (m, forward of the CB) of a station (m aft of the nose tips)."""
        return self.x_cb - station


@dataclass
class Estimate:
    """The derivatives, the extra figures the parameter mapping needs, and the layout."""

    geometry: Geometry
    layout: Layout
    derivatives: dict[str, Derivative] = field(default_factory=dict)
    extras: dict[str, float] = field(default_factory=dict)

    def add(self, name: str, value: float, method: str) -> None:
        self.derivatives[name] = Derivative(name, float(value), UNITS[name], method)

    def __getitem__(self, name: str) -> float:
        return self.derivatives[name].value


def layout(g: Geometry) -> Layout:
    """The centre of buoyancy of the hulls and plates (their volumes' centroid)."""
    hull = MyringHull(g.hulls)
    parts = [(g.hulls.count * hull.volume, hull.centroid, 0.0)]
    for plate, n in _plates(g):
        parts.append((n * plate.span * plate.chord * plate.thickness, plate.x + 0.5 * plate.chord, plate.z))
    volume = sum(p[0] for p in parts)
    return Layout(sum(p[0] * p[1] for p in parts) / volume, sum(p[0] * p[2] for p in parts) / volume, volume)


def _plates(g: Geometry) -> list[tuple[Plate, int]]:
    out = []
    if g.wing is not None:
        out.append((g.wing, 1))
    if g.elevators is not None:
        e = g.elevators
        out.append((Plate(e.span, e.chord, 0.0, e.x, e.z), e.count))
    return out


def _plate_aspect_ratio(g: Geometry, plate: Plate, is_wing: bool) -> float:
    """Effective aspect ratio: the wing between hulls with the hulls as end plates, an elevator with the
    hull as its reflection plane."""
    area = plate.span * plate.chord
    if is_wing:
        ar = plate.span ** 2 / area
        return emp.end_plate_aspect_ratio(ar, g.hulls.diameter, plate.span) if g.hulls.count > 1 else ar
    return 2.0 * plate.span ** 2 / area


def estimate(g: Geometry) -> Estimate:
    """Every derivative of :data:`UNITS` for the geometry ``g``, with the method of each."""
    hull = MyringHull(g.hulls)
    lay = layout(g)
    est = Estimate(g, lay)
    rho, n = g.flow.rho, g.hulls.count
    half = 0.5 * rho
    L, D = g.hulls.length, g.hulls.diameter

    def x(s: float) -> float:
        return lay.x(s)

    # -- hulls: added masses (strip theory; Lamb in surge)
    k1, k2, _ = emp.spheroid_k_factors(L, D)
    spheroid = rho * 4.0 / 3.0 * math.pi * (L / 2) * (D / 2) ** 2
    x_udot = -n * k1 * spheroid
    z_wdot = -n * rho * hull.volume
    m_qdot = -n * rho * hull.integral(lambda s: x(s) ** 2 * hull.area(s))
    z_qdot = n * rho * hull.integral(lambda s: x(s) * hull.area(s))
    # -- hulls: axial drag (ITTC friction x Hoerner form factor on the wetted area)
    cf = emp.friction_coefficient(g.flow.speed * L / g.flow.viscosity)
    x_uu = -n * half * cf * emp.form_factor(D, L) * hull.wetted_area
    # -- hulls: slender-body lift up to Hopkins' station x0 (integrals of x^k dS/dxi by parts)
    kp = k2 - k1
    s0 = hull.separation_station()
    area0, x0 = hull.area(s0), x(s0)
    i1 = x0 * area0 + hull.integral(hull.area, 0.0, s0)
    i2 = x0 ** 2 * area0 + 2.0 * hull.integral(lambda s: x(s) * hull.area(s), 0.0, s0)
    z_uw = -n * rho * kp * area0
    m_uw = n * rho * kp * i1
    z_uq = n * rho * kp * i1
    m_uq = -n * rho * kp * i2
    # -- hulls: viscous cross-flow with the Allen-Perkins factor
    eta = emp.cross_flow_factor(L / D)
    cross = half * eta * emp.CROSS_FLOW_DRAG * n
    z_ww = -cross * hull.planform
    m_ww = cross * hull.integral(lambda s: 2 * hull.radius(s) * x(s))
    z_qq = cross * hull.integral(lambda s: 2 * hull.radius(s) * x(s) * abs(x(s)))
    m_qq = -cross * hull.integral(lambda s: 2 * hull.radius(s) * x(s) ** 2 * abs(x(s)))
    kd90, km90 = cross * hull.planform, cross * hull.integral(lambda s: 2 * hull.radius(s) * x(s))
    induced = n * rho * kp * area0  # the body's normal force tilted with the flow (no suction)
    hull_m_uw, hull_munk = m_uw, -z_wdot + x_udot  # the hulls' slender-body moment and Munk moment
    projected = [(n * hull.planform, hull.integral(lambda s: 2 * hull.radius(s) * x(s)) / hull.planform)]

    # -- plates: added masses, friction, lift at the quarter chord, cross-flow
    z_uudelta = m_uudelta = 0.0
    for plate, count in _plates(g):
        is_wing = plate is g.wing
        area = plate.span * plate.chord
        ar = _plate_aspect_ratio(g, plate, is_wing)
        xm, xa = x(plate.x + 0.5 * plate.chord), x(plate.x + 0.25 * plate.chord)
        if is_wing:
            added = rho * math.pi * plate.chord ** 2 / 4 * plate.span * emp.plate_added_mass_factor(
                plate.span / plate.chord)
        else:
            r = hull.radius(plate.x + 0.5 * plate.chord)
            a = r + plate.span
            added = 0.5 * rho * math.pi * (a ** 2 - r ** 2 + r ** 4 / a ** 2) * plate.chord
        z_wdot -= count * added
        m_qdot -= count * (added * xm ** 2 + added * plate.chord ** 2 / 32)
        z_qdot += count * added * xm
        ratio = plate.thickness / plate.chord
        cf_p = emp.friction_coefficient(max(g.flow.speed * plate.chord / g.flow.viscosity, 1e3))
        x_uu -= count * half * 2 * area * cf_p * (1 + 2 * ratio + 60 * ratio ** 4)
        lift = half * emp.lift_slope(ar) * area * count  # -Z per u w
        z_uw -= lift
        m_uw += xa * lift
        z_uq += xa * lift
        m_uq -= xa ** 2 * lift
        induced += lift ** 2 / (half * math.pi * emp.OSWALD * ar * area * count)
        if not is_wing:
            z_uudelta, m_uudelta = -lift, xa * lift
            est.extras.update(elevator_x=xa, elevator_ar=ar, elevator_induced=lift ** 2 / (
                half * math.pi * emp.OSWALD * ar * area * count))
        plate_cross = half * emp.PLATE_NORMAL_DRAG * area * count
        z_ww -= plate_cross
        m_ww += plate_cross * xm
        z_qq += plate_cross * xm * abs(xm)
        m_qq -= plate_cross * xm ** 2 * abs(xm)
        kd90 += plate_cross
        km90 += plate_cross * xm
        projected.append((area * count, xm))

    hopkins = "slender body to Hopkins' station x0, Lamb's k2-k1"
    plates = "Helmbold lift slope at the quarter chord"
    est.add("X_udot", x_udot, "Lamb's k1 of the equivalent spheroid")
    est.add("Z_wdot", z_wdot, "strip theory (hulls), plate and fin-on-body added masses")
    est.add("M_qdot", m_qdot, "strip theory: added mass times x^2")
    est.add("Z_qdot", z_qdot, "strip theory: added mass times x")
    est.add("X_uu", x_uu, "ITTC 1957 friction x Hoerner form factor, wetted area")
    est.add("Z_uw", z_uw, f"{hopkins}; {plates}")
    est.add("M_uw", m_uw, f"{hopkins}; {plates}")
    est.add("Z_uq", z_uq - x_udot, f"{hopkins}; {plates}; added-mass term -X_udot")
    est.add("M_uq", m_uq - z_qdot, f"{hopkins}; {plates}; added-mass term -Z_qdot")
    est.add("Z_ww", z_ww, f"cross-flow drag, Allen-Perkins eta {eta:.3f}; plates C_n {emp.PLATE_NORMAL_DRAG}")
    est.add("M_ww", m_ww, "cross-flow drag times x (strip integral)")
    est.add("Z_qq", z_qq, "cross-flow drag of a pitch rate: 2r x|x| strip integral")
    est.add("M_qq", m_qq, "cross-flow drag of a pitch rate: 2r x^2|x| strip integral")
    est.add("Z_uudelta", z_uudelta, f"{plates} of the elevators")
    est.add("M_uudelta", m_uudelta, f"{plates} of the elevators, times their station")
    area_total = sum(p[0] for p in projected)
    munk = -z_wdot + x_udot  # m_f3 - m_f1 of hulls and plates
    est.extras.update(
        eta=eta, separation_station=s0, induced_drag=induced, lift_only_M_uq=m_uq, lift_only_Z_uq=z_uq,
        KD90=kd90, KM90=km90, KMsep=hull_m_uw - munk, hull_M_uw=hull_m_uw, hull_munk=hull_munk,
        projected_centroid=sum(p[0] * p[1] for p in projected) / area_total,
        M_qq_without_eta=m_qq + (1.0 / eta - 1.0) * -cross * hull.integral(
            lambda s: 2 * hull.radius(s) * x(s) ** 2 * abs(x(s))),
        hull_volume=hull.volume, wetted_area=hull.wetted_area, friction=cf)
    return est
