"""The water column: density profile, hull compressibility, currents, ballast location (issue checks 4, 5).

Check 4: the net buoyancy over depth equals the analytic expression for the density gradient and the
compressibility to 1e-9, and a steady glide at 40 m differs from the surface one as that expression says.
Check 5: in a uniform current the glide through the water is the still-water glide (to 1e-9) and the
ground path is offset by the current.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from plant import GliderModel, load_params
from plant.params import replace_params
from plant.simulate import simulate
from plant.trim import TRIM_RESIDUAL_TOL, steady_glide

BUOYANCY_TOL = 1e-9
"""Check 4: kg, net buoyancy against the analytic expression."""
GLIDE_TOL = 1e-9
"""Checks 4 and 5: agreement of the glides (SI units)."""
ENERGY_REL_TOL = 1e-8
"""Energy drift with the hydrodynamics off, relative to the initial kinetic energy (as in test_model.py)."""

RHO0, GRADIENT, KAPPA = 1025.0, 0.05, 4e-10  # kg/m^3, kg/m^4, 1/Pa: a pycnocline and a glider hull
BETA, DTDZ = 2e-4, -0.1  # 1/K, K/m: thermal expansion of the hull, water cooling with depth
STRATIFIED = {"environment": {"density_gradient": GRADIENT, "temperature_gradient": DTDZ},
              "body": {"compressibility": KAPPA, "thermal_expansion": BETA}}


def analytic_net_buoyancy(p, d_p: float, z: float) -> float:
    """m_0(z) = m_s + m_p + rho_0 A d_p - rho(z) V_0 (1 - kappa p(z) + beta T' z), rho(z) = rho_0 + G z,
    p(z) = g (rho_0 z + G z^2 / 2), V_0 = displaced_mass / rho_0, A = 2 pi r^2 (seed eqs 3-4; the ballast
    water keeps the surface density it was taken in with)."""
    e, b = p.environment, p.body
    rho = e.rho + e.density_gradient * z
    pressure = e.g * (e.rho * z + 0.5 * e.density_gradient * z ** 2)
    volume = b.displaced_mass / e.rho * (1 - b.compressibility * pressure + b.thermal_expansion
                                         * e.temperature_gradient * z)
    return b.static_mass + b.moving_mass + e.rho * 2 * math.pi * p.piston.radius ** 2 * d_p - rho * volume


@pytest.fixture(scope="module")
def stratified():
    return GliderModel(replace_params(load_params("htauv"), **STRATIFIED))


def test_net_buoyancy_over_depth_is_the_analytic_expression(stratified):
    p = stratified.params
    for z in (0.0, 10.0, 40.0, 250.0):
        for d_p in (-0.05, 0.0, 0.05):
            assert stratified.net_buoyancy(d_p, z) == pytest.approx(analytic_net_buoyancy(p, d_p, z),
                                                                    abs=BUOYANCY_TOL)
    # the output m_0 of the model at a state is the same number
    x = stratified.rest_state(40.0)
    x[stratified.state_index("d_p")] = 0.05
    y = stratified.output(x, np.zeros(stratified.nu))
    assert y[stratified.output_index("m_0")] == pytest.approx(analytic_net_buoyancy(p, 0.05, 40.0), abs=BUOYANCY_TOL)
    # a few % of the net buoyancy over 0-50 m, as glider models find
    change = stratified.net_buoyancy(0.05, 50.0) - stratified.net_buoyancy(0.05, 0.0)
    assert 0.01 < abs(change) / stratified.net_buoyancy(0.05, 0.0) < 0.2


def test_density_table_interpolates_and_integrates_exactly():
    table = [[20.0, 1025.5], [60.0, 1027.0]]
    model = GliderModel(replace_params(load_params("htauv"), environment={"density_table": table},
                                       body={"compressibility": KAPPA}))
    p = model.params

    def density(z: float) -> float:
        return float(np.interp(z, [0.0, 20.0, 60.0], [p.environment.rho, 1025.5, 1027.0]))

    def pressure(z: float) -> float:  # the trapezoids of the piecewise-linear profile, exact
        zs = np.array([0.0, *[d for d in (20.0, 60.0) if d < z], z])
        return p.environment.g * float(np.sum(np.diff(zs) * 0.5 * (np.vectorize(density)(zs[1:])
                                                                   + np.vectorize(density)(zs[:-1]))))

    for z in (5.0, 20.0, 45.0, 100.0):
        volume = p.body.displaced_mass / p.environment.rho * (1 - KAPPA * pressure(z))
        expected = p.body.static_mass + p.body.moving_mass - density(z) * volume
        assert model.net_buoyancy(0.0, z) == pytest.approx(expected, abs=BUOYANCY_TOL)


def test_steady_glide_at_depth_follows_the_expression(stratified):
    """The glide at 40 m is the surface glide of the same vehicle with the net buoyancy the expression gives
    at 40 m (the displaced mass shifted by the difference): the water column enters the steady glide only
    through m_0(z)."""
    deep = steady_glide(stratified, glide_angle=math.radians(25), piston=0.05, depth=40.0)
    p = stratified.params
    shift = analytic_net_buoyancy(p, 0.05, 40.0) - analytic_net_buoyancy(p, 0.05, 0.0)
    uniform = replace_params(load_params("htauv"), body={"displaced_mass": p.body.displaced_mass - shift})
    surface = steady_glide(GliderModel(uniform), glide_angle=math.radians(25), piston=0.05)
    assert deep.residual <= TRIM_RESIDUAL_TOL and deep["z"] == 40.0
    assert deep["m_0"] == pytest.approx(surface["m_0"], abs=BUOYANCY_TOL)
    for name in ("theta", "alpha", "V", "delta"):
        assert deep[name] == pytest.approx(surface[name], abs=GLIDE_TOL), name
    # and it is another glide than at the surface of the stratified column
    top = steady_glide(stratified, glide_angle=math.radians(25), piston=0.05)
    assert abs(top["V"] - deep["V"]) > 1e-3


def test_uniform_current_moves_the_path_not_the_glide(htauv_model):
    current = GliderModel(replace_params(htauv_model.params, environment={"current_x": 0.3, "current_z": 0.05}))
    still_trim = steady_glide(htauv_model, glide_angle=math.radians(25), piston=0.05)
    trim = steady_glide(current, glide_angle=math.radians(25), piston=0.05)
    np.testing.assert_allclose(trim.x, still_trim.x, rtol=0, atol=1e-12)
    t = np.arange(0.0, 120.5, 0.5)
    u = trim.u + np.array([0.05, 0.0, 0.0])  # an elevator step: a transient through the water
    a = simulate(htauv_model, still_trim.x, t, u, method="rk4", stop_at_surface=False)
    b = simulate(current, trim.x, t, u, method="rk4", stop_at_surface=False)
    for name in ("theta", "v1", "v3", "q", "alpha", "V", "d_p", "delta"):
        np.testing.assert_allclose(b[name], a[name], rtol=0, atol=GLIDE_TOL, err_msg=name)
    np.testing.assert_allclose(b["x"] - a["x"], 0.3 * t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b["z"] - a["z"], 0.05 * t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b["z_dot"] - a["z_dot"], 0.05, rtol=0, atol=1e-12)


def test_sheared_current_has_its_own_steady_glide(htauv_model):
    sheared = GliderModel(replace_params(htauv_model.params, environment={"current_x": 0.2,
                                                                          "current_x_gradient": -0.004}))
    trim = steady_glide(sheared, glide_angle=math.radians(25), piston=0.05, depth=20.0)
    still = steady_glide(htauv_model, glide_angle=math.radians(25), piston=0.05)
    assert trim.residual <= TRIM_RESIDUAL_TOL
    assert abs(trim["delta"] - still["delta"]) > 1e-6  # the water frame accelerates along the descent


def _energy_drift(model: GliderModel, x0: np.ndarray, duration: float = 100.0) -> float:
    x = ca.MX.sym("x", model.nx)
    u0 = np.zeros(model.nu)
    grid = np.linspace(0.0, duration, 101)
    F = ca.integrator("F", "cvodes", {"x": x, "ode": model.f(x, u0, model.p0)}, 0.0, grid[1:],
                      {"abstol": 1e-13, "reltol": 1e-13, "max_num_steps": 200000})
    X = np.asarray(F(x0=x0)["xf"])
    E = np.array([float(model.energy(X[:, k], u0, model.p0)) for k in range(X.shape[1])])
    E0 = float(model.energy(x0, u0, model.p0))
    still = x0.copy()
    for name in ("v1", "v3", "q"):
        still[model.state_index(name)] = 0.0
    return float(np.max(np.abs(E - E0)) / (E0 - float(model.energy(still, u0, model.p0))))


@pytest.mark.parametrize("column", ["uniform", "stratified"])
def test_energy_is_conserved_without_hydrodynamics(column):
    """The buoyancy's potential energy is the integral of m_0(z) g over depth: conserved also in a stratified,
    compressing column (the glide here crosses 30 m of it)."""
    changes = {"piston": {"water_x": 0.1, "water_z": 0.02}}
    if column == "stratified":
        changes.update(STRATIFIED)
    model = GliderModel(replace_params(load_params("htauv"), **changes), hydrodynamics=False)
    x0 = model.rest_state(10.0)
    x0[model.state_index("d_p")] = 0.03
    x0[model.state_index("theta")] = 0.3
    x0[model.state_index("v1")] = 0.6
    x0[model.state_index("v3")] = 0.1
    x0[model.state_index("q")] = 0.2
    # 50 s: from 10 m to about 42 m, the 30 m of the column; past that, without drag, the vehicle only speeds up
    assert _energy_drift(model, x0, duration=50.0) < ENERGY_REL_TOL


def test_moving_the_ballast_water_changes_the_pitch_more_than_five_degrees_of_elevator(htauv_model):
    p = htauv_model.params
    base = steady_glide(htauv_model, piston=0.05)
    elevator = steady_glide(htauv_model, piston=0.05, elevator=math.radians(5))
    moved = steady_glide(GliderModel(replace_params(p, piston={"water_x": 0.3})), piston=0.05)
    assert abs(moved["theta"] - base["theta"]) > abs(elevator["theta"] - base["theta"])


def test_added_mass_reacts_to_the_fluid_acceleration_in_a_sheared_current(htauv_model):
    # Without viscous forces and at zero pitch, a body sinking through water whose current changes with
    # depth keeps its inertial horizontal velocity: Froude-Krylov m_disp a_f = 0 (w_c = 0) and the added
    # mass's M_f (a_f - dU/dt) leave no horizontal force (Auton, Hunt & Prud'homme 1988). The water frame
    # accelerates by a_c = shear z_dot, so through the water dv1/dt = -a_c exactly.
    shear = 0.01  # 1/s
    params = replace_params(htauv_model.params, environment={"current_x_gradient": shear},
                            body={"cg_z": 0.0, "moving_mass_z": 0.0})
    model = GliderModel(params, hydrodynamics=False)
    x = model.rest_state(20.0)
    x[model.state_index("v3")] = 0.1  # sinking at 0.1 m/s through the water, level
    xdot = model.rhs(x, np.zeros(model.nu))
    z_dot = xdot[model.state_index("z")]
    assert z_dot == pytest.approx(0.1, rel=1e-12)
    assert xdot[model.state_index("v1")] == pytest.approx(-shear * z_dot, rel=1e-12)
