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
    F = ca.integrator("F", "cvodes", {"x": x, "ode": model.f(x, np.zeros(2), model.p0)}, 0.0, 50.0)
    x1 = np.asarray(F(x0=x0)["xf"]).ravel()
    assert float(model.energy(x1, np.zeros(2), model.p0)) < float(model.energy(x0, np.zeros(2), model.p0))


def test_names_and_units_line_up(htauv_model, slocum_model):
    for m in (htauv_model, slocum_model):
        assert len(m.state_names) == m.nx == m.f.size1_out(0)
        assert len(m.output_names) == m.ny == m.h.size1_out(0)
        assert len(m.parameter_names) == m.n_params == m.p0.size
        assert all(s.unit for s in m.states + m.inputs + m.outputs)
    assert htauv_model.input_names == ("delta_cmd", "piston_speed_cmd")


def test_actuators_respect_limits(htauv_model):
    m = htauv_model
    x = np.zeros(m.nx)
    x[m.state_index("v1")] = 0.5
    x[m.state_index("d_p")] = 0.06
    x[m.state_index("delta")] = 0.0
    xdot = m.rhs(x, np.array([10.0, 1.0]))
    assert xdot[m.state_index("d_p")] <= 0.0  # at the stroke end a push does nothing
    assert xdot[m.state_index("delta")] == pytest.approx(m.params.elevator.max_rate)  # rate limit
    x[m.state_index("d_p")] = 0.0
    assert m.rhs(x, np.array([0.0, 1.0]))[m.state_index("d_p")] == pytest.approx(m.params.piston.max_speed)
