"""Hydrodynamic coefficients of a vehicle from its geometry (``htauv params from-geometry``).

A geometry file (:mod:`plant.geometry.schema`: hulls, wing plate, elevators, thrusters, masses) gives
the body-axis derivatives of AUV papers (:mod:`plant.geometry.coefficients`: added masses, axial drag,
body and plate lift, cross-flow and pitch damping, each from a named semi-empirical method) and, from
them, a parameter set of this toolkit (:mod:`plant.geometry.mapping`) written with
:func:`plant.params.save_params`. ``from_geometry`` does both::

    result = from_geometry("examples/vehicles/htauv_geometry.toml")
    save_params(result.params, "params.toml", header=result.header, comments=result.comments)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from plant.geometry.coefficients import UNITS, Derivative, Estimate, estimate
from plant.geometry.mapping import ESTIMATED, header, to_params
from plant.geometry.schema import Geometry, geometry_from_dict, load_geometry
from plant.params import HtauvParams


@dataclass(frozen=True)
class FromGeometry:
    """What a geometry file gives.

    Attributes
    ----------
    estimate : Estimate
        The body-axis derivatives with their methods, and the layout (centre of buoyancy).
    params : HtauvParams
        The parameter set: the estimated values over the base set.
    estimated, kept : list of str
        ``section.key`` of the values the geometry gave, and of those taken from the base set.
    header : str
        The parameter file's header comment naming each value's method.
    comments : dict of str to str
        ``{"section.key": method}`` of every estimated value, written above it in the parameter file
        (:func:`plant.params.save_params`).
    checks : dict of str to float
        Figures to hold against the geometry: the elevator lever arm ``-KM_delta/KL_delta`` (m) and
        the elevators' quarter-chord distance aft of the CB (m), the cross-flow centre ``KM90/KD90``
        and the projected area's centroid (m, forward of the CB), the pitch damping at rest ``-M_qq``
        with and without the Allen-Perkins factor (N m s^2).
    """

    estimate: Estimate
    params: HtauvParams
    estimated: list[str]
    kept: list[str]
    header: str
    checks: dict[str, float]
    comments: dict[str, str]


def from_geometry(path: str | Path, base: str = "htauv") -> FromGeometry:
    """Estimate the coefficients of the geometry file at ``path``; keys it cannot give from ``base``.

    Raises
    ------
    ParameterError
        If the geometry file or the base set is invalid, or an estimate is out of a parameter's range.
    """
    est = estimate(load_geometry(path))
    params, estimated, kept = to_params(est, base)
    checks = {"cross_flow_centre": est.extras["KM90"] / est.extras["KD90"],
              "projected_area_centroid": est.extras["projected_centroid"],
              "hover_pitch_damping": -est["M_qq"], "hover_pitch_damping_without_eta": -est.extras["M_qq_without_eta"]}
    if params.elevator.KL_delta > 0.0 and "elevator_x" in est.extras:
        checks = {"elevator_lever": -params.elevator.KM_delta / params.elevator.KL_delta,
                  "elevator_station": -est.extras["elevator_x"]} | checks
    comments = {key: f"from the geometry: {ESTIMATED[key]}" for key in estimated}
    return FromGeometry(est, params, estimated, kept, header(est, base, estimated, kept), checks, comments)


__all__ = ["ESTIMATED", "UNITS", "Derivative", "Estimate", "FromGeometry", "Geometry", "estimate", "from_geometry",
           "geometry_from_dict", "load_geometry", "to_params"]
