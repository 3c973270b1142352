"""The feasible range a refused trim reports agrees with a dense sweep of trims (htauv and Slocum).

A request with no steady glide within the actuator limits names the range of the freed quantity (the
glide angle, else the speed) over the glides that keep the other requested quantity. Here that range
is checked against a dense sweep of the free actuator over its travel through the public API, and its
ends against trims just inside (which exist) and just outside (which do not).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from plant import GliderModel, TrimError, load_params
from plant.trim import steady_glide

SWEEP_POINTS = 401
"""Actuator positions of the independent sweep over each travel."""
ANGLE_TOL_DEG = 0.2
"""deg: the message's glide-angle range against the sweep (the sweep's step near a family end)."""
SPEED_TOL = 0.01
"""m/s: the same for a speed range."""
INSIDE_DEG, OUTSIDE_DEG = 0.05, 0.5
"""deg: trims this far inside the reported range exist, this far outside they do not."""

DEG = math.radians(1.0)

# (preset, refused request, actuator swept with the kept quantity: flag name and travel)
CASES = [
    ("htauv", {"glide_angle": 12 * DEG, "piston": 0.05}, "elevator"),
    ("htauv", {"glide_angle": 30 * DEG}, "piston"),  # the elevator defaults to 0
    ("htauv", {"glide_angle": 12 * DEG, "piston": -0.05, "climb": True}, "elevator"),
    ("htauv", {"glide_angle": 40 * DEG, "elevator": 10 * DEG}, "piston"),
    ("htauv", {"speed": 2.0, "piston": 0.05}, "elevator"),
    ("slocum", {"glide_angle": 80 * DEG, "net_buoyancy": 0.05}, "slider"),
    ("slocum", {"glide_angle": 75 * DEG, "net_buoyancy": -0.05, "climb": True}, "slider"),
    ("slocum", {"speed": 1.0, "net_buoyancy": 0.05}, "slider"),
]

_RANGE = re.compile(r"(?:lie between ([\d.]+) (deg|m/s) and ([\d.]+) (?:deg|m/s)|feasible range ([\d.]+)\.\."
                    r"([\d.]+) (deg|m/s))")


def _models() -> dict[str, GliderModel]:
    return {name: GliderModel(load_params(name)) for name in ("htauv", "slocum")}


MODELS = _models()


def reported_range(model: GliderModel, request: dict) -> tuple[float, float, str]:
    with pytest.raises(TrimError) as info:
        steady_glide(model, **request)
    match = _RANGE.search(str(info.value))
    assert match, str(info.value)
    if match.group(1):
        return float(match.group(1)), float(match.group(3)), match.group(2)
    return float(match.group(5)), float(match.group(6)), match.group(7)


def swept_range(model: GliderModel, request: dict, actuator: str) -> tuple[float, float]:
    """Min and max of the freed quantity over trims at SWEEP_POINTS positions of the actuator."""
    released = "zeta" if "glide_angle" in request else "V"
    kept = {k: v for k, v in request.items() if k not in ("glide_angle", "speed")}
    if actuator == "piston" and "elevator" not in kept:
        kept["elevator"] = 0.0
    state = {"elevator": "delta", "piston": "d_p", "slider": "r_p1"}[actuator]
    lo, hi = model.actuator_state_bounds[state]
    values = []
    for s in np.linspace(lo, hi, SWEEP_POINTS):
        try:
            trim = steady_glide(model, **kept, **{actuator: float(s)})
        except TrimError:
            continue
        values.append(math.degrees(abs(trim["zeta"])) if released == "zeta" else trim["V"])
    assert values, "the sweep found no glide"
    return min(values), max(values)


@pytest.mark.parametrize("preset, request_, actuator", CASES)
def test_reported_range_agrees_with_a_dense_sweep(preset, request_, actuator):
    model = MODELS[preset]
    lo, hi, unit = reported_range(model, request_)
    s_lo, s_hi = swept_range(model, request_, actuator)
    tol = ANGLE_TOL_DEG if unit == "deg" else SPEED_TOL
    assert abs(lo - s_lo) <= tol and abs(hi - s_hi) <= tol, (lo, hi, s_lo, s_hi)


@pytest.mark.parametrize("preset, request_, actuator", [c for c in CASES if "glide_angle" in c[1]])
def test_reported_ends_are_the_ends_of_the_feasible_glides(preset, request_, actuator):
    model = MODELS[preset]
    lo, hi, _ = reported_range(model, request_)
    kept = {k: v for k, v in request_.items() if k != "glide_angle"}
    for inside in (lo + INSIDE_DEG, hi - INSIDE_DEG):
        steady_glide(model, glide_angle=math.radians(inside), **kept)
    for outside in (lo - OUTSIDE_DEG, hi + OUTSIDE_DEG):
        with pytest.raises(TrimError):
            steady_glide(model, glide_angle=math.radians(outside), **kept)


def test_the_range_at_a_fixed_piston_covers_the_elevator_travel():
    """``htauv trim --glide-angle 12 --piston 0.05``: 12 deg is shallower than any glide at that piston."""
    lo, hi, _ = reported_range(MODELS["htauv"], {"glide_angle": 12 * DEG, "piston": 0.05})
    assert 16.4 < lo < 16.9 and 33.0 < hi < 33.5  # the preset's
