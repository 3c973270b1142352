"""Steady glides: residuals over a grid, the published Slocum equilibrium, limits and refusals."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from plant.errors import ParameterError, TrimError
from plant.simulate import simulate
from plant.trim import TRIM_RESIDUAL_TOL, min_glide_angle, steady_glide

GRID_DEG = range(15, 46, 5)
SLOCUM_REL_TOL = 0.005  # acceptance check 2: within 0.5 %
DRIFT_TOL = 1e-8  # acceptance check 4


def grid_outcomes(model, **fixed):
    """Trim every grid point, dive and climb; return (successes, limit errors)."""
    ok, limited = [], []
    for deg in GRID_DEG:
        for climb in (False, True):
            kwargs = dict(fixed)
            for key in ("piston", "net_buoyancy"):
                if key in kwargs and climb:
                    kwargs[key] = -kwargs[key]
            try:
                trim = steady_glide(model, glide_angle=math.radians(deg), climb=climb, **kwargs)
            except TrimError as exc:
                limited.append(str(exc))
                continue
            ok.append(trim)
    return ok, limited


@pytest.mark.parametrize("fixed", [{"piston": 0.06}, {"piston": 0.045}, {"speed": 0.5}, {}],
                         ids=["full-stroke", "3/4-stroke", "speed-0.5", "elevator-0"])
def test_htauv_grid_residual_or_named_limit(htauv_model, fixed):
    ok, limited = grid_outcomes(htauv_model, **fixed)
    assert ok, "at least the shallow end of the grid trims"
    for trim in ok:
        assert trim.residual <= TRIM_RESIDUAL_TOL
        assert trim["piston_speed_cmd"] == 0.0 and trim["delta_cmd"] == trim["delta"]
    for message in limited:
        assert re.search(r"(piston stroke|elevator angle) limit", message), message


def test_htauv_full_stroke_reaches_whole_grid(htauv_model):
    # A property of the preset: at full stroke its elevator spans the glides from 20 to 35 deg (the bare
    # full-stroke glide is 19.95 deg; 15 deg needs more than the travel, 40 deg pitches past any glide).
    ok, limited = grid_outcomes(htauv_model, piston=0.06)
    reached = sorted({round(math.degrees(-t["zeta"] if not t.climb else t["zeta"])) for t in ok})
    assert reached == [20, 25, 30, 35] and len(ok) == 8 and len(limited) == 2 * len(GRID_DEG) - 8
    for trim in ok:
        # beyond the 19.95 deg of the bare full-stroke glide the elevator is positive while diving,
        # negative while surfacing
        assert np.sign(trim["delta"]) == (-1 if trim.climb else 1)


@pytest.mark.parametrize("speed", [0.3, 0.5])
def test_slocum_grid_residual(slocum_model, speed):
    ok, limited = grid_outcomes(slocum_model, speed=speed)
    assert len(ok) == 2 * len(GRID_DEG) and not limited
    assert max(t.residual for t in ok) <= TRIM_RESIDUAL_TOL


def test_slocum_beyond_ballast_raises_named_limit(slocum_model):
    with pytest.raises(TrimError, match=r"ballast capacity limit"):
        steady_glide(slocum_model, glide_angle=math.radians(45), speed=1.5)


def test_slocum_published_equilibrium(glide_trims):
    # Leonard-Graver Slocum-like glider, 25 deg dive at 0.3 m/s.
    _, trim = glide_trims["slocum-dive"]
    assert math.degrees(trim["alpha"]) == pytest.approx(2.023, rel=SLOCUM_REL_TOL)
    assert trim["m_0"] == pytest.approx(0.0473, rel=SLOCUM_REL_TOL)
    assert math.degrees(trim["theta"]) == pytest.approx(-22.98, rel=SLOCUM_REL_TOL)
    assert trim["r_p1"] * 100 == pytest.approx(1.983, rel=SLOCUM_REL_TOL)
    _, climb = glide_trims["slocum-climb"]
    for name in ("alpha", "m_0", "theta", "r_p1", "zeta"):
        assert climb[name] == pytest.approx(-trim[name], rel=1e-9)


def test_trim_stays_trimmed(htauv_model, slocum_model):
    for model, kwargs in ((htauv_model, {"piston": 0.05}), (slocum_model, {"speed": 0.3})):
        for climb in (False, True):
            kw = dict(kwargs)
            if "piston" in kw and climb:
                kw["piston"] = -kw["piston"]
            trim = steady_glide(model, glide_angle=math.radians(25), climb=climb, depth=500.0, **kw)
            res = simulate(model, trim.x, np.linspace(0, 100, 101), trim.u, rtol=1e-12, atol=1e-14)
            steady = [model.state_index(n) for n in model.steady_states]
            drift = np.abs(res.x[:, steady] - trim.x[steady]).max()
            assert drift < DRIFT_TOL


def test_shallow_glide_reports_feasible_range(htauv_model):
    zmin = math.degrees(min_glide_angle(htauv_model, 0.0))
    assert 5 < zmin < 15
    with pytest.raises(TrimError, match=rf"shallowest the hydrodynamics allow .* is {zmin:.2f} deg.*feasible range"):
        steady_glide(htauv_model, glide_angle=math.radians(zmin - 1), elevator=0.0)


def test_unreachable_glide_names_limit_and_range(htauv_model):
    with pytest.raises(TrimError, match=r"piston stroke limit .* 19\.9\d deg; feasible glide angles lie between"):
        steady_glide(htauv_model, glide_angle=math.radians(30))


def test_piston_beyond_stroke_is_refused(htauv_model):
    with pytest.raises(TrimError, match=r"piston stroke limit \[-0\.06 m, 0\.06 m\]"):
        steady_glide(htauv_model, net_buoyancy=1.5, elevator=0.0)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"glide_angle": 0.4, "speed": 0.5, "elevator": 0.0}, ParameterError, r"exactly 2 fixed quantities.*got 3"),
    ({}, ParameterError, r"exactly 2 fixed quantities.*got 0: none"),
    ({"glide_angle": -0.4}, ParameterError, r"'glide_angle' argument must be in \(0\.0, 1\.57"),
    ({"glide_angle": math.nan}, ParameterError, r"'glide_angle' argument must be a finite number"),
    ({"speed": 0.0, "glide_angle": 0.4}, ParameterError, r"'speed' argument must be in"),
    ({"slider": 0.01, "glide_angle": 0.4}, ParameterError, r"'slider' applies to the slocum kind"),
    ({"net_buoyancy": 0.5, "piston": 0.01}, ParameterError, r"not both"),
    ({"net_buoyancy": -0.5, "elevator": 0.0}, TrimError, r"rises: it cannot dive \(pass climb=True\)"),
    ({"net_buoyancy": 0.0, "elevator": 0.0}, TrimError, r"zero net buoyancy"),
])
def test_bad_requests(htauv_model, kwargs, error, match):
    with pytest.raises(error, match=match):
        steady_glide(htauv_model, **kwargs)


def test_slocum_refuses_elevator(slocum_model):
    with pytest.raises(ParameterError, match="no elevator"):
        steady_glide(slocum_model, glide_angle=0.4, elevator=0.1)


def test_any_two_quantities(htauv_model):
    ref = steady_glide(htauv_model, glide_angle=math.radians(25), piston=0.05)
    for kwargs in ({"glide_angle": math.radians(25), "speed": ref["V"]},
                   {"piston": 0.05, "elevator": ref["delta"]},
                   {"speed": ref["V"], "elevator": ref["delta"]},
                   {"glide_angle": math.radians(25), "elevator": ref["delta"]}):
        other = steady_glide(htauv_model, **kwargs)
        np.testing.assert_allclose(other.x, ref.x, atol=1e-8)


def test_full_stroke_glides_within_cfd_range(htauv_model):
    # The preset's full-stroke glides fall in the seed's CFD ranges (0.25-1.5 m/s, |alpha| <= 12 deg)
    # for elevator deflections up to 15 deg (a property of the geometry's vehicle).
    for climb in (False, True):
        sign = -1.0 if climb else 1.0
        for deg in (0.0, 5.0, 10.0, 15.0):  # at 16.6 deg the full-stroke glide reaches alpha = 0
            trim = steady_glide(htauv_model, piston=sign * 0.06, elevator=sign * math.radians(deg), climb=climb)
            assert 0.25 <= trim["V"] <= 1.5
            assert abs(math.degrees(trim["alpha"])) <= 12.0
