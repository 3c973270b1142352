"""A Myring hull: its radius along the axis and the integrals the coefficient estimates need.

The Myring profile (Myring, "A theoretical study of body drag in subcritical axisymmetric flow",
Aeronautical Quarterly 27, 1976; as Prestero 2001, eqs 2.1-2.2 writes it), with ``xi`` the distance aft
of the profile's nose (the hull itself starts ``nose_offset`` aft of it)::

    nose   r = D/2 (1 - ((xi - a) / a)^2)^(1/n)                                 0 <= xi <= a
    middle r = D/2                                                          a <= xi <= a + b
    tail   r = D/2 - (3D/(2c^2) - tan(theta)/c) s^2 + (D/c^3 - tan(theta)/c^2) s^3,  s = xi - a - b

Integrals are taken by :func:`scipy.integrate.quad` over the hull's own stations (``x = 0`` at the
nose tip), split where the profile changes piece.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import quad

from plant.geometry.schema import Hulls


class MyringHull:
    """One hull of :class:`~plant.geometry.schema.Hulls`; stations ``x`` (m) aft of its nose tip."""

    def __init__(self, hulls: Hulls) -> None:
        self.h = hulls
        self.length = hulls.length
        self._breaks = [p for p in (hulls.nose_length - hulls.nose_offset,
                                    hulls.nose_length + hulls.midbody_length - hulls.nose_offset)
                        if 0.0 < p < hulls.length]

    def radius(self, x: float) -> float:
        """Hull radius (m) at station ``x`` (m aft of the nose tip); 0 outside the hull."""
        h = self.h
        xi = x + h.nose_offset
        a, b, c, d = h.nose_length, h.midbody_length, h.tail_length, h.diameter
        if x < 0.0 or x > self.length:
            return 0.0
        if xi < a:
            return 0.5 * d * max(0.0, 1.0 - ((xi - a) / a) ** 2) ** (1.0 / h.nose_shape)
        if xi <= a + b:
            return 0.5 * d
        s = xi - a - b
        t = math.tan(h.tail_angle)
        return max(0.0, 0.5 * d - (1.5 * d / c ** 2 - t / c) * s ** 2 + (d / c ** 3 - t / c ** 2) * s ** 3)

    def area(self, x: float) -> float:
        """Cross-section area pi r^2 (m^2) at station ``x``."""
        return math.pi * self.radius(x) ** 2

    def integral(self, f: Callable[[float], float], start: float = 0.0, end: float | None = None) -> float:
        """``int f(x) dx`` over the stations ``[start, end]`` (the whole hull by default)."""
        end = self.length if end is None else end
        points = [p for p in self._breaks if start < p < end]
        value, _ = quad(f, start, end, points=points or None, limit=200)
        return float(value)

    @property
    def volume(self) -> float:
        """Displaced volume (m^3)."""
        return self.integral(self.area)

    @property
    def centroid(self) -> float:
        """Station of the volume's centroid (m aft of the nose tip): the hull's centre of buoyancy."""
        return self.integral(lambda x: x * self.area(x)) / self.volume

    @property
    def planform(self) -> float:
        """Projected (side) area ``int 2r dx`` (m^2)."""
        return self.integral(lambda x: 2.0 * self.radius(x))

    @property
    def wetted_area(self) -> float:
        """Wetted surface ``int 2 pi r sqrt(1 + r'^2) dx`` (m^2), the slope taken by differences on a
        fine grid of stations."""
        x = np.linspace(0.0, self.length, 4001)
        r = np.array([self.radius(v) for v in x])
        slope = np.gradient(r, x)
        return float(np.trapezoid(2.0 * math.pi * r * np.sqrt(1.0 + slope ** 2), x))

    def separation_station(self) -> float:
        """Hopkins' station ``x0 = 0.378 L + 0.527 x1`` (m), ``x1`` where ``dS/dx`` is most negative:
        aft of it the boundary layer no longer carries the slender-body lift (Hopkins, NACA RM A51C14,
        1951)."""
        x = np.linspace(0.0, self.length, 4001)
        s = np.array([self.area(v) for v in x])
        x1 = float(x[int(np.argmin(np.gradient(s, x)))])
        return min(self.length, 0.378 * self.length + 0.527 * x1)
