"""Power and energy of the hybrid vehicle: the energy outputs integrate the power outputs, the powers
follow their physics, and the gliding/propelled trade-off is computed from the model."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from controller.reports.tradeoff import glide_level_tradeoff
from controller.settings import load_settings
from plant import GliderModel
from plant.params import replace_params
from plant.simulate import simulate
from plant.trim import steady_level

ENERGY_INTEGRAL_RTOL = 1e-6
"""Relative agreement of each energy output with the time integral of its power output."""

ENERGIES = {"E_propulsion": "P_propulsion", "E_buoyancy": "P_buoyancy", "E_hotel": "P_hotel"}


def test_energy_outputs_are_the_integrals_of_the_powers(htauv_model):
    """Level flight on the thrusters at 30 m, then pumping water out at full piston speed, then a thrust
    step: each segment's inputs are constant, and the powers are integrated by Simpson's rule on a fine
    grid within each segment."""
    m = htauv_model
    trim = steady_level(m, 30.0, 1.0)
    segments = [(40.0, trim.u), (25.0, trim.u + np.array([0.0, -m.params.piston.max_speed, 0.0])),
                (30.0, trim.u + np.array([0.02, 0.0, 3.0]))]
    x, total = trim.x.copy(), {name: 0.0 for name in ENERGIES}
    for duration, u in segments:
        t = np.linspace(0.0, duration, 2001)
        run = simulate(m, x, t, u, rtol=1e-12, atol=1e-12, stop_at_surface=False)
        for energy, power in ENERGIES.items():
            total[energy] += float(scipy.integrate.simpson(run[power], x=t))
        x = run.x[-1]
    for energy in ENERGIES:
        final = x[m.state_index(energy)]
        assert final > 0.0, energy
        assert abs(final - total[energy]) <= ENERGY_INTEGRAL_RTOL * abs(total[energy]), (energy, final, total[energy])
    y = m.output(x, segments[-1][1])
    assert y[m.output_index("E_total")] == pytest.approx(sum(x[m.state_index(e)] for e in ENERGIES), rel=1e-15)


def test_propulsion_power_is_momentum_theory_over_the_efficiency(htauv_model):
    m = htauv_model
    trim = steady_level(m, 30.0, 1.0)
    t, v1 = trim["thrust"], trim["v1"]
    th = m.params.thruster
    rho = m.params.environment.rho
    ideal = t * (v1 / 2 + math.sqrt(v1 ** 2 / 4 + t / (2 * rho * th.disk_area)))
    assert trim["P_propulsion"] == pytest.approx(ideal / th.efficiency, rel=1e-12)
    x = trim.x.copy()
    x[m.state_index("thrust")] = 0.0
    assert m.output(x, trim.u)[m.output_index("P_propulsion")] == 0.0  # no thrust, no power


def test_pumping_out_at_depth_costs_pressure_times_volume_and_taking_in_is_free(htauv_model):
    m = htauv_model
    x = m.rest_state(50.0)
    area = 2 * math.pi * m.params.piston.radius ** 2
    speed = m.params.piston.max_speed
    u_out = np.array([0.0, -speed, 0.0])
    pressure = m.params.environment.rho * m.params.environment.g * 50.0  # a uniform column
    expected = pressure * area * speed / m.params.energy.pump_efficiency
    assert m.output(x, u_out)[m.output_index("P_buoyancy")] == pytest.approx(expected, rel=1e-12)
    assert m.rhs(x, u_out)[m.state_index("E_buoyancy")] == pytest.approx(expected, rel=1e-12)
    assert m.output(x, -u_out)[m.output_index("P_buoyancy")] == 0.0
    at_surface = m.rest_state(0.0)
    assert m.output(at_surface, u_out)[m.output_index("P_buoyancy")] == 0.0


def test_hotel_load_is_constant_and_tunable(htauv_model):
    m = htauv_model
    x = m.rest_state(10.0)
    u = np.zeros(m.nu)
    assert m.rhs(x, u)[m.state_index("E_hotel")] == m.params.energy.hotel_load
    p = m.p0.copy()
    p[m.parameter_index("energy.hotel_load")] = 7.5
    assert m.rhs(x, u, p)[m.state_index("E_hotel")] == 7.5


def test_a_vehicle_without_thrusters_has_no_thrust_signals(slocum_model, htauv_model):
    glider = GliderModel(replace_params(htauv_model.params, thruster=None))
    for model in (slocum_model, glider):
        assert not model.has_thruster and "thrust_cmd" not in model.input_names
        assert "E_propulsion" not in model.state_names and "E_buoyancy" in model.state_names
    assert glider.nu == 2 and glider.nx == 10


def test_the_glide_level_tradeoff_comes_from_the_model(htauv_model):
    settings = load_settings(mission={"cycles": 1})
    t = glide_level_tradeoff(htauv_model, settings, speed=1.0, depth=30.0)
    glide, level = t.per_km_Wh(t.breakeven_hotel_load)
    assert glide == pytest.approx(level, rel=1e-12)  # the break-even makes them equal
    below = t.per_km_Wh(0.5 * t.breakeven_hotel_load)
    assert below[0] < below[1]  # gliding cheaper below it
    assert t.level_time_per_km == pytest.approx(1000.0, rel=1e-9)  # 1 m/s
    assert t.glide_time_per_km > t.level_time_per_km and t.glide_buoyancy_per_km > 0
    assert "hotel load of" in t.describe()
