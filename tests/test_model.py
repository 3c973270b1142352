"""Physical invariants of the CasADi glide model."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from plant import GliderModel, load_params
from plant.params import replace_params

ENERGY_REL_TOL = 1e-8  # acceptance check 3
INTEGRATOR_TOL = 1e-13


def energy_drift(model: GliderModel, x0: np.ndarray, duration: float = 100.0) -> float:
    """Largest |E(t) - E(0)| over the run, relative to the initial kinetic energy."""
    x = ca.MX.sym("x", model.nx)
    u0 = np.zeros(model.nu)
    grid = np.linspace(0.0, duration, 201)
    F = ca.integrator("F", "cvodes", {"x": x, "ode": model.f(x, u0, model.p0)}, 0.0, grid[1:],
                      {"abstol": INTEGRATOR_TOL, "reltol": INTEGRATOR_TOL, "max_num_steps": 200000})
    X = np.asarray(F(x0=x0)["xf"])
    E = np.array([float(model.energy(X[:, k], u0, model.p0)) for k in range(X.shape[1])])
    E0 = float(model.energy(x0, u0, model.p0))
    still = x0.copy()
    still[3:6] = 0.0
    kinetic0 = E0 - float(model.energy(still, u0, model.p0))
    assert kinetic0 > 0.1  # a non-trivial start
    return float(np.max(np.abs(E - E0)) / kinetic0)


def test_energy_conserved_htauv_with_cg_offsets():
    # A CG offset both below and forward of the CB exercises every inertia-coupling term.
    params = replace_params(load_params("htauv"), body={"cg_x": 0.01, "cg_z": 0.02, "moving_mass_z": 0.01})
    model = GliderModel(params, hydrodynamics=False)
    x0 = np.zeros(model.nx)
    x0[model.state_index("theta")] = 0.3
    x0[model.state_index("v1")] = 0.6
    x0[model.state_index("v3")] = 0.1
    x0[model.state_index("q")] = 0.2
    # d_p = 0 is zero net buoyancy for this preset
    assert model.net_buoyancy(0.0) == 0.0
    assert energy_drift(model, x0) < ENERGY_REL_TOL


def test_energy_conserved_slocum_offset_moving_mass():
    model = GliderModel(load_params("slocum"), hydrodynamics=False)
    x0 = np.zeros(model.nx)
    x0[model.state_index("theta")] = -0.4
    x0[model.state_index("v1")] = 0.4
    x0[model.state_index("v3")] = -0.05
    x0[model.state_index("q")] = -0.1
    x0[model.state_index("r_p1")] = 0.03
    x0[model.state_index("m_b")] = 1.0  # neutral ballast: m_0 = 0
    assert model.net_buoyancy(1.0) == pytest.approx(0.0)
    assert energy_drift(model, x0) < ENERGY_REL_TOL


def test_hydrodynamics_dissipate(htauv_model):
    model = htauv_model
    x0 = np.zeros(model.nx)
    x0[model.state_index("v1")] = 0.5
    x0[model.state_index("q")] = 0.1
    # with zero net buoyancy the vehicle can only lose energy to the water
    x = ca.MX.sym("x", model.nx)
    u0 = np.zeros(model.nu)
    F = ca.integrator("F", "cvodes", {"x": x, "ode": model.f(x, u0, model.p0)}, 0.0, 50.0)
    x1 = np.asarray(F(x0=x0)["xf"]).ravel()
    assert float(model.energy(x1, u0, model.p0)) < float(model.energy(x0, u0, model.p0))


def test_thrust_does_the_work_of_a_force_at_its_line():
    """Without hydrodynamics the mechanical energy changes at the power of the thrust, T (v1 + q z_T): the
    thrust enters the surge balance and, through its line z_T below the CB, the pitch balance."""
    params = replace_params(load_params("htauv"), thruster={"z": 0.1}, body={"cg_x": 0.01})
    model = GliderModel(params, hydrodynamics=False)
    x = np.zeros(model.nx)
    values = {"theta": 0.2, "v1": 0.6, "v3": 0.05, "q": 0.1, "thrust": 4.0}
    for name, value in values.items():
        x[model.state_index(name)] = value
    u = np.zeros(model.nu)
    u[model.input_index("thrust_cmd")] = 4.0  # the thrust holds
    xs, us = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    dE = ca.Function("dE", [xs, us], [ca.jtimes(model.energy(xs, us, model.p0), xs, model.f(xs, us, model.p0))])
    assert float(dE(x, u)) == pytest.approx(4.0 * (0.6 + 0.1 * 0.1), rel=1e-12)


def test_names_and_units_line_up(htauv_model, slocum_model):
    for m in (htauv_model, slocum_model):
        assert len(m.state_names) == m.nx == m.f.size1_out(0)
        assert len(m.output_names) == m.ny == m.h.size1_out(0)
        assert len(m.parameter_names) == m.n_params == m.p0.size
        assert all(s.unit for s in m.states + m.inputs + m.outputs)
    assert htauv_model.input_names == ("delta_cmd", "piston_speed_cmd", "thrust_cmd")
    assert slocum_model.input_names == ("slider_speed_cmd", "ballast_rate_cmd")  # no thrusters
    assert htauv_model.state_names[-4:] == ("thrust", "E_propulsion", "E_buoyancy", "E_hotel")
    assert slocum_model.state_names[-2:] == ("E_buoyancy", "E_hotel")


def test_actuators_respect_limits(htauv_model):
    m = htauv_model
    x = np.zeros(m.nx)
    x[m.state_index("v1")] = 0.5
    x[m.state_index("d_p")] = 0.06
    x[m.state_index("delta")] = 0.0
    xdot = m.rhs(x, np.array([10.0, 1.0, 100.0]))
    assert xdot[m.state_index("d_p")] <= 0.0  # at the stroke end a push does nothing
    assert xdot[m.state_index("delta")] == pytest.approx(m.params.elevator.max_rate)  # rate limit
    assert xdot[m.state_index("thrust")] == pytest.approx(m.params.thruster.max_rate)  # rate limit
    x[m.state_index("d_p")] = 0.0
    assert m.rhs(x, np.array([0.0, 1.0, 0.0]))[m.state_index("d_p")] == pytest.approx(m.params.piston.max_speed)
    x[m.state_index("thrust")] = 9.0  # a command beyond the limit settles at the limit, with the lag
    tau = m.params.thruster.time_constant
    assert m.rhs(x, np.array([0.0, 0.0, 50.0]))[m.state_index("thrust")] == pytest.approx((10.0 - 9.0) / tau)
    assert m.rhs(x, np.array([0.0, 0.0, -5.0]))[m.state_index("thrust")] == pytest.approx(-9.0 / tau)  # forward only
