"""Open loop (check 2): FMPy's simulation of the CS and ME variants against CasADi's simulation.

* The Co-Simulation FMU integrates with fixed-step RK4 (0.05 s): it matches CasADi's simulation with the
  same method and step to 1e-6 of each output's range (bit for bit in practice), and a CS FMU with a
  0.005 s step matches CasADi's CVODES run to 1e-6 too.
* The Model-Exchange FMU under FMPy's CVode matches CasADi's CVODES run to 1e-6 of each output's range.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmu_support import (
    DT,
    T_OPEN_LOOP,
    LogCapture,
    fmpy_input,
    free,
    get_real,
    initialize,
    open_instance,
    reference_cvodes,
    reference_rk4,
    relative_deviation,
    set_real,
    vrs,
)

TOLERANCE = 1e-6
"""Largest deviation from the CasADi run, as a fraction of each output's range (acceptance check 2)."""

FINE_STEP = 0.005
"""Internal step (s) of the CS FMU compared with CVODES."""

CVODE_RTOL = 1e-10
"""Relative tolerance of FMPy's CVode for the ME runs."""


@pytest.fixture(scope="module")
def case(htauv_model, htauv_open_loop):
    t, x0, U = htauv_open_loop
    return {"t": t, "x0": x0, "U": U, "input": fmpy_input(htauv_model, t, U),
            "rk4": reference_rk4(htauv_model, x0, U)[1], "cvodes": reference_cvodes(htauv_model, x0, t, U)}


def run_fmpy(model, path, fmi_type, case):
    names = list(model.output_names)
    start = {n: float(v) for n, v in zip(model.state_names, case["x0"])}
    res = simulate_fmu(str(path), fmi_type=fmi_type, stop_time=T_OPEN_LOOP, output_interval=DT, step_size=DT,
                       input=case["input"], output=names, start_values=start, relative_tolerance=CVODE_RTOL)
    # the last row at each grid time (after an input change at that time)
    rows = [int(np.nonzero(np.isclose(res["time"], tk, rtol=0, atol=1e-9))[0][-1]) for tk in case["t"]]
    return np.column_stack([res[n][rows] for n in names])


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_cs_matches_casadi_rk4_of_the_same_step(built_fmu, htauv_model, case, fmi_version):
    Y = run_fmpy(htauv_model, built_fmu(htauv_model, fmi_version), "CoSimulation", case)
    dev = relative_deviation(Y, case["rk4"])
    assert dev.max() <= TOLERANCE, dict(zip(htauv_model.output_names, dev))


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_me_matches_casadi_cvodes(built_fmu, htauv_model, case, fmi_version):
    Y = run_fmpy(htauv_model, built_fmu(htauv_model, fmi_version), "ModelExchange", case)
    dev = relative_deviation(Y, case["cvodes"])
    assert dev.max() <= TOLERANCE, dict(zip(htauv_model.output_names, dev))


def test_cs_with_a_fine_step_matches_casadi_cvodes(built_fmu, htauv_model, case):
    path = built_fmu(htauv_model, 3, "cs", step_size=FINE_STEP)
    Y = run_fmpy(htauv_model, path, "CoSimulation", case)
    dev = relative_deviation(Y, case["cvodes"])
    assert dev.max() <= TOLERANCE, dict(zip(htauv_model.output_names, dev))


def test_the_run_exercises_the_actuator_limits(htauv_model, case):
    """The reference run saturates the elevator rate and moves the piston over most of its stroke."""
    delta = case["cvodes"][:, htauv_model.output_index("delta")]
    d_p = case["cvodes"][:, htauv_model.output_index("d_p")]
    rate = np.abs(np.diff(delta)) / DT
    assert rate.max() == pytest.approx(htauv_model.params.elevator.max_rate, rel=0.05)
    assert np.ptp(d_p) > 0.5 * (htauv_model.params.piston.stroke_max - htauv_model.params.piston.stroke_min)


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_directional_derivatives_match_the_casadi_jacobian(built_fmu, htauv_model, htauv_open_loop, fmi_version):
    import casadi as ca

    m = htauv_model
    path = built_fmu(m, fmi_version)
    vr = vrs(path)
    _, x0, U = htauv_open_loop
    x = ca.SX.sym("x", m.nx)
    u = ca.SX.sym("u", m.nu)
    jac = ca.Function("j", [x, u], [ca.jacobian(ca.vertcat(m.f(x, u, m.p0), m.h(x, u, m.p0)), ca.vertcat(x, u))])
    J = np.asarray(jac(x0, U[0]))
    log = LogCapture()
    fmu = open_instance(path, "me", log)
    try:
        initialize(fmu, start={vr[n]: v for n, v in zip(m.state_names, x0)})  # the steady dive, not the FMU's rest
        set_real(fmu, [vr[n] for n in m.input_names], U[0])
        unknowns = [vr[f"der({n})"] for n in m.state_names] + [vr[n] for n in m.output_names]
        knowns = [vr[n] for n in m.state_names + m.input_names]
        for j, known in enumerate(knowns):
            col = fmu.getDirectionalDerivative(unknowns, [known], [1.0])
            np.testing.assert_allclose(col, J[:, j], rtol=1e-12, atol=1e-12)
        if fmi_version == 3:
            w = np.linspace(-1.0, 1.0, len(unknowns))
            adj = fmu.getAdjointDerivative(unknowns, knowns, list(w), nSensitivity=len(knowns))
            np.testing.assert_allclose(adj, J.T @ w, rtol=1e-12, atol=1e-12)
        assert get_real(fmu, [vr["V"]])[0] == pytest.approx(float(m.output(x0, U[0])[m.output_index("V")]), rel=1e-15)
    finally:
        free(fmu)


def test_a_step_that_is_not_a_multiple_of_the_fixed_step_ends_with_a_shorter_one(built_fmu, htauv_model,
                                                                                  htauv_open_loop):
    from plant.simulate import step_function

    m = htauv_model
    path = built_fmu(m, 2, "cs")
    vr = vrs(path)
    _, x0, U = htauv_open_loop
    fmu = open_instance(path, "cs", LogCapture())
    try:
        initialize(fmu, start={vr[n]: v for n, v in zip(m.state_names, x0)})  # the steady dive, not the FMU's rest
        set_real(fmu, [vr[n] for n in m.input_names], U[0])
        fmu.doStep(0.0, 0.33)  # 6 fixed steps of 0.05 s, then one of 0.03 s
        x_fmu = get_real(fmu, [vr[n] for n in m.state_names])
    finally:
        free(fmu)
    x = step_function(m, 0.3, method="rk4", substeps=6)(x0, U[0], m.p0)
    x = np.asarray(step_function(m, 0.03, method="rk4", substeps=1)(x, U[0], m.p0)).ravel()
    np.testing.assert_allclose(x_fmu, x, rtol=1e-13, atol=1e-15)
