"""Why a requested glide does not exist, and what the request can reach instead.

Messages name the limit in the way and the range of the freed quantity over the family of glides
that keeps the other one (:func:`boundary`), found by following the family over each free
actuator's travel within every limit.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from plant.model import GliderModel
from plant.trim.point import TrimPoint
from plant.trim.solve import solve_unbounded, violated_limit

BOUNDARY_SWEEP = 25
"""Actuator positions over each travel at which :func:`_boundary` solves the family of glides."""
BOUNDARY_BISECTIONS = 12
"""Bisection steps that locate where the family of glides ends inside a travel (2^-12 of it)."""


def _family(model: GliderModel, kept: dict[str, float], release: str, name: str, lo: float, hi: float,
            climb: bool, depth: float) -> list[tuple[float, float, TrimPoint]]:
    """Glides that keep ``kept`` with the actuator ``name`` at positions over ``[lo, hi]``, within every
    limit: ``(position, released quantity, trim)``; where the family ends inside the travel, its end
    is located by bisection."""

    def solve(position: float) -> TrimPoint | None:
        trim = solve_unbounded(model, dict(kept, **{name: position}), climb, depth)
        return trim if trim is not None and violated_limit(model, trim) is None else None

    grid = np.linspace(lo, hi, BOUNDARY_SWEEP)
    trims = [solve(float(s)) for s in grid]
    found = [(float(s), t[release], t) for s, t in zip(grid, trims) if t is not None]
    for k in range(len(grid) - 1):
        if (trims[k] is None) == (trims[k + 1] is None):
            continue
        good, bad = (grid[k], grid[k + 1]) if trims[k] is not None else (grid[k + 1], grid[k])
        best = trims[k] if trims[k] is not None else trims[k + 1]
        for _ in range(BOUNDARY_BISECTIONS):
            mid = 0.5 * (good + bad)
            trim = solve(float(mid))
            if trim is None:
                bad = mid
            else:
                good, best = mid, trim
        if best is not None:
            found.append((float(good), best[release], best))
    return found


@dataclass(frozen=True)
class _Reach:
    """What a request can reach within the actuator limits (see :func:`_reach`)."""

    release: str
    """The quantity freed: ``"zeta"`` (glide angle), ``"V"`` (speed) or ``"theta"`` (pitch)."""
    low: float
    high: float
    """Range the family covers (a glide angle as a magnitude, rad; a speed, m/s; a pitch, rad)."""
    kept: str
    """The other requested quantity, as text (``"piston d_p 0.05 m"``)."""
    at_limit: str
    """``"at the <limit> limit (<actuator>) the <quantity> is <value>"`` nearest the request, or ``""``."""

    def value(self, v: float) -> str:
        if self.release == "theta":
            return f"{math.degrees(v) + 0.0:.2f} deg"  # + 0.0: no "-0.00"
        return f"{math.degrees(abs(v)):.2f} deg" if self.release == "zeta" else f"{v:.4g} m/s"

    def between(self) -> str:
        plural = {"zeta": "glide angles", "V": "speeds", "theta": "pitches"}[self.release]
        return f"feasible {plural} lie between {self.value(self.low)} and {self.value(self.high)} with {self.kept}"

    def span(self) -> str:
        unit = " m/s" if self.release == "V" else " deg"
        return (f"feasible range {self.value(self.low).removesuffix(unit)}..{self.value(self.high)} "
                f"with {self.kept}")


def reach(model: GliderModel, fixed: dict[str, float], climb: bool, depth: float = 0.0) -> _Reach | None:
    """Free one of the requested quantities (the glide angle, else the speed, else the pitch), keep the
    other, and follow the family of glides over the travel of each free actuator within every limit.
    None if nothing is freed or no glide of the family exists."""
    release = next((n for n in ("zeta", "V", "theta") if n in fixed), None)
    if release is None:
        return None
    kept = {n: v for n, v in fixed.items() if n != release}
    found = []
    for name, (lo, hi) in model.glide_actuator_bounds.items():
        if name in fixed:
            continue
        for position, reached, _ in _family(model, kept, release, name, lo, hi, climb, depth):
            at_limit = name if position in (lo, hi) else ""
            found.append((abs(reached - fixed[release]), at_limit, position, reached))
    if not found:
        return None
    values = [abs(r) if release == "zeta" else r for _, _, _, r in found]  # glide angles as magnitudes
    reach = _Reach(release, min(values), max(values), ", ".join(describe(model, n, v) for n, v in kept.items()), "")
    at_limits = [f for f in found if f[1]]
    if at_limits:
        _, name, limit, reached = min(at_limits)
        label = {"zeta": "glide angle", "V": "speed", "theta": "pitch"}[release]
        reach = dataclasses.replace(reach, at_limit=f"at the {LIMIT_NAMES[name]} limit "
                                                    f"({describe(model, name, limit)}) the {label} is "
                                                    f"{reach.value(reached)}")
    return reach


def boundary(model: GliderModel, fixed: dict[str, float], climb: bool, depth: float = 0.0) -> str:
    """The reach of the request as text: the value at the limit nearest the request and the range
    the family of glides covers."""
    found = reach(model, fixed, climb, depth)
    if found is None:
        return "no steady glide exists for these values within the actuator limits" if (
            "zeta" in fixed or "V" in fixed or "theta" in fixed) else ""
    return "; ".join(t for t in (found.at_limit, found.between()) if t)


def fmt(model: GliderModel, name: str, value: float) -> str:
    if name == "zeta":
        return f"{math.degrees(abs(value)):.4g} deg"
    if name in ("alpha", "delta", "theta"):
        return f"{math.degrees(value):.4g} deg"
    unit = {"V": "m/s"}.get(name) or model.states[model.state_index(name)].unit
    return f"{value:.4g} {unit}"


def describe(model: GliderModel, name: str, value: float) -> str:
    label = {"zeta": "glide angle", "V": "speed", "theta": "pitch", "d_p": "piston d_p", "delta": "elevator",
             "r_p1": "sliding mass r_p1", "m_b": "ballast m_b"}[name]
    text = f"{label} {fmt(model, name, value)}"
    if name == model.buoyancy_state:
        text += f" (net buoyancy {model.net_buoyancy(value):.4g} kg)"
    return text


LIMIT_NAMES = {"d_p": "piston stroke", "delta": "elevator angle", "r_p1": "sliding-mass travel",
                "m_b": "ballast capacity"}
