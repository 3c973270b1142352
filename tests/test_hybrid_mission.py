"""The AUV mode: level inspection and hover legs under the MPC and the PID baseline, and the survey plan.

Each run is a closed loop on the nonlinear CasADi plant with the default measurement noise (seed 0).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.baselines import PidController
from controller.kinds import plan_controllers
from controller.missions.closed_loop import LIMIT_TOL, run_mission
from controller.missions.faults import parameter_burst
from controller.missions.plan import plan_from_dict
from controller.missions.plan_flight import PlanMission, fly_plan
from controller.modes.phases import Phase
from controller.mpc.controller import MpcController
from controller.reports.legs import leg_summaries, reversals
from controller.settings import load_settings

LEVEL_DEPTH_RMS = 0.1
"""m: depth error RMS of a level leg after its first 60 s, under the pitch-moment burst."""
LEVEL_DEPTH_MAX = 0.3
"""m: largest depth error of a level leg after its first 60 s, under the burst."""
PITCH_RECOVERY_DEG = 1.0
"""deg: the pitch is back within this of its set point..."""
PITCH_RECOVERY_TIME = 30.0
"""s: ...within this long after the burst ends."""
HOVER_DEPTH_BAND = 0.5
"""m: a hover holds the depth within this, from when it settled."""
HOVER_REVERSALS_PER_S = 0.1
"""Piston direction changes (of more than 0.1 mm) per second a hover may make: no chatter."""
RATE_TOL = 1e-9
"""Relative tolerance of the actuator rate checks."""

BURST_START, BURST_LENGTH = 150.0, 10.0


@pytest.fixture(scope="module")
def settings():
    return load_settings()


def _plan(*legs, depth=30.0):
    return plan_from_dict({"name": "test", "start": {"depth": depth, "rest": True}, "legs": list(legs)})


@pytest.fixture(scope="module")
def level_runs(model, settings):
    """An inspect leg at 30 m and 1 m/s from rest, a 10 s nose-down pitch-moment burst of half the elevator's
    moment authority at that speed, for the MPC and the PID baseline."""
    plan = _plan({"kind": "inspect", "depth": 30.0, "speed": 1.0, "distance": 300.0})
    e = model.params.elevator
    authority = abs(e.KM_delta) * e.max_angle * 1.0 ** 2  # N m at 1 m/s: KM_delta delta_max V^2
    burst = parameter_burst(model, model.p0, "hydrodynamics.KM0", start=BURST_START, duration=BURST_LENGTH,
                            increase=-0.5 * authority)
    runs = {}
    for cls in (MpcController, PidController):
        ctrl = cls(model, settings, PlanMission(model, plan, settings))
        runs[cls.name] = run_mission(ctrl, disturbance=burst, seed=0)
    return plan, runs


def _level_figures(result):
    after = result.t >= 60.0
    error = result["z"][after] - 30.0
    pitch_error = np.degrees(np.abs(result["theta"] - result.log["theta_ref"]))
    end = BURST_START + BURST_LENGTH
    late = np.flatnonzero((pitch_error > PITCH_RECOVERY_DEG) & (result.t >= end))
    recovery = float(result.t[late[-1]] + result.sample_time - end) if late.size else 0.0
    return float(np.sqrt(np.mean(error ** 2))), float(np.max(np.abs(error))), recovery


def test_level_leg_holds_depth_and_pitch_through_a_pitch_moment_burst(level_runs):
    _, runs = level_runs
    mpc = runs["MPC"]
    assert mpc.completed and np.count_nonzero(mpc.log["fallback"]) == 0
    rms, worst, recovery = _level_figures(mpc)
    assert rms <= LEVEL_DEPTH_RMS and worst <= LEVEL_DEPTH_MAX, (rms, worst)
    assert recovery <= PITCH_RECOVERY_TIME, recovery
    # the burst really disturbed the pitch (the check is not vacuous)
    during = (mpc.t >= BURST_START) & (mpc.t < BURST_START + BURST_LENGTH + 5)
    assert np.max(np.abs(mpc["theta"] - mpc.log["theta_ref"])[during]) > math.radians(2.0)


def test_level_leg_reports_the_pid_baseline_beside_the_mpc(level_runs):
    plan, runs = level_runs
    pid = runs["PID"]
    assert pid.completed
    rms, worst, recovery = _level_figures(pid)
    assert all(math.isfinite(v) for v in (rms, worst, recovery))
    rows = [leg_summaries(r, plan)[0] for r in runs.values()]
    assert [r["controller"] for r in rows] == ["MPC", "PID"]
    # the leg ends on each controller's dead-reckoned distance (the PID's at the nominal speed)
    assert all(r["kind"] == "inspect" and r["distance"] == pytest.approx(300.0, rel=0.05) for r in rows)
    assert rows[0]["depth_error_rms"] < rows[1]["depth_error_rms"]  # the MPC holds the depth better


@pytest.fixture(scope="module")
def hover_runs(model, settings):
    """An inspect leg from rest, then a 300 s hover at 30 m (entered coasting at 1 m/s)."""
    plan = _plan({"kind": "inspect", "depth": 30.0, "speed": 1.0, "distance": 200.0},
                 {"kind": "hover", "depth": 30.0, "duration": 300.0})
    return plan, {r.name: r for r in fly_plan(plan_controllers(model, plan, settings), seed=0)}


@pytest.mark.parametrize("name", ["MPC", "PID"])
def test_hover_holds_depth_without_chatter(model, hover_runs, name):
    plan, runs = hover_runs
    r = runs[name]
    assert r.completed
    row = leg_summaries(r, plan)[1]
    assert row["kind"] == "hover" and row["depth_error_max"] <= HOVER_DEPTH_BAND, row
    held = r.log["leg"] == 1
    piston = model.actuator("piston_speed_cmd")
    assert np.max(np.abs(r["piston_speed_cmd"][held])) <= piston.high
    lo, hi = piston.travel
    assert lo <= np.min(r["d_p"][held]) and np.max(r["d_p"][held]) <= hi
    assert row["pumped_out_L"] >= 0.0 and math.isfinite(row["pumped_out_L"])
    assert row["piston_reversals"] <= HOVER_REVERSALS_PER_S * row["duration"], row
    # exactly 0 by construction: the hover holds these commands at the set point 0, not a computed value
    assert np.all(r["thrust_cmd"][held] == 0.0) and np.all(r["delta_cmd"][held] == 0.0)


def test_reversals_count_changes_of_direction_beyond_the_step():
    assert reversals(np.array([0.0, 1.0, 2.0, 1.0, 0.0, 1.0]), 0.5) == 2
    assert reversals(np.array([0.0, 0.3, 0.0, 0.3, 0.0]), 0.5) == 0  # within the step: no reversal
    assert reversals(np.zeros(0)) == 0


@pytest.fixture(scope="module")
def survey(survey_flight, settings):
    assert settings == load_settings()  # the shared flight's settings
    return survey_flight


def _switches(result):
    phase, leg = result.log["phase"], result.log["leg"]
    return np.flatnonzero((np.diff(phase) != 0) | (np.diff(leg) != 0)) + 1


@pytest.mark.parametrize("index", [0, 1], ids=["MPC", "PID"])
def test_the_survey_completes_within_every_limit(model, survey, index):
    plan, controllers, results = survey
    r = results[index]
    assert r.completed, r.status
    assert [e for _, _, e in controllers[index].mission.events].count("end") == len(plan.legs)
    rows = leg_summaries(r, plan)
    assert [row["kind"] for row in rows] == [leg.kind for leg in plan.legs]
    assert sum(row["solver_failures"] for row in rows) == 0
    Ts = r.sample_time
    for name, state in (("delta_cmd", "delta"), ("thrust_cmd", "thrust"), ("piston_speed_cmd", "d_p")):
        a = model.actuator(name)
        assert a.low <= np.min(r[name]) and np.max(r[name]) <= a.high, name
        # the states as integrated (CVODES: ~1e-24 N of thrust below zero while it rests there)
        assert a.travel[0] - LIMIT_TOL <= np.min(r[state]) and np.max(r[state]) <= a.travel[1] + LIMIT_TOL, state
        limit = a.rate_limit if a.rate_limit is not None else a.high  # a rate input: its speed limit
        rates = np.abs(np.diff(r[state])) / Ts
        assert np.max(rates) <= limit * (1 + RATE_TOL), (state, np.max(rates), limit)
        # at every switch of phase or leg the actuator moves within its rate
        at = _switches(r)
        assert at.size >= 2 * plan.legs[0]["cycles"] + len(plan.legs) - 2
        assert np.max(rates[np.minimum(at, rates.size - 1)]) <= limit * (1 + RATE_TOL), state
    phase = r.log["phase"].astype(int)
    cmd = r["delta_cmd"]
    assert np.all(cmd[phase == int(Phase.DIVE)] >= 0.0) and np.all(cmd[phase == int(Phase.CLIMB)] <= 0.0)
    # exactly 0 by construction: a glide holds the thrust command at the set point 0
    assert np.all(r["thrust_cmd"][(phase == int(Phase.DIVE)) | (phase == int(Phase.CLIMB))] == 0.0)
    top, bottom = plan.envelope
    assert np.max(r["z"]) <= bottom and np.min(r["z"]) >= top - 0.5


def test_the_survey_reports_energy_per_km_of_every_leg(survey):
    plan, _, results = survey
    for r in results:
        rows = leg_summaries(r, plan)
        assert all(math.isfinite(row["energy_Wh_per_km"]) and row["energy_Wh_per_km"] > 0 for row in rows)
        total = sum(row["energy_Wh"] for row in rows)
        assert total == pytest.approx(r["E_total"][-1] / 3600.0, rel=1e-2)
        inspect = next(row for row in rows if row["kind"] == "inspect")
        glide = next(row for row in rows if row["kind"] == "glide")
        assert inspect["energy_Wh_per_km"] > glide["energy_Wh_per_km"]  # propelled flight costs more per km


def test_mission_switches_carry_the_filter_and_warm_start(model, settings):
    """At each switch the estimate carries over (no jump in the estimated depth) and the new QP
    starts from the previous plan shifted (it solves in few iterations)."""
    plan = _plan({"kind": "inspect", "depth": 30.0, "speed": 1.0, "distance": 60.0},
                 {"kind": "hover", "depth": 30.0, "duration": 30.0})
    ctrl = MpcController(model, settings, PlanMission(model, plan, settings))
    r = run_mission(ctrl, seed=0)
    assert r.completed
    k = int(np.flatnonzero(np.diff(r.log["leg"]) != 0)[0]) + 1
    z_hat = r.log["z_hat"]
    assert abs(z_hat[k] - z_hat[k - 1]) < 0.05
    assert r.log["status"][k] == 1 and r.log["iterations"][k] <= 200
