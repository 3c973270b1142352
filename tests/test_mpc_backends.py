"""The MPC's QP backends behind one protocol: OSQP (the default) and DAQP (``[mpc] solver = "daqp"``).

Statuses of both on a small QP with a known solution, DAQP's simple bounds and warm start, agreement
with Clarabel at 1e-10 on generated and recorded QPs in every mode, the fallback on a failed DAQP
solve, and missions, a campaign and the commands flown on DAQP.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from campaign_support import write_campaign
from test_mpc import QP_MATCH_TOL, _clarabel, _random_parameters, _trim_measurement

from controller.campaign import load_campaign, run_campaign
from controller.kinds import plan_controllers
from controller.missions.closed_loop import run_mission
from controller.missions.plan import plan_from_dict
from controller.missions.plan_flight import PlanMission, fly_plan
from controller.modes.phases import GLIDE_PHASES, Phase
from controller.mpc.backends import BACKENDS, DaqpBackend, OsqpBackend, QpProblem, QpStatus
from controller.mpc.controller import FALLBACK_LQR, FALLBACK_NONE, FALLBACK_PLAN, MpcController
from controller.reports.legs import leg_summaries
from controller.settings import replace_settings
from htauv_cli.main import main
from plant.errors import ParameterError

ACCURACY = 1e-3
"""A first input is 'accurate' within this fraction of its actuator's range of Clarabel's."""
ACCURATE_SHARE = 0.99
"""Share of a mode's steps whose first input must be accurate."""
SOLUTION_TOL = 1e-6
"""Decision-vector tolerance on the small QP (DAQP's primal tolerance; OSQP polished at eps 1e-4)."""

LEG_TOLERANCES = {"start": 0.5, "duration": 0.5, "distance": 0.5, "depth_error_rms": 0.005,
                  "depth_error_max": 0.005, "pitch_error_rms_deg": 0.1, "piston_reversals": 2,
                  "solver_failures": 0}
"""Largest difference of each leg figure between the survey flown on OSQP and on DAQP (s: one sample;
m; deg; counts). Both solve the same QP to within 1e-3 of each input's range; the level leg's cost is
nearly flat in the piston speed, where OSQP's first inputs scatter most, so its pitch and depth
errors differ by up to 0.02 deg and 1.5 mm here."""
LEG_RELATIVE_TOLERANCES = {"energy_Wh": 0.02, "energy_Wh_per_km": 0.02, "pumped_out_L": 0.02,
                           "piston_travel_mm": 0.03}
"""Relative tolerances of the leg figures that sum the piston's motion (0.3-0.8 % apart here, the level leg)."""
SOLVE_ACCURACY = 1e-3
"""Both backends' first inputs agree within this fraction of each input's range (:data:`QP_MATCH_TOL`'s scale)."""


def piston_sum_floor(model, key: str, duration: float) -> float:
    """The difference the solve accuracy alone allows in a leg's sum of the piston's motion over ``duration`` (s):
    ``SOLVE_ACCURACY`` of the piston speed's range all along the leg, as travel (mm) or as water volume (L).
    A hover moves the piston a few mm in all, so there the relative tolerances would ask for a few um."""
    piston = model.actuator("piston_speed_cmd")
    travel = SOLVE_ACCURACY * (piston.high - piston.low) * duration  # m
    if key == "piston_travel_mm":
        return 1e3 * travel
    if key == "pumped_out_L":
        return 1e3 * travel * 2.0 * math.pi * model.params.piston.radius ** 2
    return 0.0


def _small_problem(lower_sum: float) -> QpProblem:
    """``min 1/2 |v - (2, -3)|^2`` with ``-1 <= v_j <= 1`` as the rows ``2 v_j`` in ``[-2, 2]`` and
    ``v_0 + v_1 >= lower_sum`` between them (rows: bound on v_0, the sum, bound on v_1)."""
    P = np.eye(2)
    A = np.array([[2.0, 0.0], [1.0, 1.0], [0.0, 2.0]])
    entries = (np.array([0, 1]), np.array([0, 1]))
    a_entries = (np.array([0, 1, 1, 2]), np.array([0, 0, 1, 1]))
    return QpProblem(P=P, q=np.array([-2.0, 3.0]), A=A, l=np.array([-2.0, lower_sum, -2.0]),
                     u=np.array([2.0, np.inf, 2.0]), P_entries=entries, A_entries=a_entries,
                     bound_rows=np.array([0, 2]), bound_scale=np.array([2.0, 2.0]))


@pytest.mark.parametrize("backend", [OsqpBackend, DaqpBackend])
def test_each_backend_solves_a_small_qp_and_reports_infeasibility(settings, backend):
    """v* = (1, -0.5): v_0 at its bound, the sum row active (multipliers 3.5 and 2.5, by hand)."""
    solver = backend(_small_problem(0.5), settings.mpc)
    result = solver.solve()
    assert result.status == QpStatus.SOLVED and result.iterations >= 1 and result.solve_time >= 0.0
    np.testing.assert_allclose(result.x, [1.0, -0.5], atol=SOLUTION_TOL)
    bad = _small_problem(5.0)  # v_0 + v_1 >= 5 with both at most 1
    solver.update(bad.q, bad.l, bad.u)
    assert solver.solve().status == QpStatus.INFEASIBLE


def test_the_solver_setting_names_a_backend(model, settings):
    assert settings.mpc.solver == "osqp"
    ctrl = MpcController(model, replace_settings(settings, mpc={"solver": "daqp"}))
    assert {ctrl.phase_qp(p).backend.name for p in GLIDE_PHASES} == {"daqp"}
    with pytest.raises(ParameterError, match=re.escape(f"The 'mpc.solver' setting must be one of {list(BACKENDS)}. "
                                                       "Got 'qpoases' instead.")):
        replace_settings(settings, mpc={"solver": "qpoases"})
    with pytest.raises(ParameterError, match=r"The 'mpc.daqp.iter_limit' setting must be in \[1, 10000000\]"):
        replace_settings(settings, mpc={"daqp": {"iter_limit": 0}})


@pytest.fixture(scope="module")
def daqp_settings(settings):
    return replace_settings(settings, mpc={"solver": "daqp"})


def test_daqp_simple_bounds_are_the_input_boxes_and_slacks(model, daqp_settings):
    """Every variable's bound row has that variable alone; the general rows are the rest, each solution
    keeps the input boxes and the slacks' s >= 0 (DAQP's primal tolerance)."""
    qp = MpcController(model, daqp_settings).phase_qp(Phase.DIVE)
    problem = qp.problem()
    rows = problem.A[problem.bound_rows]
    np.testing.assert_array_equal(rows, np.diag(problem.bound_scale))
    assert problem.bound_rows.size == qp.n_variables and np.all(problem.bound_scale > 0)
    lo, hi = np.array([qp.input_bounds[a.input] for a in qp.actuators]).T
    rng = np.random.default_rng(11)
    for _ in range(10):
        sol = qp.solve(_random_parameters(qp, rng))
        assert sol.solved
        assert np.all(sol.plan >= lo - 1e-6 * (hi - lo)) and np.all(sol.plan <= hi + 1e-6 * (hi - lo))
        assert sol.slack_pitch >= 0.0 and sol.slack_depth >= 0.0


def test_daqp_warm_starts_from_the_previous_active_set_and_from_a_plan(model, daqp_settings):
    ctrl = MpcController(model, daqp_settings)
    qp = ctrl.phase_qp(Phase.DIVE)
    ps = _random_parameters(qp, np.random.default_rng(3))
    cold = qp.solve(ps)
    again = qp.solve(ps)
    assert cold.solved and again.solved and again.iterations < cold.iterations and again.iterations <= 2
    np.testing.assert_allclose(again.plan, cold.plan, rtol=0, atol=1e-9)
    fresh = MpcController(model, daqp_settings).phase_qp(Phase.DIVE)
    fresh.warm_start(cold.plan)  # the simple bounds active in the plan start the working set
    started = fresh.solve(ps)
    assert started.solved and started.iterations < cold.iterations
    np.testing.assert_allclose(started.plan, cold.plan, rtol=0, atol=1e-9)


def test_daqp_matches_clarabel_on_random_states(model, daqp_settings):
    """The active-set solution at DAQP's default tolerances is the exact one: as tight as OSQP at 1e-10."""
    worst = 0.0
    for phase in GLIDE_PHASES:
        qp = MpcController(model, daqp_settings).phase_qp(phase)
        span = np.array([a.high - a.low for a in qp.actuators])
        rng = np.random.default_rng(4)
        for _ in range(20):
            ps = _random_parameters(qp, rng)
            sol = qp.solve(ps)
            assert sol.solved
            ref = qp.plan_from_decision(_clarabel(*qp.qp_data(ps)))[0]
            worst = max(worst, float(np.max(np.abs(sol.u0 - ref) / span)))
    assert worst <= QP_MATCH_TOL


MODES_PLAN = {"name": "modes", "start": {"depth": 30.0, "rest": True},
              "legs": [{"kind": "inspect", "depth": 30.0, "speed": 1.0, "distance": 150.0},
                       {"kind": "hover", "depth": 30.0, "duration": 60.0}]}
"""Level flight and hover from rest at 30 m (the modes a sawtooth does not fly)."""


def _accurate_share(ctrl: MpcController, result) -> dict[str, float]:
    """Per mode (glide, level, hover): the share of steps whose logged first input is within
    :data:`ACCURACY` of Clarabel's on the same QP."""
    model = ctrl.model
    names = model.input_names
    span = np.array([model.actuator(n).high - model.actuator(n).low for n in names])
    got = np.column_stack([result.log[f"qp_{n}"] for n in names])
    shares: dict[str, list[bool]] = {}
    for k, (key, ps) in enumerate(ctrl.qp_parameters()):
        qp = ctrl.phase_qp(key)
        phase = key[1] if isinstance(key, tuple) else key
        free = [model.input_index(n) for n in qp.dm.inputs]
        want = qp.plan_from_decision(_clarabel(*qp.qp_data(ps)))[0]
        mode = {Phase.LEVEL: "level", Phase.HOVER: "hover"}.get(phase, "glide")
        shares.setdefault(mode, []).append(bool(np.all(np.abs(got[k, free] - want) <= ACCURACY * span[free])))
    return {mode: float(np.mean(v)) for mode, v in shares.items()}


def test_daqp_first_inputs_match_clarabel_on_99_percent_in_every_mode(model, daqp_settings):
    """Closed loops on DAQP: a sawtooth cycle (glides) and a plan (level flight, hover), each QP with the
    state, estimate and warm start its mission gave it."""
    s = replace_settings(daqp_settings, mission={"cycles": 1})
    glide = MpcController(model, s)
    shares = _accurate_share(glide, run_mission(glide, rk4_step=0.05, seed=1))
    plan = MpcController(model, s, PlanMission(model, plan_from_dict(MODES_PLAN), s))
    result = run_mission(plan, rk4_step=0.05, seed=1)
    assert result.completed
    shares.update(_accurate_share(plan, result))
    assert set(shares) == {"glide", "level", "hover"}
    assert min(shares.values()) >= ACCURATE_SHARE, shares


def test_daqp_and_osqp_agree_in_ltv_mode(model, settings):
    """The relinearised QP (new matrices every step) on both backends: the same first inputs."""
    runs = {}
    for solver in BACKENDS:
        s = replace_settings(settings, mpc={"mode": "ltv", "solver": solver})
        runs[solver] = run_mission(MpcController(model, s), rk4_step=0.05, seed=1, t_end=10.0)
    span = np.array([model.actuator(n).high - model.actuator(n).low for n in ("delta_cmd", "piston_speed_cmd")])
    for name, width in zip(("delta_cmd", "piston_speed_cmd"), span):
        assert np.all(runs["daqp"].log["status"] == QpStatus.SOLVED)
        assert np.max(np.abs(runs["daqp"].log[f"qp_{name}"] - runs["osqp"].log[f"qp_{name}"])) <= ACCURACY * width


def test_a_failed_daqp_solve_falls_back_and_the_next_starts_cold(model, daqp_settings):
    """The iteration limit is DAQP's bound: hit, the step applies the shifted plan and logs the status;
    with the limit back, the next solve starts from scratch and is solved again."""
    ctrl = MpcController(model, daqp_settings)
    y = _trim_measurement(ctrl, theta=ctrl.mission.spec.trim["theta"] + 0.05)
    ctrl.step(0.0, y)
    plan = ctrl.phase_qp(Phase.DIVE).last.plan.copy()
    backend = ctrl.phase_qp(Phase.DIVE).backend
    backend.solver.settings = {"iter_limit": 1}
    u1 = ctrl.step(0.5, y)
    backend.solver.settings = {"iter_limit": daqp_settings.mpc.daqp.iter_limit}
    ctrl.step(1.0, y)
    log = ctrl.log()
    assert list(log["fallback"]) == [FALLBACK_NONE, FALLBACK_PLAN, FALLBACK_NONE]
    assert list(log["status"]) == [QpStatus.SOLVED, QpStatus.ITERATION_LIMIT, QpStatus.SOLVED]
    free = [model.input_index(n) for n in ctrl.mission.spec.free_inputs]
    assert np.allclose(u1[free], plan[1], atol=1e-12) and ctrl.failures == 1


def test_daqp_iteration_limit_of_one_fails_every_qp_and_the_mission_flies_on_the_fallback(model, settings):
    s = replace_settings(settings, mpc={"solver": "daqp", "daqp": {"iter_limit": 1}},
                         mission={"deep_depth": 12.0, "shallow_depth": 3.0})
    ctrl = MpcController(model, s)
    res = run_mission(ctrl, t_end=30.0, seed=2)
    assert ctrl.failures == res.t.size == 60
    assert np.all(res.log["status"] == QpStatus.ITERATION_LIMIT)
    assert np.all(res.log["fallback"] == FALLBACK_LQR)
    assert res.summary()["piston_stroke_violation"] == 0.0 and np.all(np.isfinite(res.x))


def test_the_survey_plan_on_daqp_has_the_leg_figures_of_osqp(model, settings, survey_flight):
    """Acceptance: the survey plan completes on DAQP with OSQP's leg figures, within what solving the
    same QP to 1e-3 of each input's range moves them (:data:`LEG_TOLERANCES`). OSQP's flight is the shared
    survey's MPC (the shipped settings solve with OSQP)."""
    plan, _, flown = survey_flight
    assert settings.mpc.solver == "osqp" and set(BACKENDS) == {"osqp", "daqp"}
    runs = {"osqp": next(r for r in flown if r.name == "MPC")}
    s = replace_settings(settings, mpc={"solver": "daqp"})
    (runs["daqp"],) = fly_plan(plan_controllers(model, plan, s, baselines=False), seed=0)
    legs = {}
    for solver, result in runs.items():
        assert result.completed, (solver, result.status)
        legs[solver] = leg_summaries(result, plan)
    assert [r["kind"] for r in legs["daqp"]] == [r["kind"] for r in legs["osqp"]] == [leg.kind for leg in plan.legs]
    for a, b in zip(legs["osqp"], legs["daqp"]):
        for key, tol in LEG_TOLERANCES.items():
            assert math.isnan(a[key]) == math.isnan(b[key]) and not abs(a[key] - b[key]) > tol, (a["kind"], key)
        for key, rel in LEG_RELATIVE_TOLERANCES.items():
            tol = max(rel * abs(a[key]), piston_sum_floor(model, key, a["duration"]))
            assert not abs(a[key] - b[key]) > tol, (a["kind"], key, a[key], b[key])


SOLVER_CAMPAIGN = """name = "solvers"
runs = 2
seed = 5

[mission]
cycles = 1
shallow_depth = 2.0
deep_depth = 6.0

[controllers.OSQP]
kind = "mpc"
mpc = {solver = "osqp", horizon = 15, blocks = 6, soft_stride = 3}

[controllers.DAQP]
kind = "mpc"
mpc = {solver = "daqp", horizon = 15, blocks = 6, soft_stride = 3}

[uncertain.hydrodynamics]
KM = {distribution = "uniform", relative = 0.2}
"""


def test_a_campaign_compares_solvers_as_controller_variants(tmp_path):
    path = write_campaign(tmp_path, SOLVER_CAMPAIGN, "solvers.toml")
    spec = load_campaign(path)
    assert {c.name: c.settings.mpc.solver for c in spec.controllers} == {"OSQP": "osqp", "DAQP": "daqp"}
    rows = run_campaign(path, tmp_path / "out", executor="serial").rows.to_pylist()
    assert [r["status"] for r in rows] == ["completed"] * 4
    by = {(r["run_id"], r["controller"]): r for r in rows}
    for run in range(2):
        a, b = by[(run, "OSQP")], by[(run, "DAQP")]
        assert a["solver_failures"] == b["solver_failures"] == 0
        assert abs(a["pitch_rms"] - b["pitch_rms"]) <= 1e-3 * a["pitch_rms"]


@pytest.fixture
def daqp_backends_built(monkeypatch) -> list[str]:
    """The names of the DAQP backends built while the test runs (each phase QP builds one)."""
    built: list[str] = []

    def recording(problem, mpc):
        built.append(mpc.solver)
        return DaqpBackend(problem, mpc)

    monkeypatch.setitem(BACKENDS, "daqp", recording)
    return built


def test_mpc_and_mission_commands_take_the_solver_from_the_settings(tmp_path, daqp_backends_built, capsys):
    settings_file = tmp_path / "daqp.toml"
    settings_file.write_text('[mpc]\nsolver = "daqp"\n', encoding="utf-8")
    assert main(["mpc", "--no-baselines", "--cycles", "1", "--depth", "2:6", "--settings", str(settings_file),
                 "--out", str(tmp_path / "mpc")]) == 0
    assert daqp_backends_built == ["daqp", "daqp"]  # dive and climb
    plan = tmp_path / "short.toml"
    plan.write_text('name = "short"\n[start]\ndepth = 10.0\n[[legs]]\nkind = "inspect"\ndepth = 10.0\n'
                    'speed = 1.0\ndistance = 20.0\n', encoding="utf-8")
    assert main(["mission", str(plan), "--no-baselines", "--settings", str(settings_file),
                 "--out", str(tmp_path / "mission")]) == 0
    assert len(daqp_backends_built) > 2
    assert "completed" in capsys.readouterr().out
