"""Simulation: inputs as table or feedback, surfacing, CSV, integrator choices, bad arguments."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from plant.errors import DataError, ParameterError
from plant.input_table import read_input_table, sample_input_table
from plant.simulate import simulate, step_function
from plant.trim import steady_glide

RK4_VS_CVODES_TOL = 1e-6


@pytest.fixture(scope="module")
def dive(htauv_model):
    return steady_glide(htauv_model, glide_angle=math.radians(25), piston=0.05, depth=30.0)


def test_feedback_equals_table(htauv_model, dive):
    t = np.linspace(0, 60, 61)
    u = np.tile(dive.u, (t.size, 1))
    u[t >= 10, 0] += 0.05
    table = simulate(htauv_model, dive.x, t, u)
    fb = simulate(htauv_model, dive.x, t, lambda tk, xk: u[round(tk)])
    np.testing.assert_allclose(fb.x, table.x, atol=1e-7)


def test_rk4_is_fourth_order(htauv_model, dive):
    # Halving the step of a 4th-order method cuts its error about 16-fold.
    u = dive.u + np.array([0.02, 0.0, 0.0])
    ref = simulate(htauv_model, dive.x, [0.0, 20.0], u, rtol=1e-12, atol=1e-14).x[-1]
    errors = []
    for substeps in (200, 400):
        F = step_function(htauv_model, 20.0, method="rk4", substeps=substeps)
        errors.append(np.abs(np.asarray(F(dive.x, u, htauv_model.p0)).ravel() - ref).max())
    assert errors[1] < RK4_VS_CVODES_TOL
    assert 12 < errors[0] / errors[1] < 20


def test_step_function_matches_simulate(htauv_model, dive):
    u = dive.u + np.array([0.03, 0.0, 0.0])
    F = step_function(htauv_model, 0.5)
    x1 = np.asarray(F(dive.x, u, htauv_model.p0)).ravel()
    ref = simulate(htauv_model, dive.x, [0.0, 0.5], u).x[-1]
    np.testing.assert_allclose(x1, ref, atol=1e-9)


def test_surfacing_ends_run(htauv_model):
    climb = steady_glide(htauv_model, glide_angle=math.radians(25), piston=-0.05, climb=True, depth=10.0)
    res = simulate(htauv_model, climb.x, np.linspace(0, 300, 301), climb.u)
    assert res.surfaced
    assert res["z"][-1] <= 0 < res["z"][-2]
    assert res.t[-1] < 300
    fb = simulate(htauv_model, climb.x, np.linspace(0, 300, 301), lambda t, x: climb.u)
    assert fb.surfaced and fb.t[-1] == res.t[-1]


def test_dive_from_surface_is_not_surfacing(htauv_model, dive):
    x0 = dive.x.copy()
    x0[1] = 0.0
    res = simulate(htauv_model, x0, np.linspace(0, 10, 11), dive.u)
    assert not res.surfaced and res.t[-1] == 10


def test_csv_has_named_columns(htauv_model, dive, tmp_path):
    res = simulate(htauv_model, dive.x, np.linspace(0, 5, 6), dive.u)
    path = res.to_csv(tmp_path / "run.csv")
    with path.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["t [s]", "x [m]", "z [m]"]
    assert "V [m/s]" in rows[0] and "delta_cmd [rad]" in rows[0]
    assert len(rows) == 7
    assert float(rows[-1][rows[0].index("theta [rad]")]) == pytest.approx(res["theta"][-1])


def test_plot_has_six_panels(htauv_model, dive, tmp_path):
    res = simulate(htauv_model, dive.x, np.linspace(0, 5, 6), dive.u)
    fig = res.plot(tmp_path / "run.png", label="dive")
    assert len(fig.axes) == 6 and (tmp_path / "run.png").stat().st_size > 10_000


@pytest.mark.parametrize("kwargs, match", [
    ({"t_grid": [0.0]}, "at least 2 points"),
    ({"t_grid": [0.0, 1.0, 1.0]}, r"strictly increasing\. Got t\[1\] = 1\.0 then t\[2\] = 1\.0"),
    ({"t_grid": [0.0, math.nan]}, "finite"),
    ({"inputs": np.zeros(2)}, r"inputs must have 3 entries \(delta_cmd, piston_speed_cmd, thrust_cmd\)\. Got 2"),
    ({"inputs": np.zeros((5, 3))}, r"inputs must have shape .* Got \(5, 3\)"),
    ({"inputs": np.array([math.nan, 0.0, 0.0])}, "inputs must be finite"),
    ({"x0": np.zeros(7)}, r"x0 must have 12 entries .* Got 7"),
    ({"rtol": -1.0}, "'rtol' argument must be a positive number"),
    ({"method": "euler"}, "'method' argument must be 'cvodes' or 'rk4'"),
])
def test_bad_arguments(htauv_model, dive, kwargs, match):
    args = {"x0": dive.x, "t_grid": [0.0, 1.0, 2.0], "inputs": dive.u}
    args.update(kwargs)
    extra = {k: args.pop(k) for k in ("rtol", "method") if k in args}
    with pytest.raises(ParameterError, match=match):
        simulate(htauv_model, args["x0"], args["t_grid"], args["inputs"], **extra)


def test_input_table_round_trip(htauv_model, tmp_path):
    path = tmp_path / "u.csv"
    path.write_text("t [s],delta_cmd [rad],piston_speed_cmd [m/s]\n0,0.1,0\n10,0.2,0.001\n")
    t, u = read_input_table(path, htauv_model)
    np.testing.assert_array_equal(t, [0, 10])  # by construction: parsed decimals, held values copied
    held = sample_input_table(t, u, np.array([0.0, 5.0, 10.0, 20.0]))
    np.testing.assert_array_equal(held[:, 0], [0.1, 0.1, 0.2, 0.2])


@pytest.mark.parametrize("text, match", [
    ("", "empty"),
    ("t,delta_cmd\n0,1\n", r"line 1: header lacks column\(s\) piston_speed_cmd"),
    ("t,delta_cmd,piston_speed_cmd,elevator\n0,0,0,0\n", r"unknown \['elevator'\]"),
    ("t,delta_cmd,piston_speed_cmd\n", "no data rows"),
    ("t,delta_cmd,piston_speed_cmd\n0,abc,0\n", r"line 2, column 'delta_cmd': expected a number, got 'abc'"),
    ("t,delta_cmd,piston_speed_cmd\n0,nan,0\n", r"line 2, column 'delta_cmd': value 'nan' is not finite"),
    ("t,delta_cmd,piston_speed_cmd\n0,0\n", "line 2: 2 cells, expected 3"),
    ("t,delta_cmd,piston_speed_cmd\n5,0,0\n1,0,0\n", "strictly increasing; line 3 has t = 1.0 after t = 5.0"),
])
def test_input_table_errors(htauv_model, tmp_path, text, match):
    path = tmp_path / "u.csv"
    path.write_text(text)
    with pytest.raises(DataError, match=match):
        read_input_table(path, htauv_model)
    with pytest.raises(DataError, match="no such input table"):
        read_input_table(tmp_path / "missing.csv", htauv_model)
