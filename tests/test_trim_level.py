"""Propelled level flight and hover trims: residuals, the thrust against the hydrodynamics, the pitch of
least thrust, and the fastest level flight where the thrust limit binds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant import GliderModel, ParameterError, TrimError, load_params
from plant.trim import TRIM_RESIDUAL_TOL, hover, max_level_speed, steady_level

DEPTHS = (0.0, 30.0, 150.0)
"""Depths (m) of the grid."""
SPEEDS = (0.3, 0.7, 1.0, 1.2)
"""Level speeds (m/s) of the grid, up to near the fastest (1.29 m/s with the preset's 10 N)."""
PITCHES_DEG = (None, -1.0, 1.0)
"""Pitches of the grid (deg); None: the pitch of least thrust."""

STRATIFIED_GRADIENT = 0.05
"""Density gradient (kg/m^4) of the stratified column: the neutral piston moves with depth, so depth
matters (a uniform column makes every depth the same trim)."""

THRUST_BALANCE_TOL = 1e-9
"""|thrust - (D cos(alpha) - L sin(alpha) + m_0 g sin(theta))| (N): the surge balance of eqs 42-45 at q = 0
with L, D of seed eqs 56-57, to round-off of the force sums (1.4e-14 N measured over the grid)."""

PITCH_NEIGHBOURS_DEG = (0.05, 0.5)
"""Offsets (deg) of the neighbouring pitches that must need more thrust than the least-thrust one."""

MAX_SPEED_STEP = 1e-3
"""Speed step (m/s) past the fastest level flight that must be refused (the bisection resolves 3e-5 m/s)."""

MAX_SPEED_THRUST_TOL = 2e-3
"""How close (N) the thrust at the fastest level flight comes to the limit: the bisection's 3e-5 m/s
times dT/dV = 2 KD0 V = 15.5 N/(m/s) is 5e-4 N."""


@pytest.fixture(scope="module")
def stratified(tmp_path_factory) -> GliderModel:
    from importlib import resources

    text = resources.files("plant").joinpath("presets", "htauv.toml").read_text("utf-8")
    path = tmp_path_factory.mktemp("stratified") / "stratified.toml"
    path.write_text(text.replace("density_gradient = 0.0 ", f"density_gradient = {STRATIFIED_GRADIENT} ", 1),
                    encoding="utf-8")
    return GliderModel(load_params(path))


def _grid():
    for depth in DEPTHS:
        for speed in SPEEDS:
            for pitch in PITCHES_DEG:
                yield depth, speed, pitch


def _level(model, depth, speed, pitch_deg):
    return steady_level(model, depth, speed, None if pitch_deg is None else math.radians(pitch_deg))


def _seed_lift_drag(model: GliderModel, trim) -> tuple[float, float]:
    """Lift and drag (N) of seed eqs 56-57 at the trim, from the parameter set's coefficients
    (the elevator drag in the set's form; the attached flow holds below the stall angle)."""
    k = model.hydro_coefficients(depth=trim["z"])
    alpha, delta, V = trim["alpha"], trim["delta"], trim["V"]
    assert abs(alpha) < k["stall_angle"]
    lift = (k["KL0"] + k["KL"] * alpha + k["KL_delta"] * delta) * V ** 2
    elevator_drag = k["KD_delta"] * (abs(delta) if model.drag_form == "abs" else delta ** 2)
    drag = (k["KD0"] + k["KD"] * alpha ** 2 + elevator_drag) * V ** 2
    return lift, drag


# ----------------------------------------------------------------- residuals
@pytest.mark.parametrize("column", ["uniform", "stratified"])
def test_level_and_hover_residuals_over_a_grid(htauv_model, stratified, column):
    model = htauv_model if column == "uniform" else stratified
    solved = 0
    for depth, speed, pitch in _grid():
        try:
            trim = _level(model, depth, speed, pitch)
        except TrimError as exc:  # a pitch the piston or elevator cannot hold there: said, not solved
            assert column == "stratified" and pitch is not None and "limit" in str(exc)
            continue
        solved += 1
        assert trim.kind == "level" and trim.residual <= TRIM_RESIDUAL_TOL
        assert trim["z"] == depth and trim["V"] == pytest.approx(speed, rel=1e-12)
        assert abs(trim["z_dot"]) <= TRIM_RESIDUAL_TOL and trim["thrust_cmd"] == trim["thrust"] > 0
        if pitch is not None:
            assert trim["theta"] == pytest.approx(math.radians(pitch), abs=1e-15)
        steady = [model.state_index(n) for n in model.steady_states]
        assert np.max(np.abs(model.rhs(trim.x, trim.u)[steady])) == trim.residual
    assert solved >= (len(DEPTHS) * len(SPEEDS) * len(PITCHES_DEG)) * (1.0 if column == "uniform" else 0.8)
    for depth in DEPTHS:
        trim = hover(model, depth)
        assert trim.kind == "hover" and trim.residual <= TRIM_RESIDUAL_TOL
        assert trim["V"] == 0.0 and trim["thrust"] == 0.0 and trim["m_0"] == pytest.approx(0.0, abs=1e-12)


# ------------------------------------------------------------ thrust vs drag
@pytest.mark.parametrize("depth, speed, pitch", list(_grid()))
def test_level_thrust_balances_the_surge_force(htauv_model, depth, speed, pitch):
    model = htauv_model
    trim = _level(model, depth, speed, pitch)
    theta, alpha = trim["theta"], trim["alpha"]
    g = model.params.environment.g
    # net buoyancy in the uniform column: the offset at d_p = 0 plus rho 2 pi r^2 d_p (README, "Signals"),
    # to the round-off of the masses' sum (m_s + m_p + m_b - m_disp, 75 kg terms)
    p = model.params
    m_0 = p.net_buoyancy_offset + p.environment.rho * 2 * math.pi * p.piston.radius ** 2 * trim["d_p"]
    assert trim["m_0"] == pytest.approx(m_0, rel=1e-12, abs=4 * np.finfo(float).eps * p.body.displaced_mass)
    lift, drag = _seed_lift_drag(model, trim)
    needed = drag * math.cos(alpha) - lift * math.sin(alpha) + m_0 * g * math.sin(theta)
    assert trim["thrust"] == pytest.approx(needed, abs=THRUST_BALANCE_TOL)
    # the same through the model's own body-frame hydrodynamic force
    F1, F3, _, _ = (float(v) for v in model.hydro_loads(trim.x, trim.u, model.p0))
    assert F1 == pytest.approx(lift * math.sin(alpha) - drag * math.cos(alpha), abs=THRUST_BALANCE_TOL)
    assert trim["thrust"] == pytest.approx(-F1 + m_0 * g * math.sin(theta), abs=THRUST_BALANCE_TOL)
    # and the heave: the thrust line is body x, so lift and drag alone carry the net weight
    assert F3 == pytest.approx(-lift * math.cos(alpha) - drag * math.sin(alpha), abs=THRUST_BALANCE_TOL)
    assert F3 + m_0 * g * math.cos(theta) == pytest.approx(0.0, abs=THRUST_BALANCE_TOL)
    if pitch is None:  # least thrust: level, no incidence, no elevator: the zero-angle drag KD0 V^2 (eq 57)
        assert (theta, alpha, trim["delta"]) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
        assert trim["thrust"] == pytest.approx(model.hydro_coefficients()["KD0"] * speed ** 2, rel=1e-12)


# -------------------------------------------------------------- least thrust
@pytest.mark.parametrize("column, depth, speed", [("uniform", 30.0, 1.0), ("uniform", 0.0, 0.3),
                                                  ("stratified", 150.0, 1.0), ("stratified", 30.0, 0.7)])
def test_least_thrust_pitch_is_the_least(htauv_model, stratified, column, depth, speed):
    model = htauv_model if column == "uniform" else stratified
    best = steady_level(model, depth, speed)
    theta = best["theta"]
    for offset in PITCH_NEIGHBOURS_DEG:
        for sign in (-1.0, 1.0):
            neighbour = steady_level(model, depth, speed, theta + sign * math.radians(offset))
            assert neighbour["thrust"] > best["thrust"], (offset, sign)
    # and over a coarse sweep of every pitch the actuators can hold
    for pitch in np.radians(np.arange(-4.0, 4.01, 0.5)):
        try:
            other = steady_level(model, depth, speed, float(pitch))
        except TrimError:
            continue
        assert other["thrust"] >= best["thrust"] - 1e-12
    if column == "stratified":  # the column makes it nose-down
        assert theta < 0.0
        if model.drag_form == "abs":  # the kink of |delta| in the drag holds the elevator at zero there
            assert best["delta"] == pytest.approx(0.0, abs=1e-6)


# --------------------------------------------------------- the fastest flight
@pytest.mark.parametrize("depth", [0.0, 30.0])
def test_max_level_speed_is_where_the_thrust_limit_binds(htauv_model, depth):
    model = htauv_model
    limit = model.actuator("thrust").travel[1]
    fastest = max_level_speed(model, depth)
    # independently: at the least-thrust level flight the thrust is KD0 V^2 (seed eq 57 at alpha = delta = 0)
    assert fastest == pytest.approx(math.sqrt(limit / model.hydro_coefficients()["KD0"]), abs=1e-4)
    at = steady_level(model, depth, fastest)
    assert limit - MAX_SPEED_THRUST_TOL <= at["thrust"] <= limit
    with pytest.raises(TrimError, match=rf"beyond the thrust limit \[0, 10\] N; the fastest level flight is "
                                        rf"{fastest:.3f} m/s"):
        steady_level(model, depth, fastest + MAX_SPEED_STEP)
    # the piston and elevator are not what binds: they sit at zero
    assert at["d_p"] == pytest.approx(0.0, abs=1e-12) and at["delta"] == pytest.approx(0.0, abs=1e-12)


def test_level_flight_needs_thrusters_and_a_valid_request(slocum_model, htauv_model):
    with pytest.raises(ParameterError, match="level flight needs a vehicle with thrusters"):
        steady_level(slocum_model, 30.0, 1.0)
    with pytest.raises(ParameterError, match=r"'speed' argument must be in \(0, 20\] m/s. Got 0.0 instead"):
        steady_level(htauv_model, 30.0, 0.0)
    with pytest.raises(ParameterError, match="'depth' argument must be at least 0 m. Got -1.0 instead"):
        hover(htauv_model, -1.0)
