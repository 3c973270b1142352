"""Open loop (check 2): FMPy's simulation of the CS and ME variants against CasADi's simulation.

* The Co-Simulation FMU integrates with fixed-step RK4 (0.05 s): it matches CasADi's simulation with the
  same method and step to 1e-6 of each output's range (bit for bit in practice), and a CS FMU with a
  0.005 s step matches CasADi's CVODES run to 1e-6 too. FMPy reads a CS FMU's outputs at the end of
  each step, before it sets the next input, so the references take the outputs with direct feed-through
  (the buoyancy engine's power) at the input held over that step.
* The Model-Exchange FMU under FMPy's CVode matches CasADi's CVODES run to 1e-6 of each output's range.
* The thrusters and the energy bookkeeping: the thrust follows its command with the lag and rate limit
  of ``[thruster]`` step for step as in CasADi's RK4, and the energy outputs are the time integrals
  of the power outputs.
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
    cvodes, cvodes_held = reference_cvodes(htauv_model, x0, t, U)
    return {"t": t, "x0": x0, "U": U, "input": fmpy_input(htauv_model, t, U),
            "rk4": reference_rk4(htauv_model, x0, U)[1], "cvodes": cvodes, "cvodes_held": cvodes_held}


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
    dev = relative_deviation(Y, case["cvodes_held"])
    assert dev.max() <= TOLERANCE, dict(zip(htauv_model.output_names, dev))


def test_the_run_exercises_the_actuator_limits(htauv_model, case):
    """The reference run saturates the elevator rate, moves the piston over most of its stroke, runs the
    thrusters between their limits and spends energy in each account."""
    m = htauv_model
    delta = case["cvodes"][:, m.output_index("delta")]
    d_p = case["cvodes"][:, m.output_index("d_p")]
    rate = np.abs(np.diff(delta)) / DT
    assert rate.max() == pytest.approx(m.params.elevator.max_rate, rel=0.05)
    assert np.ptp(d_p) > 0.5 * (m.params.piston.stroke_max - m.params.piston.stroke_min)
    thrust = case["cvodes"][:, m.output_index("thrust")]
    assert thrust.min() == pytest.approx(m.params.thruster.min_thrust, abs=1e-9)  # N
    assert thrust.max() == pytest.approx(m.params.thruster.max_thrust, rel=1e-6)
    for name in ("E_propulsion", "E_buoyancy", "E_hotel"):
        assert case["cvodes"][-1, m.output_index(name)] > 1.0, name  # J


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


# --------------------------------------------------------------------------- thrusters and energy
THRUST_RATE = 4.0
"""N/s: the thrusters' rate limit in the thrust checks, below the preset's 20 N/s, so that a step of the
command is rate-limited for a while before the first-order lag takes over."""

THRUST_COMMANDS = ((0.0, 10.0), (5.0, 25.0), (8.0, -5.0), (12.0, 3.0), (16.0, 1e6))
"""``(from t [s], thrust_cmd [N])``: full thrust, a command above the limit, one below it (a reversal the
forward-only thrusters cannot follow), a partial step and a huge one; commands out of range are
clipped by the model, as the elevator's are (the FMU refuses only non-finite inputs)."""

THRUST_RUN = 20.0
"""s: length of the thrust check."""

THRUST_ANALYTIC_TOL = 1e-3
"""N: RK4 at 0.05 s against the exact ramp-then-exponential response; the fmin/fmax kink where the
rate limit lets go falls inside a step, which costs RK4 its order there (measured 1.7e-4 N, 1.7e-5 of
the largest thrust)."""

ENERGY_TOLERANCE = 1e-6
"""Largest |E - integral of P| of each energy output over the run, relative to the energy spent."""

ENERGY_SUBSTEPS = 20
"""Communication steps per 0.5 s input interval in the energy check (0.025 s: Simpson's rule on them)."""


def servo_response(T0: float, command: float, t: np.ndarray, low: float, high: float, tau: float,
                   rate: float) -> np.ndarray:
    """Exact response of ``dT/dt = clip((clip(command, low, high) - T) / tau, -rate, rate)`` from ``T0``:
    a ramp at the rate limit until the lag's rate falls below it, then the first-order exponential."""
    target = min(max(command, low), high)
    gap = target - T0
    sign = 1.0 if gap >= 0 else -1.0
    t_ramp = max(abs(gap) - tau * rate, 0.0) / rate  # the lag's rate equals the limit at |gap| = tau * rate
    ramp = T0 + sign * rate * t
    T1 = T0 + sign * rate * t_ramp
    lag = target + (T1 - target) * np.exp(-(t - t_ramp) / tau)
    return np.where(t < t_ramp, ramp, lag)


def thrust_command(t: float) -> float:
    """The command of :data:`THRUST_COMMANDS` in force at ``t``."""
    return [c for start, c in THRUST_COMMANDS if t >= start - 1e-9][-1]


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_thrust_follows_its_command_with_the_lag_and_rate_limit(built_fmu, htauv_model, htauv_open_loop,
                                                                fmi_version):
    """thrust_cmd drives thrust exactly as in the CasADi model (RK4 step for step, out-of-range commands
    clipped), and that response is the first-order lag behind the rate limit of ``[thruster]``."""
    from plant.simulate import step_function

    m = htauv_model
    path = built_fmu(m, fmi_version, "cs")
    vr = vrs(path)
    _, x0, U = htauv_open_loop
    p = m.p0.copy()
    p[m.parameter_index("thruster.max_rate")] = THRUST_RATE
    n = round(THRUST_RUN / DT)
    commands = [thrust_command(k * DT) for k in range(n)]
    u = U[0].copy()
    j = m.input_index("thrust_cmd")
    fmu = open_instance(path, "cs", LogCapture())
    try:
        initialize(fmu, start={**{vr[name]: v for name, v in zip(m.state_names, x0)},
                               vr["thruster.max_rate"]: THRUST_RATE})
        X_fmu = [get_real(fmu, [vr[name] for name in m.state_names])]
        for k, c in enumerate(commands):
            u[j] = c
            set_real(fmu, [vr[name] for name in m.input_names], u)
            fmu.doStep(k * DT, DT)
            X_fmu.append(get_real(fmu, [vr[name] for name in m.state_names]))
        assert get_real(fmu, [vr["thrust_cmd"]])[0] == 1e6  # stored as set
    finally:
        free(fmu)
    X_fmu = np.array(X_fmu)
    F = step_function(m, DT, method="rk4", substeps=round(DT / 0.05))
    X = [x0]
    for c in commands:
        u[j] = c
        X.append(np.asarray(F(X[-1], u, p)).ravel())
    np.testing.assert_allclose(X_fmu, np.array(X), rtol=1e-12, atol=1e-12)
    # the thrust on its own: the exact servo response, segment by segment
    th = m.params.thruster
    thrust = X_fmu[:, m.state_index("thrust")]
    starts = [s for s, _ in THRUST_COMMANDS] + [THRUST_RUN]
    T0 = thrust[0]
    for (start, c), end in zip(THRUST_COMMANDS, starts[1:]):
        k0, k1 = round(start / DT), round(end / DT)
        t = np.arange(0, k1 - k0 + 1) * DT
        exact = servo_response(T0, c, t, th.min_thrust, th.max_thrust, th.time_constant, THRUST_RATE)
        np.testing.assert_allclose(thrust[k0:k1 + 1], exact, rtol=0, atol=THRUST_ANALYTIC_TOL,
                                   err_msg=f"from {start} s")
        T0 = exact[-1]
    rate = np.diff(thrust) / DT
    assert rate.max() == pytest.approx(THRUST_RATE, rel=1e-12)  # ramps at the limit, never faster
    assert rate.min() == pytest.approx(-THRUST_RATE, rel=1e-12)
    assert thrust.min() >= th.min_thrust and thrust.max() <= th.max_thrust


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_energy_outputs_are_the_integrals_of_the_power_outputs(built_fmu, htauv_model, htauv_open_loop,
                                                               fmi_version):
    """Over the open-loop run (thrust, piston both ways, hotel load) each energy output of the FMU equals
    Simpson's rule on its power output, read every 0.025 s, to 1e-6 of the energy spent; E_total is
    their sum."""
    m = htauv_model
    path = built_fmu(m, fmi_version, "cs")
    vr = vrs(path)
    _, x0, U = htauv_open_loop
    accounts = ("propulsion", "buoyancy", "hotel")
    p_vr = [vr[f"P_{a}"] for a in accounts]
    e_vr = [vr[f"E_{a}"] for a in accounts] + [vr["E_total"]]
    h = DT / ENERGY_SUBSTEPS
    weights = np.ones(ENERGY_SUBSTEPS + 1)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    weights *= h / 3.0
    fmu = open_instance(path, "cs", LogCapture())
    try:
        initialize(fmu, start={vr[name]: v for name, v in zip(m.state_names, x0)})
        E = [get_real(fmu, e_vr)]
        integral = [np.zeros(len(accounts))]
        t = 0.0
        for u in U:
            set_real(fmu, [vr[name] for name in m.input_names], u)
            P = [get_real(fmu, p_vr)]  # the input of this interval applied
            for _ in range(ENERGY_SUBSTEPS):
                fmu.doStep(t, h)
                t += h
                P.append(get_real(fmu, p_vr))  # still this interval's input
            integral.append(integral[-1] + weights @ np.array(P))
            E.append(get_real(fmu, e_vr))
    finally:
        free(fmu)
    E, integral = np.array(E), np.array(integral)
    spent = E[-1, :3] - E[0, :3]
    assert np.all(spent > 1.0), dict(zip(accounts, spent))  # J: every account is used
    error = np.max(np.abs(E[:, :3] - E[0, :3] - integral), axis=0) / spent
    assert error.max() <= ENERGY_TOLERANCE, dict(zip(accounts, error))
    np.testing.assert_allclose(E[:, 3], E[:, :3].sum(axis=1), rtol=1e-14, atol=1e-12)
