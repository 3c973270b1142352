"""From the body-axis derivatives to a parameter set of this toolkit (the HTAUV kind).

The model's hydrodynamics (:mod:`plant.hydro`) are lift, drag and moment in the flow's axes, ``K * V^2``
times a function of ``alpha``, plus the Munk moment ``(m_f3 - m_f1) v1 v3`` that the model adds from the
added masses. At small angles, with ``u = V cos(alpha)``, ``w = V sin(alpha)``::

    KL = -Z_uw + X_uu        KD0 = -X_uu        KD = induced drag of the plates + the body's tilted normal force
    KM = M_uw - (m_f3 - m_f1)            (the Munk moment left to the model, as fit-hydro --munk subtract)
    KL_delta = -Z_uudelta    KM_delta = M_uudelta    KD_delta = induced drag per delta^2 ("square" form)
    Kq = M_uq (lift part) / speed        (damping_form "qV": Kq q V speed = M_uq u q at speed V)
    Kqq = M_qq                           (the pitch damping at rest, q|q|: strip integral of the cross-flow)
    KD90, KM90 = the cross-flow drag and its moment at 90 deg (hulls with the Allen-Perkins factor)
    KMsep = M_uw(hulls) - (m_f3 - m_f1)  (past the stall: the Munk moment that separated flow leaves out)

Terms the model has no parameter for (``Z_qdot``, ``Z_uq``, ``Z_qq``; ``Z_ww`` and ``M_ww`` enter only as
the cross-flow ``KD90``, ``KM90``) stay in the derivatives table.
"""

from __future__ import annotations

import math
import textwrap
from typing import Any, cast

from plant.errors import ParameterError
from plant.geometry.coefficients import Estimate
from plant.params import HtauvParams, load_params, params_from_dict, params_to_dict, vehicle_of
from plant.params.sections import Params

ESTIMATED = {
    "environment.rho": "the geometry file's flow.rho",
    "body.displaced_mass": "rho x (Myring hull volumes + plate volumes)",
    "body.static_mass": "masses.fixed + masses.batteries",
    "body.cg_x": "static masses' centroid, forward of the CB (volume centroid)",
    "body.cg_z": "static masses' centroid, below the CB",
    "body.moving_mass": "masses.pistons",
    "body.moving_mass_z": "pistons' height below the CB",
    "body.added_mass_x": "-X_udot: Lamb's k1 of the equivalent spheroid",
    "body.added_mass_z": "-Z_wdot: strip theory, plate and fin-on-body added masses",
    "body.pitch_inertia": "static masses' inertia about the CB (points + radii of gyration) - M_qdot",
    "hydrodynamics.KL0": "0: a symmetric vehicle",
    "hydrodynamics.KL": "-Z_uw + X_uu: slender body to Hopkins' station + Helmbold plate lift",
    "hydrodynamics.KD0": "-X_uu: ITTC 1957 friction x Hoerner form factor",
    "hydrodynamics.KD": "plates' induced drag (span efficiency 0.9) + the body's tilted normal force",
    "hydrodynamics.KM0": "0: a symmetric vehicle",
    "hydrodynamics.KM": "M_uw - (m_f3 - m_f1): lift moments about the CB, Munk moment left to the model",
    "hydrodynamics.Kq": "M_uq (lift part: body and plates at their stations) / flow.speed",
    "hydrodynamics.damping_form": "'qV', as strip theory gives",
    "hydrodynamics.damping_speed": "flow.speed",
    "hydrodynamics.Kqq": "M_qq: cross-flow drag of a pitch rate at rest, 2r x^2|x| strip integral (hulls "
                         "x Allen-Perkins eta, wing plate and elevators)",
    "hydrodynamics.KD90": "cross-flow drag: hulls 1.2 x Allen-Perkins eta, plates 1.17",
    "hydrodynamics.KM90": "the cross-flow drag's moment about the CB (strip integral)",
    "hydrodynamics.KMsep": "M_uw(hulls) - (m_f3 - m_f1): past the stall the hulls keep their slender-body moment "
                           "to Hopkins' station, the stalled plates none (their normal force acts at mid-chord, "
                           "in KM90)",
    "elevator.KL_delta": "-Z_uudelta: Helmbold lift slope, the hull as reflection plane",
    "elevator.KD_delta": "elevators' induced drag per delta^2",
    "elevator.drag_form": "'square' (induced drag)",
    "elevator.KM_delta": "M_uudelta: the elevators' lift at their quarter chord",
    "piston.radius": "masses.pistons.radius",
    "piston.rest_position_x": "pistons' station at mid-stroke, forward of the CB",
    "piston.water_x": "the ballast water sits at the pistons",
    "piston.water_z": "the ballast water sits at the pistons",
    "piston.stroke_min": "-masses.pistons.stroke",
    "piston.stroke_max": "masses.pistons.stroke",
    "thruster.disk_area": "thrusters: count x pi d^2/4",
    "thruster.z": "thrusters' height below the CB",
}
"""Every key the geometry gives, with the method, in the order the parameter file's header lists them."""


def _static_inertia(est: Estimate) -> float:
    g, lay = est.geometry, est.layout
    parts = [g.fixed] + ([g.batteries] if g.batteries is not None else [])
    return sum(m.mass * (lay.x(m.x) ** 2 + (m.z - lay.z_cb) ** 2 + m.gyration ** 2) for m in parts)


def estimated_values(est: Estimate) -> dict[str, dict[str, Any]]:
    """The values of :data:`ESTIMATED`, by section (SI units)."""
    g, lay, d = est.geometry, est.layout, est.derivatives
    statics = [g.fixed] + ([g.batteries] if g.batteries is not None else [])
    static = sum(m.mass for m in statics)
    m_f1, m_f3 = -d["X_udot"].value, -d["Z_wdot"].value
    speed = g.flow.speed
    out: dict[str, dict[str, Any]] = {
        "environment": {"rho": g.flow.rho},
        "body": {"displaced_mass": g.flow.rho * lay.volume, "static_mass": static,
                 "cg_x": sum(m.mass * lay.x(m.x) for m in statics) / static,
                 "cg_z": sum(m.mass * (m.z - lay.z_cb) for m in statics) / static,
                 "added_mass_x": m_f1, "added_mass_z": m_f3,
                 "pitch_inertia": _static_inertia(est) - d["M_qdot"].value},
        "hydrodynamics": {"KL0": 0.0, "KL": -d["Z_uw"].value + d["X_uu"].value, "KD0": -d["X_uu"].value,
                          "KD": est.extras["induced_drag"], "KM0": 0.0, "KM": d["M_uw"].value - (m_f3 - m_f1),
                          "Kq": min(0.0, est.extras["lift_only_M_uq"] / speed), "damping_form": "qV",
                          "damping_speed": speed, "Kqq": min(0.0, d["M_qq"].value), "KD90": est.extras["KD90"],
                          "KM90": est.extras["KM90"], "KMsep": est.extras["KMsep"]},
    }
    p = g.pistons
    if p is not None:
        out["body"] |= {"moving_mass": p.mass, "moving_mass_z": p.z - lay.z_cb}
        out["piston"] = {"radius": p.radius, "rest_position_x": lay.x(p.x), "water_x": lay.x(p.x),
                         "water_z": p.z - lay.z_cb, "stroke_min": -p.stroke, "stroke_max": p.stroke}
    if g.elevators is not None:
        out["elevator"] = {"KL_delta": -d["Z_uudelta"].value, "KM_delta": d["M_uudelta"].value,
                           "KD_delta": est.extras["elevator_induced"], "drag_form": "square"}
    if g.thrusters is not None:
        t = g.thrusters
        out["thruster"] = {"disk_area": t.count * math.pi * t.diameter ** 2 / 4, "z": t.z - lay.z_cb}
    return out


def to_params(est: Estimate, base: str = "htauv") -> tuple[HtauvParams, list[str], list[str]]:
    """The parameter set: the estimated keys over the base set ``base`` (a preset name or a file).

    Returns
    -------
    params : HtauvParams
    estimated : list of str
        ``section.key`` of every value the geometry gave.
    kept : list of str
        ``section.key`` of every value taken from ``base``.

    Raises
    ------
    ParameterError
        If ``base`` is not an HTAUV set, or an estimate is out of a parameter's range (naming the key).
    """
    base_params: Params = load_params(base)
    base_vehicle = vehicle_of(base_params)
    if not (base_vehicle.has_elevator and "piston" in base_vehicle.sections):
        raise ParameterError(f"--base '{base}' must be a parameter set of a vehicle with pistons and "
                             f"elevators. Got kind '{base_params.kind}' instead.")
    data = params_to_dict(base_params)
    values = estimated_values(est)
    if base_params.thruster is None:
        values.pop("thruster", None)
    for sec, table in values.items():
        data[sec] = dict(data[sec]) | table
    data["name"] = est.geometry.name
    source = f"geometry {est.geometry.source}"
    params = cast(HtauvParams, params_from_dict(data, source))  # a piston-and-elevator vehicle, checked above
    estimated = [f"{sec}.{k}" for sec, table in values.items() for k in table]
    kept = [f"{sec}.{k}" for sec, table in data.items() if isinstance(table, dict)
            for k in table if f"{sec}.{k}" not in estimated]
    return params, estimated, kept


def header(est: Estimate, base: str, estimated: list[str], kept: list[str]) -> str:
    """The parameter file's header: where each value came from."""
    lines = [f"Estimated from the geometry file {est.geometry.source} by htauv params from-geometry.",
             "Each value the geometry gives, and its method:"]
    lines += [f"  {key}: {ESTIMATED[key]}" for key in estimated]
    lines += textwrap.wrap(f"Taken from the base set '{base}' (the geometry cannot give them): " + ", ".join(kept)
                           + ".", 100, subsequent_indent="  ")
    return "\n".join(lines)
