"""The semi-empirical factors of the estimates, each from its source.

* :func:`friction_coefficient`: the ITTC 1957 line ``0.075 / (log10 Re - 2)^2``.
* :func:`form_factor`: Hoerner's body form factor ``1 + 1.5 (D/L)^1.5 + 7 (D/L)^3`` (Hoerner,
  *Fluid-Dynamic Drag*, 1965, ch. 6, eq. 27), which multiplies the friction drag of the wetted area.
* :func:`lift_slope`: Helmbold's finite-aspect-ratio lift slope ``2 pi A / (2 + sqrt(A^2 + 4))``
  (the unswept form of the DATCOM equation), per rad.
* :func:`end_plate_aspect_ratio`: the effective aspect ratio of a wing between end plates of height
  ``h``, ``A (1 + 1.9 h / b)`` (Hoerner & Borst, *Fluid-Dynamic Lift*, 1985, ch. 3): the hulls are the
  wing plate's end plates.
* :func:`cross_flow_factor`: the Allen-Perkins finite-length factor ``eta`` of the cross-flow drag of a
  cylinder of fineness ``L/D`` (Allen & Perkins, NACA Report 1048, 1951: their curve of eta against L/D,
  approximated by the points of :data:`ETA_TABLE`, eta 0.66 at L/D = 10, interpolated in ``log(L/D)``).
* :func:`plate_added_mass_factor`: the ratio of a rectangular plate's heave added mass to the strip
  value ``rho pi c^2/4 b``, ``A / sqrt(1 + A^2)`` (an approximation that tends to 1 for long plates and
  to the disc's ``~A`` for short ones; within about 20 % of the tabulated values for A >= 1).
"""

from __future__ import annotations

import math

import numpy as np

CROSS_FLOW_DRAG = 1.2
"""Drag coefficient of a circular cylinder in subcritical cross-flow (Hoerner 1965, ch. 3)."""
PLATE_NORMAL_DRAG = 1.17
"""Normal-force coefficient of a flat plate broadside to the flow, low aspect ratio (Hoerner 1965, ch. 3)."""
OSWALD = 0.9
"""Span efficiency of the plates' induced drag (an untwisted rectangular planform)."""
ETA_TABLE = ((1.0, 0.53), (2.0, 0.56), (4.0, 0.60), (6.0, 0.63), (8.0, 0.65), (10.0, 0.66), (20.0, 0.74),
             (40.0, 0.82), (100.0, 0.92))
"""(L/D, eta) points of the Allen-Perkins curve; eta tends to 1 for an infinite cylinder."""


def friction_coefficient(reynolds: float) -> float:
    """ITTC 1957 skin-friction coefficient at Reynolds number ``reynolds`` (> 100)."""
    return 0.075 / (math.log10(reynolds) - 2.0) ** 2


def form_factor(diameter: float, length: float) -> float:
    """Hoerner's form factor of a streamlined body of revolution (ratio of its drag to flat-plate friction)."""
    r = diameter / length
    return 1.0 + 1.5 * r ** 1.5 + 7.0 * r ** 3


def lift_slope(aspect_ratio: float) -> float:
    """Lift-curve slope (1/rad) of a wing of ``aspect_ratio`` (Helmbold)."""
    return 2.0 * math.pi * aspect_ratio / (2.0 + math.sqrt(aspect_ratio ** 2 + 4.0))


def end_plate_aspect_ratio(aspect_ratio: float, plate_height: float, span: float) -> float:
    """Effective aspect ratio of a wing of ``span`` between end plates of ``plate_height`` (both m)."""
    return aspect_ratio * (1.0 + 1.9 * plate_height / span)


def cross_flow_factor(fineness: float) -> float:
    """Allen-Perkins ``eta`` at ``fineness = L/D``."""
    x = [math.log(p[0]) for p in ETA_TABLE]
    y = [p[1] for p in ETA_TABLE]
    return float(np.interp(math.log(max(fineness, 1.0)), x, y))


def plate_added_mass_factor(aspect_ratio: float) -> float:
    """Heave added mass of a rectangular plate over its strip-theory value ``rho pi c^2/4 b``."""
    return aspect_ratio / math.sqrt(1.0 + aspect_ratio ** 2)


def spheroid_k_factors(length: float, diameter: float) -> tuple[float, float, float]:
    """Lamb's k-factors ``(k1, k2, k')`` of a prolate spheroid of ``length`` and ``diameter`` (Lamb,
    *Hydrodynamics*, 1932, art. 373; as Fossen, *Handbook of Marine Craft Hydrodynamics*, 2021, eq. 8.73):
    surge, heave and pitch added mass over the displaced mass (inertia for ``k'``)."""
    e = math.sqrt(1.0 - (diameter / length) ** 2)
    log = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e ** 2) / e ** 3 * (0.5 * log - e)
    beta0 = 1.0 / e ** 2 - (1.0 - e ** 2) / (2.0 * e ** 3) * log
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    kp = e ** 4 * (beta0 - alpha0) / ((2.0 - e ** 2) * (2.0 * e ** 2 - (2.0 - e ** 2) * (beta0 - alpha0)))
    return k1, k2, kp
