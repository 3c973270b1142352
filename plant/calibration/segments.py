"""Steady dives and climbs of a flight log: where the vehicle glides as a steady glide would.

The rule (:class:`SegmentRule`, every threshold a field):

1. *Holds*: runs of samples over which the buoyancy state stays within ``buoyancy_tol`` (a fraction of its
   travel) of the run's first sample, the vehicle is deeper than ``min_depth`` and, where thrust is logged,
   the thrusters are off (``|thrust| <= thrust_tol``). The moves of the buoyancy engine, the surface and the
   propelled stretches lie between holds.
2. The first ``settle`` seconds of each hold are dropped: the glide has not settled yet. What is left must
   last ``min_duration`` seconds and hold at least :data:`MIN_SEGMENT_SAMPLES` samples.
3. It must be steady: the pitch's (and a logged elevator's) standard deviation at most ``pitch_tol``, the
   depth rates of its two halves (straight-line fits) within ``rate_tol`` of each other, and the mean
   depth rate at least ``min_rate`` in magnitude (away from the inflections, where dives turn into climbs).

Each segment keeps its measured means; its vertical speed is the slope of a straight line through its
depths, with that slope's standard error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plant.calibration.log import FlightLog
from plant.errors import ParameterError
from plant.model import GliderModel

MIN_SEGMENT_SAMPLES = 10
"""Fewest samples of a segment."""


@dataclass(frozen=True)
class SegmentRule:
    """Thresholds of the steady-segment rule (module docstring), SI units.

    Attributes
    ----------
    settle : float
        Time dropped at the start of each hold (s).
    min_duration : float
        Shortest segment after that (s).
    buoyancy_tol : float
        Largest change of the buoyancy state within a hold, as a fraction of its travel.
    pitch_tol : float
        Largest standard deviation of the pitch (and the elevator) over a segment (rad).
    rate_tol : float
        Largest difference of the depth rates of a segment's two halves (m/s).
    min_rate : float
        Smallest mean depth rate magnitude (m/s).
    min_depth : float
        Shallowest depth of a hold's samples (m).
    thrust_tol : float
        Largest thrust magnitude of a glide (N), where thrust is logged.
    """

    settle: float = 120.0
    min_duration: float = 120.0
    buoyancy_tol: float = 0.01
    pitch_tol: float = math.radians(1.0)
    rate_tol: float = 0.01
    min_rate: float = 0.02
    min_depth: float = 2.0
    thrust_tol: float = 0.01

    def __post_init__(self) -> None:
        for name in ("settle", "min_depth", "min_rate"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0.0):
                raise ParameterError(f"The '{name}' threshold must be in [0, inf). Got {getattr(self, name)!r} "
                                     "instead.")
        for name in ("min_duration", "buoyancy_tol", "pitch_tol", "rate_tol", "thrust_tol"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0.0):
                raise ParameterError(f"The '{name}' threshold must be in (0, inf). Got {getattr(self, name)!r} "
                                     "instead.")

    def describe(self) -> str:
        """The rule in one sentence, with its thresholds."""
        return (f"buoyancy state within {100 * self.buoyancy_tol:g} % of its travel, deeper than "
                f"{self.min_depth:g} m, thrusters off; the first {self.settle:g} s of each hold dropped; at least "
                f"{self.min_duration:g} s left; pitch and elevator standard deviation <= "
                f"{math.degrees(self.pitch_tol):g} deg; the depth rates of the two halves within "
                f"{self.rate_tol:g} m/s; |depth rate| >= {self.min_rate:g} m/s")


@dataclass(frozen=True)
class Segment:
    """One steady dive or climb of a log: its span and measured means (SI units).

    Attributes
    ----------
    start, end : float
        First and last sample time (s).
    samples : int
        Number of samples.
    depth : float
        Mean depth (m).
    buoyancy : float
        Mean buoyancy state.
    rate, rate_se : float
        Vertical speed (m/s, positive down) and its standard error from the straight-line fit.
    pitch : float
        Mean pitch (rad).
    elevator : float
        Mean elevator angle (rad; 0 where not logged).
    speed : float
        Mean speed through the water (m/s; NaN where not logged).
    density : float
        Mean logged density (kg/m^3; NaN where not logged).
    """

    start: float
    end: float
    samples: int
    depth: float
    buoyancy: float
    rate: float
    rate_se: float
    pitch: float
    elevator: float
    speed: float
    density: float

    @property
    def climb(self) -> bool:
        """Whether the vehicle rises (the depth rate is negative)."""
        return self.rate < 0.0


def _holds(log: FlightLog, model: GliderModel, rule: SegmentRule) -> list[tuple[int, int]]:
    """``(first, last + 1)`` sample index of each hold (rule step 1)."""
    lo, hi = model.actuator_state_bounds[model.buoyancy_state]
    tol = rule.buoyancy_tol * (hi - lo)
    ok = log.z >= rule.min_depth
    if "thrust" in log.optional:
        ok &= np.abs(log.optional["thrust"]) <= rule.thrust_tol
    holds = []
    k, n = 0, len(log)
    while k < n:
        if not ok[k]:
            k += 1
            continue
        j = k + 1
        while j < n and ok[j] and abs(log.buoyancy[j] - log.buoyancy[k]) <= tol:
            j += 1
        holds.append((k, j))
        k = j
    return holds


def _line(t: np.ndarray, z: np.ndarray) -> tuple[float, float]:
    """Slope of the least-squares line through ``(t, z)`` and its standard error."""
    tc = t - t.mean()
    sxx = float(tc @ tc)
    slope = float(tc @ (z - z.mean())) / sxx
    resid = z - z.mean() - slope * tc
    return slope, math.sqrt(float(resid @ resid) / max(t.size - 2, 1) / sxx)


def _mean(log: FlightLog, name: str, k0: int, k1: int, default: float) -> float:
    """Mean of an optional column over samples ``k0:k1``, or ``default`` if the log has not the column."""
    return float(np.mean(log.optional[name][k0:k1])) if name in log.optional else default


def find_segments(log: FlightLog, model: GliderModel, rule: SegmentRule | None = None) -> list[Segment]:
    """The steady dives and climbs of a log, by the rule of the module docstring (default ``SegmentRule()``),
    in time order."""
    rule = SegmentRule() if rule is None else rule
    out = []
    for k0, k1 in _holds(log, model, rule):
        k0 = int(np.searchsorted(log.t, log.t[k0] + rule.settle, side="left"))
        if k1 - k0 < MIN_SEGMENT_SAMPLES or log.t[k1 - 1] - log.t[k0] < rule.min_duration:
            continue
        t, z = log.t[k0:k1], log.z[k0:k1]
        angles = [log.theta[k0:k1]] + ([log.optional["delta"][k0:k1]] if "delta" in log.optional else [])
        if max(float(np.std(a)) for a in angles) > rule.pitch_tol:
            continue
        half = (k1 - k0) // 2
        rate, rate_se = _line(t, z)
        first, _ = _line(t[:half], z[:half])
        second, _ = _line(t[half:], z[half:])
        if abs(first - second) > rule.rate_tol or abs(rate) < rule.min_rate:
            continue
        out.append(Segment(start=float(t[0]), end=float(t[-1]), samples=int(k1 - k0), depth=float(np.mean(z)),
                           buoyancy=float(np.mean(log.buoyancy[k0:k1])), rate=rate, rate_se=rate_se,
                           pitch=float(np.mean(log.theta[k0:k1])), elevator=_mean(log, "delta", k0, k1, 0.0),
                           speed=_mean(log, "u_water", k0, k1, math.nan),
                           density=_mean(log, "rho", k0, k1, math.nan)))
    return out
