"""Property-based checks (hypothesis) of the plant: trims over the feasible region, dive/climb mirror,
and parameter validation of any corrupted value."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from plant.errors import ParameterError, TrimError
from plant.params import load_params, parameter_specs, params_from_dict, params_to_dict
from plant.trim import TRIM_RESIDUAL_TOL, steady_glide

# derandomize: the same examples on every run, so CI is reproducible
FAST = settings(max_examples=40, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


@FAST
@given(glide_deg=st.floats(15.0, 45.0), piston=st.floats(0.045, 0.06))
def test_any_reachable_glide_trims_and_mirrors(htauv_model, glide_deg, piston):
    try:
        dive = steady_glide(htauv_model, glide_angle=math.radians(glide_deg), piston=piston)
    except TrimError as exc:
        # the only reason a glide in this range may fail: the elevator would pass its limit
        assert "elevator angle limit" in str(exc)
        return
    climb = steady_glide(htauv_model, glide_angle=math.radians(glide_deg), piston=-piston, climb=True)
    assert max(dive.residual, climb.residual) <= TRIM_RESIDUAL_TOL
    assert dive["zeta"] == pytest.approx(-math.radians(glide_deg), abs=1e-12)
    for name in ("theta", "alpha", "delta", "m_0", "v3"):
        assert climb[name] == pytest.approx(-dive[name], rel=1e-7, abs=1e-12)
    assert climb["V"] == pytest.approx(dive["V"], rel=1e-9)
    assert 0.25 <= dive["V"] <= 1.5  # the seed's CFD speed range


@FAST
@given(speed=st.floats(0.2, 0.6), glide_deg=st.floats(15.0, 45.0))
def test_slocum_glides_meet_their_own_balance(slocum_model, speed, glide_deg):
    trim = steady_glide(slocum_model, glide_angle=math.radians(glide_deg), speed=speed)
    assert trim.residual <= TRIM_RESIDUAL_TOL
    # wind-frame force balance: |m_0| g = V^2 sqrt(CL^2 + CD^2) (seed eqs 56-57 at delta = 0)
    h = slocum_model.params.hydrodynamics
    a = trim["alpha"]
    lift, drag = (h.KL0 + h.KL * a) * speed ** 2, (h.KD0 + h.KD * a * a) * speed ** 2
    assert abs(trim["m_0"]) * slocum_model.params.environment.g == pytest.approx(math.hypot(lift, drag), rel=1e-9)


_NUMERIC_KEYS = [(s.section, s.key) for s in parameter_specs(load_params("htauv"))]


@FAST
@given(key=st.sampled_from(_NUMERIC_KEYS),
       bad=st.sampled_from([math.nan, math.inf, -math.inf, "1.0", None, True, [1.0]]))
def test_any_corrupted_value_names_its_key(htauv_model, key, bad):
    data = params_to_dict(htauv_model.params)
    sec, name = key
    data[sec][name] = bad
    with pytest.raises(ParameterError, match=rf"'{sec}\.{name}'"):
        params_from_dict(data)


@FAST
@given(key=st.sampled_from(_NUMERIC_KEYS), value=st.floats(allow_nan=False, allow_infinity=False))
def test_any_finite_value_is_accepted_or_refused_by_name(htauv_model, key, value):
    data = params_to_dict(htauv_model.params)
    sec, name = key
    data[sec][name] = value
    try:
        params = params_from_dict(data)
    except ParameterError as exc:
        # the key itself, or (for a cross-field check) the pair of keys it belongs to
        assert f"'{sec}.{name}'" in str(exc) or (sec == "piston" and "'piston.stroke_" in str(exc))
        return
    assert getattr(getattr(params, sec), name) == value
    assert np.isfinite(value)
