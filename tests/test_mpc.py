"""MPC unit checks: QP vs an independent solver (check 1), unconstrained law vs dlqr (check 2),
soft envelope (check 4), solver-failure fallback (check 5), offset-free tracking (check 6),
projection, settings and measurement errors."""

from __future__ import annotations

import math

import clarabel
import control
import numpy as np
import pytest
import scipy.sparse as sp

from controller.missions.closed_loop import run_mission
from controller.modes.phases import GLIDE_PHASES, Phase
from controller.modes.sawtooth import SawtoothMission
from controller.mpc.condensed import block_lengths
from controller.mpc.condensing import SLACK_UNIT
from controller.mpc.controller import FALLBACK_LQR, FALLBACK_NONE, FALLBACK_PLAN, MpcController
from controller.settings import load_settings, replace_settings
from plant.errors import ParameterError, TrimError

QP_MATCH_TOL = 1e-5
"""Check 1: first input within this fraction of each input's range of Clarabel's."""
LQR_MATCH_TOL = 1e-8
"""Check 2: relative difference of the unconstrained gain and control.dlqr."""
OFFSET_TOL_DEG = 0.1
"""Check 6: steady-state pitch error (deg)."""



def _clarabel(P, q, A, lo, hi) -> np.ndarray:
    """``min 1/2 v'Pv + q'v, lo <= A v <= hi`` by Clarabel at tolerance 1e-10."""
    up, dn = np.isfinite(hi), np.isfinite(lo)
    Ac = sp.csc_matrix(np.vstack([A[up], -A[dn]]))
    b = np.concatenate([hi[up], -lo[dn]])
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-10
    sol = clarabel.DefaultSolver(sp.csc_matrix(np.triu(P)), q, Ac, b,
                                 [clarabel.NonnegativeConeT(int(up.sum() + dn.sum()))], s).solve()
    assert "Solved" in str(sol.status)
    return np.asarray(sol.x)


def _random_parameters(qp, rng: np.random.Generator) -> np.ndarray:
    """A random feasible start: state near the trim, piston inside its stroke, previous
    elevator command inside the phase's bounds, random disturbance estimate."""
    dm = qp.dm
    states = dm.states
    dx0 = np.zeros(len(states))
    dx0[states.index("z")] = rng.uniform(-5, 5)
    dx0[states.index("theta")] = rng.uniform(-0.3, 0.3)
    dx0[states.index("v1")] = rng.uniform(-0.2, 0.1)
    dx0[states.index("v3")] = rng.uniform(-0.05, 0.05)
    dx0[states.index("q")] = rng.uniform(-0.1, 0.1)
    dp = rng.uniform(*next(a.travel for a in qp.actuators if a.state == "d_p"))
    dx0[states.index("d_p")] = dp - dm.x_trim[states.index("d_p")]
    dx0[states.index("delta")] = rng.uniform(-0.2, 0.2)
    d = rng.normal(0.0, [0.01, 0.002])
    xs, us = qp.target(d)
    u_prev = np.array([rng.uniform(*qp.input_bounds["delta_cmd"]), rng.uniform(*qp.input_bounds["piston_speed_cmd"])])
    return qp.parameters(dx0, d, xs, us, u_prev - dm.u_trim)


@pytest.mark.parametrize("phase", GLIDE_PHASES)
def test_qp_matches_clarabel_on_random_states(model, settings, phase):
    """Check 1: 20 random feasible starts, tight OSQP against Clarabel at 1e-10.

    Feasible: the envelopes hold without slack at Clarabel's solution. Where a slack is active its exact
    penalty leaves ADMM a slow tail, and whether OSQP reaches 1e-10 within its iteration limit there
    depends on the BLAS kernel (a start 1.7 m outside the depth envelope stalled on one and not another);
    the shipped settings' accuracy over whole missions, slacks included, is the next test's."""
    tight = replace_settings(settings, mpc={"osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 200000,
                                                     "polishing": True, "time_limit": 10.0}})
    qp = MpcController(model, tight).phase_qp(phase)
    lo, hi = (np.array([a.low for a in qp.actuators]), np.array([a.high for a in qp.actuators]))
    rng = np.random.default_rng(4)
    worst, checked = 0.0, 0
    for _ in range(200):
        ps = _random_parameters(qp, rng)
        exact = _clarabel(*qp.qp_data(ps))
        if np.max(exact[-2 * qp.ns:]) * SLACK_UNIT > 1e-6:
            continue
        sol = qp.solve(ps)
        assert sol.solved
        worst = max(worst, float(np.max(np.abs(sol.u0 - qp.plan_from_decision(exact)[0]) / (hi - lo))))
        checked += 1
        if checked == 20:
            break
    assert checked == 20 and worst <= QP_MATCH_TOL


DEFAULT_ACCURACY = 1e-3
"""A first input at the default OSQP settings is 'accurate' within this fraction of its range of Clarabel's."""
DEFAULT_ACCURATE_SHARE = 0.99
"""Share of the steps of a mission whose first input must be accurate (issue #4's requirement)."""


def test_default_settings_are_accurate_on_99_percent_of_a_mission(model, settings):
    """The shipped OSQP settings (eps 1e-4, polished) against Clarabel at 1e-10 on the QPs of a
    closed-loop cycle, each with the state, estimate and warm start the mission gave it."""
    ctrl = MpcController(model, settings)
    result = run_mission(ctrl, rk4_step=0.05, seed=1)
    names = ("delta_cmd", "piston_speed_cmd")
    span = np.array([model.actuator(n).high - model.actuator(n).low for n in names])
    got = np.column_stack([result.log[f"qp_{n}"] for n in names])
    want = np.array([ctrl.phase_qp(phase).plan_from_decision(_clarabel(*ctrl.phase_qp(phase).qp_data(ps)))[0]
                     for phase, ps in ctrl.qp_parameters()])
    accurate = np.all(np.abs(got - want) <= DEFAULT_ACCURACY * span, axis=1)
    assert len(accurate) > 500 and accurate.mean() >= DEFAULT_ACCURATE_SHARE


@pytest.mark.parametrize("horizon", [1, 3, 12, 40, 80])
@pytest.mark.parametrize("phase", GLIDE_PHASES)
def test_unconstrained_gain_is_dlqr_for_any_horizon(model, settings, horizon, phase):
    """Check 2: no blocking + Riccati terminal cost -> the MPC's unconstrained law is dlqr's."""
    s = replace_settings(settings, mpc={"horizon": horizon, "blocks": horizon, "soft_stride": 1})
    qp = MpcController(model, s).phase_qp(phase)
    Aa, Ba, Qa, Ra, Na = qp.augmented_lqr_problem()
    K_lqr, _, _ = control.dlqr(Aa, Ba, Qa, Ra, Na)
    K = qp.unconstrained_gain()
    # cost states theta, v1, v3, q, d_p, delta, thrust and the two free inputs (the thrust is held at zero)
    assert K.shape == K_lqr.shape == (2, 9)
    assert np.linalg.norm(K - K_lqr) <= LQR_MATCH_TOL * np.linalg.norm(K_lqr)


def test_move_blocking_changes_the_law_and_lengths_cover_the_horizon(model, settings):
    assert sum(block_lengths(40, 13)) == 40 and len(block_lengths(40, 13)) == 13
    assert block_lengths(5, 5) == [1] * 5
    qp = MpcController(model, settings).phase_qp(Phase.DIVE)
    Aa, Ba, Qa, Ra, Na = qp.augmented_lqr_problem()
    K_lqr, _, _ = control.dlqr(Aa, Ba, Qa, Ra, Na)
    assert np.linalg.norm(qp.unconstrained_gain() - K_lqr) > 1e-6 * np.linalg.norm(K_lqr)


def _trim_measurement(ctrl: MpcController, **changes: float) -> dict[str, float]:
    trim = ctrl.mission.spec.trim
    y = {n: trim[n] for n in ctrl.measured}
    y.update(changes)
    return y


def test_start_outside_pitch_envelope_returns_input_with_slack(model, settings):
    """Check 4: pitch beyond the soft envelope -> a feasible QP, an input, slack > 0."""
    ctrl = MpcController(model, settings)
    env = settings.mpc.envelope
    u = ctrl.step(0.0, _trim_measurement(ctrl, theta=env.pitch_min - math.radians(15)))
    log = ctrl.log()
    assert np.all(np.isfinite(u))
    assert log["status"][0] == 1 and log["fallback"][0] == FALLBACK_NONE
    assert log["slack_pitch"][0] > 1e-3
    lo, hi = ctrl.mission.spec.elevator_bounds
    assert lo <= u[0] <= hi and abs(u[1]) <= model.actuator("piston_speed_cmd").high


def test_solver_failure_falls_back_and_is_counted(model, settings):
    """Check 5: max_iter = 1 fails every QP; the mission runs on the fallback, counted in the log."""
    s = replace_settings(settings, mpc={"osqp": {"max_iter": 1}}, mission={"deep_depth": 12.0, "shallow_depth": 3.0})
    ctrl = MpcController(model, s)
    res = run_mission(ctrl, t_end=60.0, seed=2)
    n = res.t.size
    assert n == 120
    assert ctrl.failures == n
    assert np.all(res.log["status"] != 1)
    assert np.all(res.log["fallback"] == FALLBACK_LQR)  # no plan was ever solved
    summary = res.summary()
    assert summary["solver_failures"] == n
    assert summary["elevator_sign_violation"] == 0.0
    assert summary["piston_stroke_violation"] == 0.0
    assert np.all(np.isfinite(res.x))


def test_offset_free_under_unmodelled_pitch_moment(model, settings):
    """Check 6: constant unmodelled pitch moment (KM0 * V^2 = -1.6 N m, nose down, needing 6 deg less
    elevator) and measurement noise: the steady-state pitch error of a steady dive is below 0.1 deg."""
    s = replace_settings(settings, mission={"deep_depth": 2000.0})
    ctrl = MpcController(model, s)
    p = model.p0.copy()
    p[model.parameter_names.index("hydrodynamics.KM0")] = -3.0
    res = run_mission(ctrl, plant_params=p, t_end=240.0, seed=3)
    steady = res.t >= 140.0
    error_deg = math.degrees(float(np.mean(res.pitch_error()[steady])))
    assert abs(error_deg) < OFFSET_TOL_DEG
    # the filter sees the disturbance, and the target moves the elevator against it
    d_hat = np.array([np.mean(res.log[n][steady]) for n in ("d_pitch_hat", "d_buoyancy_hat")])
    assert d_hat[0] < -1e-2
    _, us = ctrl.phase_qp(Phase.DIVE).target(d_hat)
    assert us[0] < -math.radians(3)
    assert np.mean(res["delta_cmd"][steady]) < ctrl.mission.spec.trim["delta_cmd"] - math.radians(3)


def test_projection_keeps_hard_limits(model, settings):
    ctrl = MpcController(model, settings)
    rng = np.random.default_rng(0)
    for phase in GLIDE_PHASES:
        spec = ctrl.mission.phases[phase]
        for _ in range(200):
            u = rng.normal(0, [1.0, 0.01, 10.0])
            prev = np.array([rng.uniform(*spec.elevator_bounds), 0.0, 0.0])
            dp = rng.uniform(-0.06, 0.06)
            v = ctrl.project(u, prev, {"d_p": dp}, spec)
            assert v[2] == 0.0  # gliding: no thrust
            assert spec.elevator_bounds[0] <= v[0] <= spec.elevator_bounds[1]
            assert abs(v[0] - prev[0]) <= model.actuator("delta_cmd").rate_limit * ctrl.sample_time + 1e-15
            assert abs(v[1]) <= model.actuator("piston_speed_cmd").high
            assert -0.06 - 1e-15 <= dp + v[1] * ctrl.sample_time <= 0.06 + 1e-15


def test_measurement_forms_and_errors(model, settings):
    ctrl = MpcController(model, settings)
    y = _trim_measurement(ctrl)
    arr = np.array([y[n] for n in ctrl.measured])
    full = model.output(ctrl.mission.spec.trim.x, ctrl.mission.spec.trim.u)
    assert np.allclose(ctrl.measurement(y), arr)
    assert np.allclose(ctrl.measurement(full), arr)
    with pytest.raises(ParameterError, match="must have 5 entries"):
        ctrl.measurement([1.0, 2.0])
    # a name the mapping lacks, or a non-finite value, is a sensor dropout: NaN, counted
    before = ctrl.dropouts
    lacking = ctrl.measurement({"z": 0.0, "theta": 0.0})
    assert np.isnan(lacking[2:]).all() and lacking[:2].tolist() == [0.0, 0.0]
    assert np.isnan(ctrl.measurement([0.0, np.inf, 0.0, 0.0, 0.0])[1])
    assert ctrl.dropouts == before + 4


def test_reset_restarts_mission_and_log(model, settings):
    ctrl = MpcController(model, settings)
    ctrl.step(0.0, _trim_measurement(ctrl))
    ctrl.step(0.5, _trim_measurement(ctrl))
    assert len(ctrl.log()["t"]) == 2
    ctrl.reset()
    assert len(ctrl.log()["t"]) == 0 and ctrl.phase is Phase.DIVE and not ctrl.done


@pytest.mark.parametrize("changes, match", [
    ({"mpc": {"horizon": 0}}, r"'mpc.horizon' setting must be in \[1, 250\]"),
    ({"mpc": {"weights": {"theta": -1.0}}}, r"'mpc.weights.theta' setting must be in \[0.0, inf\]"),
    ({"mpc": {"blocks": 50}}, r"'mpc.blocks' setting must be at most 'mpc.horizon' = 40"),
    ({"mpc": {"mode": "nmpc"}}, r"'mpc.mode' setting must be one of \['lti', 'ltv'\]"),
    ({"mpc": {"envelope": {"pitch_min": 0.5, "pitch_max": 0.1}}}, "reversed"),
    ({"mission": {"shallow_depth": 60.0}}, r"range reversed"),
    ({"mission": {"glide_angle": 30.0}}, r"angles are in rad, not degrees"),
    ({"mpc": {"horizon": 2.5}}, r"'mpc.horizon' setting must be an integer"),
    ({"mpc": {"horizonn": 2}}, r"unknown setting 'mpc.horizonn'"),
])
def test_bad_settings_name_the_key(settings, changes, match):
    with pytest.raises(ParameterError, match=match):
        replace_settings(settings, **changes)


def test_settings_file_errors(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        load_settings(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[mpc\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_settings(bad)
    partial = tmp_path / "partial.toml"
    partial.write_text("[mpc]\nhorizon = 20\nblocks = 10\n")
    s = load_settings(partial)
    assert s.mpc.horizon == 20 and s.mpc.blocks == 10 and s.mission.cycles == 3


def test_glide_angle_without_trim_is_a_trim_error(model, settings):
    s = replace_settings(settings, mission={"glide_angle": math.radians(60)})
    with pytest.raises(TrimError, match="no steady dive with glide angle 60 deg"):
        SawtoothMission(model, s.mission)


def test_unweighted_integrator_has_no_terminal_cost(model, settings):
    # nothing weighs the piston position (an integrator): no stabilising Riccati solution
    s = replace_settings(settings, mpc={"weights": {"d_p": 0.0, "theta": 0.0, "q": 0.0}})
    with pytest.raises(ParameterError, match="no terminal cost"):
        MpcController(model, s)


def test_predicted_states_follow_the_model_recursion(model, settings):
    qp = MpcController(model, settings).phase_qp(Phase.CLIMB)
    ps = _random_parameters(qp, np.random.default_rng(7))
    sol = qp.solve(ps)
    dm = qp.dm
    n = len(dm.states)
    x = ps[:n].copy()
    d = ps[n:n + 2]
    for k in range(qp.N):
        x = dm.A @ x + dm.B @ (sol.plan[k] - dm.u_trim) + dm.c + dm.Bd @ d
        assert np.allclose(sol.states[k], x + dm.x_trim, rtol=0, atol=1e-10)


def test_failure_after_a_solved_step_applies_the_shifted_plan(model, settings):
    """Check 5, the plan branch: after a solved step, failures apply the previous plan shifted by
    one step per failure (projected onto the hard limits)."""
    ctrl = MpcController(model, settings)
    y = _trim_measurement(ctrl, theta=ctrl.mission.spec.trim["theta"] + 0.05)
    ctrl.step(0.0, y)
    plan = ctrl.phase_qp(Phase.DIVE).last.plan.copy()
    for phase in GLIDE_PHASES:
        ctrl.phase_qp(phase).backend.solver.update_settings(max_iter=1)
    u1 = ctrl.step(0.5, y)
    u2 = ctrl.step(1.0, y)
    log = ctrl.log()
    assert list(log["fallback"]) == [FALLBACK_NONE, FALLBACK_PLAN, FALLBACK_PLAN]
    assert ctrl.failures == 2
    free = [model.input_index(n) for n in ctrl.mission.spec.free_inputs]
    assert np.allclose(u1[free], plan[1], atol=1e-12) and np.allclose(u2[free], plan[2], atol=1e-12)
    assert u1[model.input_index("thrust_cmd")] == u2[model.input_index("thrust_cmd")] == 0.0


def test_public_osqp_api_gives_the_same_solution(model, settings):
    """Where an OSQP release has no extension object, solve() goes through the public API."""
    fast = MpcController(model, settings).phase_qp(Phase.DIVE)
    public = MpcController(model, settings).phase_qp(Phase.DIVE)
    public.backend.solver = _PublicOnly(public.backend.solver)
    rng = np.random.default_rng(7)
    for _ in range(5):
        ps = _random_parameters(fast, rng)
        a, b = fast.solve(ps), public.solve(ps)
        assert a.status == b.status and a.iterations == b.iterations
        np.testing.assert_array_equal(a.plan, b.plan)  # by construction: one OSQP solver, two entry points


class _PublicOnly:
    """An OSQP solver seen through its public methods only."""

    def __init__(self, solver) -> None:
        self._inner = solver

    def update(self, **kwargs) -> None:
        self._inner.update(**kwargs)

    def solve(self, **kwargs):
        return self._inner.solve(**kwargs)
