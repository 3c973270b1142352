"""The water column: density, pressure, the hull's displaced mass and the current at a depth.

Written once on CasADi symbols and NumPy values alike. ``P`` maps parameter names
(``"environment.rho"``, ...) to values or symbols; ``rows`` is the number of rows of
``environment.density_table`` (0 for the linear profile).

* density ``rho(z) = rho_0 + G z`` (linear), or the linear interpolation through ``(0, rho_0)`` and the
  table's rows, constant below the last row (and above the surface);
* gauge pressure ``p(z) = g * integral_0^z rho`` (exact for both profiles);
* displaced mass ``m_disp(z) = rho(z) V_0 (1 - kappa p(z) + beta T' z)``, ``V_0 = displaced_mass / rho_0``:
  the hull's volume shrinks with pressure (compressibility ``kappa``) and grows with temperature
  (thermal expansion ``beta`` over the temperature gradient ``T'``); at the surface it is
  ``body.displaced_mass``;
* current: horizontal ``u_c(z) = current_x + current_x_gradient * z`` (earth x), vertical ``current_z``.

The buoyancy's potential energy, ``-g * integral_0^z m_0``, is :func:`depth_integral` of the net
buoyancy: 4-point Gauss-Legendre quadrature, exact for the linear profile (``m_0`` is then a cubic in
``z``), and accurate to the quadrature's error within a table's rows.

Values legal one by one can make the column unphysical at depth (a density gradient of -10 kg/m^4
leaves no water below 102 m, a compressible hull no volume deep down): :func:`check_water_column`
refuses such a column over the depths a trim or a mission reaches, naming the parameters.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from itertools import pairwise
from typing import Any

import casadi as ca
import numpy as np

from plant.errors import ParameterError

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)


def _symbolic(*values: Any) -> bool:
    return any(isinstance(v, (ca.SX, ca.MX, ca.DM)) for v in values)


def _clip(value: Any, low: Any, high: Any) -> Any:
    if _symbolic(value, low, high):
        return ca.fmin(ca.fmax(value, low), high)
    return np.minimum(np.maximum(value, low), high)


def _positive_part(value: Any) -> Any:
    return ca.fmax(value, 0.0) if _symbolic(value) else np.maximum(value, 0.0)


def _table(P: Mapping[str, Any], rows: int) -> list[tuple[Any, Any]]:
    """``[(depth, density), ...]`` starting with the surface ``(0, rho_0)``."""
    points = [(0.0, P["environment.rho"])]
    points += [(P[f"environment.density_table[{i}].depth"], P[f"environment.density_table[{i}].density"])
               for i in range(1, rows + 1)]
    return points


def density(z: Any, P: Mapping[str, Any], rows: int = 0) -> Any:
    """Water density (kg/m^3) at depth ``z`` (m)."""
    if rows == 0:
        return P["environment.rho"] + P["environment.density_gradient"] * z
    points = _table(P, rows)
    rho = points[0][1]
    for (d0, r0), (d1, r1) in pairwise(points):
        rho = rho + (r1 - r0) / (d1 - d0) * (_clip(z, d0, d1) - d0)
    return rho


def pressure(z: Any, P: Mapping[str, Any], rows: int = 0) -> Any:
    """Gauge pressure (Pa) at depth ``z`` (m): ``g`` times the integral of the density from the surface."""
    g, rho0 = P["environment.g"], P["environment.rho"]
    if rows == 0:
        return g * (rho0 * z + 0.5 * P["environment.density_gradient"] * z ** 2)
    points = _table(P, rows)
    total = rho0 * z
    for (d0, r0), (d1, r1) in pairwise(points):
        slope = (r1 - r0) / (d1 - d0)
        c = _clip(z, d0, d1)
        total = total + slope * (0.5 * (c - d0) ** 2 + (d1 - d0) * _positive_part(z - d1))
    return g * total


def displaced_mass(z: Any, P: Mapping[str, Any], rows: int = 0) -> Any:
    """Mass of the water the hull displaces at depth ``z`` (kg), without the ballast taken in."""
    volume = (1.0 - P["body.compressibility"] * pressure(z, P, rows)
              + P["body.thermal_expansion"] * P["environment.temperature_gradient"] * z)
    return P["body.displaced_mass"] * density(z, P, rows) / P["environment.rho"] * volume


def current(z: Any, P: Mapping[str, Any]) -> tuple[Any, Any]:
    """Earth-frame water velocity ``(u_c, w_c)`` (m/s) at depth ``z``: horizontal, and vertical (down)."""
    return P["environment.current_x"] + P["environment.current_x_gradient"] * z, P["environment.current_z"]


def depth_integral(fn: Callable[[Any], Any], z: Any) -> Any:
    """``integral_0^z fn(s) ds`` by 4-point Gauss-Legendre quadrature (exact for polynomials of degree 7)."""
    total = 0.0
    for xg, wg in zip(_GAUSS_X, _GAUSS_W):
        total = total + float(wg) * fn(0.5 * z * (float(xg) + 1.0))
    return 0.5 * z * total


WATER_CHECK_POINTS = 257
"""Depths (evenly spaced, the ends and every table row among them) at which :func:`check_water_column`
evaluates the column; with the linear profile it also takes the extremum of the hull's volume, so it
is exact there."""


def _volume_factor(z: np.ndarray, P: Mapping[str, Any], rows: int) -> np.ndarray:
    """The hull's volume over its surface volume at depths ``z`` (m): compression and thermal expansion."""
    return (1.0 - P["body.compressibility"] * pressure(z, P, rows)
            + P["body.thermal_expansion"] * P["environment.temperature_gradient"] * z)


def _check_depths(P: Mapping[str, Any], rows: int, bottom: float) -> np.ndarray:
    depths = [np.linspace(0.0, bottom, WATER_CHECK_POINTS)]
    depths += [np.array([P[f"environment.density_table[{i}].depth"] for i in range(1, rows + 1)])]
    if rows == 0:  # the volume is a quadratic in z: its extremum where its derivative vanishes
        curvature = P["body.compressibility"] * P["environment.g"] * P["environment.density_gradient"]
        slope = (P["body.thermal_expansion"] * P["environment.temperature_gradient"]
                 - P["body.compressibility"] * P["environment.g"] * P["environment.rho"])
        if curvature != 0.0:
            depths.append(np.array([slope / curvature]))
    z = np.concatenate(depths)
    return np.unique(z[(z >= 0.0) & (z <= bottom)])


def check_water_column(P: Mapping[str, Any], rows: int, bottom: float, reach: str) -> None:
    """Refuse a water column that is not physical somewhere from the surface down to ``bottom``.

    Parameters
    ----------
    P : mapping of str to float
        Parameter values by name (``"environment.rho"``, ...).
    rows : int
        Rows of ``environment.density_table``.
    bottom : float
        The deepest depth reached (m).
    reach : str
        What reaches it, for the message (``"the trim depth --depth 200"``).

    Raises
    ------
    ParameterError
        If the density or the hull's compressed volume is not positive at a depth in ``[0, bottom]``
        (checked at the depths of :func:`_check_depths`), naming the parameters that set it.
    """
    z = _check_depths(P, rows, max(float(bottom), 0.0))
    rho = np.asarray(density(z, P, rows), dtype=float)
    factor = _volume_factor(z, P, rows)
    span = f"over the depths 0 to {max(bottom, 0.0):g} m of {reach}"
    bad = np.flatnonzero(~(rho > 0.0))
    if bad.size:
        at = float(z[bad[0]])
        source = ("'environment.density_table'" if rows else
                  f"'environment.density_gradient' = {P['environment.density_gradient']:g} kg/m^4")
        raise ParameterError(f"The water column is not physical at {at:g} m: 'environment.rho' = "
                             f"{P['environment.rho']:g} kg/m^3 and {source} give a density of "
                             f"{float(rho[bad[0]]):.4g} kg/m^3 there; it must stay positive {span}")
    bad = np.flatnonzero(~(factor > 0.0))
    if bad.size:
        at = float(z[bad[0]])
        raise ParameterError(f"The hull has no volume left at {at:g} m: 'body.compressibility' = "
                             f"{P['body.compressibility']:g} 1/Pa, 'body.thermal_expansion' = "
                             f"{P['body.thermal_expansion']:g} 1/K and 'environment.temperature_gradient' = "
                             f"{P['environment.temperature_gradient']:g} K/m leave {float(factor[bad[0]]):.4g} of "
                             f"its surface volume there; it must stay positive {span}")
