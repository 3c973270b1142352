"""controller.analysis at propelled level flight and at a hover: which inputs have authority, the modes
lost from each, the loops and transfer functions that exist and those that do not."""

from __future__ import annotations

import json
import math
import re

import control
import numpy as np
import pytest
from margin_support import stable_with_delays

from controller import analysis as an
from controller.analysis.report import markdown, report_data
from plant.linearize import linearize_trim
from plant.trim import hover, steady_level

DEPTH = 30.0
"""Depth (m) of the level flight and the hover."""
SPEED = 1.0
"""Level speed (m/s)."""

RESPONSE_RTOL = 1e-12
"""A frequency response that is zero in exact arithmetic, relative to ``|C_o| |x|`` (``x`` the state response):
round-off of the solve."""

ELEVATOR_LOST_AT_REST = ("thruster lag", "pitch pendulum (undamped at rest)", "along-track position (path integrator)",
                         "depth offset (path integrator)", "piston integrator", "surge drift (no drag at rest)",
                         "heave drift (no drag at rest)")
"""Every mode but the elevator's own servo: at rest no flow passes the elevator."""


@pytest.fixture(scope="module")
def at_hover(htauv_model):
    return an.analyze_trim(htauv_model, hover(htauv_model, DEPTH))


@pytest.fixture(scope="module")
def level(htauv_model):
    return an.analyze_trim(htauv_model, steady_level(htauv_model, DEPTH, SPEED))


# --------------------------------------------------------------------- hover
def test_hover_modes_are_the_pendulum_and_the_drifts(at_hover, htauv_model):
    names = [m.name for m in at_hover.modes]
    assert names == ["elevator servo", "thruster lag", *ELEVATOR_LOST_AT_REST[1:]]
    pendulum = next(m for m in at_hover.modes if m.name.startswith("pitch pendulum"))
    # linearly undamped but for the preset's 'qV' damping, whose speed floor leaves c = |Kq| V_d floor at rest
    # (the q|q| damping has no Jacobian there): real part -c / (2 J2), the surge coupling through the CG
    # offset moving it by 5e-4 of itself
    from plant.hydro import DAMPING_SPEED_FLOOR

    h, body = htauv_model.params.hydrodynamics, htauv_model.params.body
    assert h.damping_form == "qV"
    c = -h.Kq * h.damping_speed * DAMPING_SPEED_FLOOR
    assert pendulum.eigenvalue.real == pytest.approx(-c / (2 * body.pitch_inertia), rel=1e-3)
    assert pendulum.eigenvalue.imag > 0.1
    assert {"theta", "q"} == set(pendulum.dominant)


def test_hover_elevator_has_no_authority_and_its_modes_are_named(at_hover):
    assert at_hover.authority == {"delta_cmd": False, "piston_speed_cmd": True, "thrust_cmd": True}
    elevator = at_hover.controllability_of(["delta_cmd"])
    assert elevator.rank == 1 and elevator.lost_names == ELEVATOR_LOST_AT_REST and elevator.lost_either == ()
    every = at_hover.controllability_of(at_hover.lin.input_names)
    assert every.full and every.lost == () and every.lost_either == ()
    # the piston is an internal mass: it cannot change the surge momentum nor move the centre of mass along x
    piston = at_hover.controllability_of(["piston_speed_cmd"])
    assert piston.lost_names == ("elevator servo", "thruster lag", "along-track position (path integrator)",
                                 "surge drift (no drag at rest)")
    # the thrust acts along body x, level at rest: it cannot move the heave nor the depth
    thrust = at_hover.controllability_of(["thrust_cmd"])
    assert thrust.lost_names == ("elevator servo", "depth offset (path integrator)", "piston integrator",
                                 "heave drift (no drag at rest)")
    notes = at_hover.authority_notes()
    assert notes[0].startswith("the elevator (delta_cmd) moves no state of the vehicle at rest (V = 0")
    assert all(name in notes[0] for name in ELEVATOR_LOST_AT_REST)
    assert notes[-1] == "From all inputs together every mode is reachable."


def test_hover_loops_and_transfer_functions_that_do_not_exist_are_said(at_hover):
    assert set(at_hover.absent_loops) == {"lqr"}
    u, reason = at_hover.absent_loops["lqr"]
    assert u == "delta_cmd" and reason.startswith("no loop through the vehicle: the elevator (delta_cmd)")
    assert set(at_hover.margins) == {"lqr at piston_speed_cmd", "lqr at thrust_cmd"}
    assert "delta_cmd->theta" in at_hover.absent_transfer_functions
    assert "identically zero" in at_hover.absent_transfer_functions["delta_cmd->theta"]
    assert not an.responds(at_hover.lin, "delta_cmd", "theta")
    assert set(at_hover.transfer_functions) == {"piston_speed_cmd->theta", "piston_speed_cmd->z_dot", "thrust_cmd->x"}
    # the elevator's frequency response really is zero: the state-space model at any frequency
    lin = at_hover.lin
    i, o = lin.input_names.index("delta_cmd"), lin.output_names.index("theta")
    for w in (0.01, 0.657, 10.0):
        x = np.linalg.solve(1j * w * np.eye(lin.A.shape[0]) - lin.A, lin.B[:, i])
        assert abs(lin.C[o] @ x) <= RESPONSE_RTOL * np.linalg.norm(lin.C[o]) * np.linalg.norm(x)


def test_hover_margins_are_numbers_not_artefacts(at_hover):
    thrust = at_hover.margins["lqr at thrust_cmd"]
    # the surge drift (pole at the origin) is no phase crossing: no gain margin of 1e-19
    assert thrust.gain_margin == math.inf and math.isnan(thrust.phase_crossover) and thrust.closed_loop_stable
    piston = at_hover.margins["lqr at piston_speed_cmd"]
    assert piston.closed_loop_stable and 0.0 < piston.delay_margin_s < math.inf
    for m in at_hover.margins.values():
        assert all(math.isfinite(v) or math.isinf(v) for v in (m.gain_margin, m.phase_margin_deg, m.delay_margin_s))
    data = report_data(at_hover)
    json.dumps(data, allow_nan=False)  # strict JSON
    assert data["absent_loops"]["lqr"]["input"] == "delta_cmd"


@pytest.mark.parametrize("broken", ["piston_speed_cmd", "thrust_cmd"])
def test_hover_delay_margin_is_the_delay_that_destabilises(at_hover, broken):
    """With the pendulum and the drifts in the open loop some crossovers sit below -180 deg; the delay
    margin still is the delay that destabilises."""
    lqr = at_hover.lqr
    L = an.broken_loop(at_hover.lin, lqr.K, broken, states=lqr.states, inputs=lqr.inputs)
    dm = at_hover.margins[f"lqr at {broken}"].delay_margin_s
    assert stable_with_delays(L, dm) == [True, False]


def test_hover_report_says_which_modes_are_lost(at_hover):
    md = markdown(at_hover)
    assert md.startswith("# Linear analysis of a hover — htauv")
    section = md.split("## Actuator authority", 1)[1].split("\n## ", 1)[0]
    assert "The elevator (delta_cmd) moves no state of the vehicle at rest" in section
    assert "surge drift (no drag at rest)" in section and "pitch pendulum (undamped at rest)" in section
    assert "- delta_cmd->theta: identically zero" in md and "- lqr at delta_cmd: no loop through the vehicle" in md
    assert not re.search(r"\bnan\b", md, flags=re.IGNORECASE)


def test_hover_without_thrusters_has_no_lqr_and_says_why(slocum_model):
    result = an.analyze_trim(slocum_model, hover(slocum_model, DEPTH))
    assert result.lqr is None and "surge drift (no drag at rest)" in result.lqr_failure
    assert result.margins == {} and set(result.absent_loops) == {"lqr", "lqr at ballast_rate_cmd"}
    assert all(why.startswith("no loop: LQR design failed") for _, why in result.absent_loops.values())
    assert "No LQR: LQR design failed" in markdown(result)
    json.dumps(report_data(result), allow_nan=False)


# --------------------------------------------------------------- level flight
def test_level_flight_uses_every_input_and_holds_the_depth(level):
    assert level.inputs == ("delta_cmd", "piston_speed_cmd", "thrust_cmd") and all(level.authority.values())
    assert level.lqr is not None and level.lqr.states[0] == "z"  # the depth is held: the LQR weighs it
    assert set(level.margins) == {"lqr", "lqr at piston_speed_cmd", "lqr at thrust_cmd"}
    assert all(m.closed_loop_stable for m in level.margins.values()) and level.absent_loops == {}
    assert level.authority_notes() == []
    assert level.controllability_of(level.lin.input_names).full
    names = [m.name for m in level.modes]
    assert "thruster lag" in names and not any("drift" in n or "pendulum" in n for n in names)


def test_level_thrust_to_speed_is_the_drag_slope(level, htauv_model):
    tf = level.transfer_functions["thrust_cmd->V"]
    # steady state: dT = dD = 2 KD0 V dV (seed eq 57 at alpha = delta = 0), the pitch and heave unchanged
    slope = 2 * htauv_model.hydro_coefficients()["KD0"] * SPEED
    assert control.dcgain(tf) == pytest.approx(1.0 / slope, rel=1e-6)


def test_operating_inputs_follow_the_trim(htauv_model, glide_trims):
    model, trim = glide_trims["htauv-dive"]
    assert an.operating_inputs(linearize_trim(model, trim)) == ("delta_cmd", "piston_speed_cmd")
    assert an.held_path_states(linearize_trim(model, trim)) == ()
    for t in (steady_level(htauv_model, DEPTH, SPEED), hover(htauv_model, DEPTH)):
        lin = linearize_trim(htauv_model, t)
        assert an.operating_inputs(lin) == htauv_model.input_names and an.held_path_states(lin) == ("z",)


def test_controllability_of_an_untested_set_is_refused(at_hover):
    with pytest.raises(KeyError, match="no controllability test of delta_cmd, thrust_cmd; tested: delta_cmd; "):
        at_hover.controllability_of(["delta_cmd", "thrust_cmd"])
