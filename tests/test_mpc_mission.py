"""Check 3: the three-cycle sawtooth mission on the nonlinear htauv plant, MPC against the PID and
no-elevator baselines; logs, CSV, figure and summary table; an LTV mission."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from controller.baselines import (
    MARGIN_SLACK,
    MIN_GAIN_MARGIN,
    PHASE_MARGIN,
    NoElevatorController,
    PidController,
    tune_pid,
)
from controller.missions.closed_loop import LIMIT_TOL, run_mission
from controller.modes.phases import Phase
from controller.mpc.controller import MpcController
from controller.mpc.phase_model import discrete_model
from controller.reports.mission import summary_table, write_mission_outputs
from controller.settings import load_settings

SIGN_TOL = 1e-6
"""rad: elevator command sign tolerance per phase (issue 4, check 3)."""
DEPTH_ENVELOPE_TOL = 0.5
"""m: largest accepted depth-envelope violation (check 3)."""
GLIDE_ANGLE_TOL_DEG = 0.5
"""deg: steady glide angle of the MPC (40-85 % of each phase) against the requested 25 deg."""


@pytest.fixture(scope="module")
def runs(model, settings):
    """The three-cycle mission once per session for each controller (same noise seed)."""
    return {c.name: run_mission(c, seed=0) for c in (MpcController(model, settings), PidController(model, settings),
                                                     NoElevatorController(model, settings))}


def test_mission_completes_three_cycles(runs, settings):
    for r in runs.values():
        assert r.completed
        phase = r.log["phase"].astype(int)
        assert np.count_nonzero(np.diff(phase) != 0) == 2 * settings.mission.cycles - 1
        assert r.log["phase"][0] == int(Phase.DIVE) and r.log["phase"][-1] == int(Phase.CLIMB)


def test_elevator_sign_schedule_at_every_sample(runs):
    mpc = runs["MPC"]
    phase = mpc.log["phase"].astype(int)
    cmd = mpc["delta_cmd"]
    assert np.all(cmd[phase == int(Phase.DIVE)] >= -SIGN_TOL)
    assert np.all(cmd[phase == int(Phase.CLIMB)] <= SIGN_TOL)
    # the actual elevator follows within the servo lag: a sign change completes within the time the
    # rate limit needs to cross the whole deflection, plus the servo time constant
    model = mpc.model
    lag = model.params.elevator.max_angle / model.params.elevator.max_rate + model.params.elevator.time_constant
    n_lag = math.ceil(lag / mpc.sample_time) + 1
    delta = mpc["delta"]
    for k in np.flatnonzero(np.diff(phase) != 0) + 1:
        seg = slice(k + n_lag, None)
        nxt = np.flatnonzero(np.diff(phase[k:]) != 0)
        end = k + (nxt[0] + 1 if nxt.size else len(phase) - k)
        settled = delta[k + n_lag:end]
        if phase[k] == int(Phase.DIVE):
            assert np.all(settled >= -SIGN_TOL), seg
        else:
            assert np.all(settled <= SIGN_TOL), seg


def test_actuator_limits_never_exceeded(runs):
    for name in ("MPC", "PID"):
        s = runs[name].summary()
        for key in ("elevator_angle_violation", "elevator_cmd_rate_violation", "elevator_rate_violation",
                    "piston_speed_violation", "piston_stroke_violation", "elevator_sign_violation"):
            assert s[key] <= LIMIT_TOL, (name, key, s[key])


def test_depth_envelope_and_pitch_rms_beat_pid(runs):
    mpc, pid, noel = (runs[n].summary() for n in ("MPC", "PID", "no elevator"))
    assert mpc["depth_envelope_violation"] < DEPTH_ENVELOPE_TOL
    assert mpc["pitch_rms_deg"] < pid["pitch_rms_deg"]
    assert mpc["solver_failures"] == 0
    # the MPC reaches the requested glide angle; without the elevator the glide is much flatter
    # at the same piston (the source paper's figs 13-15: angle, speed and depth rate all smaller)
    for phase in ("dive", "climb"):
        assert abs(mpc[f"glide_angle_{phase}_deg"] - 25.0) < GLIDE_ANGLE_TOL_DEG
        assert noel[f"glide_angle_{phase}_deg"] < mpc[f"glide_angle_{phase}_deg"] - 5.0
        assert noel[f"speed_{phase}"] < mpc[f"speed_{phase}"]
        assert abs(noel[f"depth_rate_{phase}"]) < abs(mpc[f"depth_rate_{phase}"])
    assert noel["pitch_rms_deg"] > mpc["pitch_rms_deg"]


def test_pid_tuned_by_the_documented_rule(model, runs):
    pid = PidController(model, load_settings())
    for phase, spec in pid.mission.phases.items():
        g = tune_pid(discrete_model(model, spec.trim, pid.sample_time))
        assert g.phase_margin >= PHASE_MARGIN - MARGIN_SLACK
        assert g.gain_margin >= MIN_GAIN_MARGIN
        assert g.kp < 0  # a nose-down (positive) elevator lowers the pitch
        assert g.ti == pytest.approx(4 * g.td)
        assert g == pid.gains[phase]


def test_logs_csv_figure_and_table(runs, tmp_path):
    mpc = runs["MPC"]
    for name, _ in MpcController(mpc.model).log_columns:
        assert mpc.log[name].shape == mpc.t.shape
    paths = write_mission_outputs(list(runs.values()), tmp_path, "three cycles")
    with open(paths["csv:MPC"], newline="") as fh:
        rows = list(csv.reader(fh))
    header = [c.split(" [")[0] for c in rows[0]]
    for col in ("t", "z", "theta", "delta", "d_p", "delta_cmd", "piston_speed_cmd", "theta_ref", "phase",
                "slack_pitch", "slack_depth", "status", "iterations", "solve_time", "fallback"):
        assert col in header
    assert len(rows) == mpc.t.size + 1
    assert paths["figure"].stat().st_size > 10_000
    table = summary_table(list(runs.values()))
    assert "| pitch RMS error, whole mission [deg] |" in table and "no elevator" in table
    assert paths["summary"].read_text().count("\n") > 20


def test_ltv_mode_runs_a_mission_within_limits(model):
    s = load_settings(mpc={"mode": "ltv"}, mission={"cycles": 1, "shallow_depth": 3.0, "deep_depth": 15.0})
    ctrl = MpcController(model, s)
    r = run_mission(ctrl, seed=5)
    summary = r.summary()
    assert r.completed and summary["solver_failures"] == 0
    assert summary["elevator_sign_violation"] <= SIGN_TOL
    assert summary["depth_envelope_violation"] < DEPTH_ENVELOPE_TOL
    assert summary["piston_stroke_violation"] <= LIMIT_TOL
