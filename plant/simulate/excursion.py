"""How far a run went outside the range its hydrodynamic coefficients were fitted over.

The coefficients of eqs 56-58 come from steady-flow data over a range of angles of attack and speeds
(``hydrodynamics.fit_alpha_max``, ``fit_speed_min``, ``fit_speed_max``; the seed's CFD: 12 deg and
0.25-1.5 m/s). Outside it the model extrapolates (up to the stall angle) or follows the
large-angle model; :func:`fitted_range_excursion` says for how long and how far a run did.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plant.hydro import fitted_range_text
from plant.params import Params


@dataclass(frozen=True)
class FittedRangeExcursion:
    """Time spent and extremes reached outside the fitted range.

    Attributes
    ----------
    time_outside : float
        Time (s) with ``|alpha|`` or ``V`` outside the fitted range (each sample counts until the next).
    time_alpha_outside, time_speed_outside : float
        The same for ``|alpha|`` alone and ``V`` alone (s).
    alpha_max : float
        Largest ``|alpha|`` (rad) reached beyond the fitted angle; NaN if never beyond.
    speed_min, speed_max : float
        Lowest speed below and highest above the fitted speeds (m/s); NaN if never there.
    alpha_range : float
        The fitted ``|alpha|`` limit (rad).
    speed_range : tuple of float
        The fitted speeds ``(low, high)`` (m/s).
    """

    time_outside: float
    time_alpha_outside: float
    time_speed_outside: float
    alpha_max: float
    speed_min: float
    speed_max: float
    alpha_range: float
    speed_range: tuple[float, float]

    @property
    def inside(self) -> bool:
        """True if the run never left the fitted range."""
        return self.time_outside == 0.0

    def as_dict(self) -> dict[str, float | list[float] | None]:
        """Plain data (SI units; None where never outside)."""
        def num(v: float) -> float | None:
            return None if math.isnan(v) else float(v)

        return {"time_outside": self.time_outside, "time_alpha_outside": self.time_alpha_outside,
                "time_speed_outside": self.time_speed_outside, "alpha_max": num(self.alpha_max),
                "speed_min": num(self.speed_min), "speed_max": num(self.speed_max),
                "alpha_range": self.alpha_range, "speed_range": list(self.speed_range)}

    def describe(self) -> str:
        """One line, angles in degrees."""
        fitted = fitted_range_text(self.alpha_range, *self.speed_range)
        if self.inside:
            return f"within the fitted range ({fitted}) throughout"
        parts = []
        if self.time_alpha_outside:
            parts.append(f"|alpha| up to {math.degrees(self.alpha_max):.1f} deg for {self.time_alpha_outside:.3g} s")
        if not math.isnan(self.speed_min):
            parts.append(f"V down to {self.speed_min:.3g} m/s")
        if not math.isnan(self.speed_max):
            parts.append(f"V up to {self.speed_max:.3g} m/s")
        if self.time_speed_outside:
            parts.append(f"speed outside for {self.time_speed_outside:.3g} s")
        return f"outside the fitted range ({fitted}) for {self.time_outside:.3g} s: " + ", ".join(parts)


def fitted_range_excursion(params: Params, t: np.ndarray, alpha: np.ndarray, V: np.ndarray,
                           last_duration: float = 0.0) -> FittedRangeExcursion:
    """The excursion of a run with samples at times ``t`` (s) of ``alpha`` (rad) and ``V`` (m/s), shape (n,).

    Each sample counts from its time to the next one's; the last for ``last_duration`` seconds.
    """
    h = params.hydrodynamics
    t, alpha, V = (np.asarray(a, dtype=float).ravel() for a in (t, alpha, V))
    dt = np.append(np.diff(t), last_duration) if t.size else np.zeros(0)
    beyond = np.abs(alpha) > h.fit_alpha_max
    slow, fast = V < h.fit_speed_min, V > h.fit_speed_max
    outside = beyond | slow | fast

    def extreme(mask: np.ndarray, values: np.ndarray, pick) -> float:
        return float(pick(values[mask])) if mask.any() else math.nan

    return FittedRangeExcursion(
        time_outside=float(np.sum(dt[outside])), time_alpha_outside=float(np.sum(dt[beyond])),
        time_speed_outside=float(np.sum(dt[slow | fast])), alpha_max=extreme(beyond, np.abs(alpha), np.max),
        speed_min=extreme(slow, V, np.min), speed_max=extreme(fast, V, np.max), alpha_range=h.fit_alpha_max,
        speed_range=(h.fit_speed_min, h.fit_speed_max))
