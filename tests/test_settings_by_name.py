"""Measurements, noise levels and weights are named by signal in the settings: adding a measured output
or changing a weight is a change to the settings file alone."""

from __future__ import annotations

import numpy as np
import pytest

from controller.missions.closed_loop import run_mission
from controller.modes.phases import Phase
from controller.mpc.controller import MpcController
from controller.settings import load_settings
from plant.errors import ParameterError

SHORT = {"cycles": 1, "shallow_depth": 3.0, "deep_depth": 15.0}
SPEED_NOISE = 0.005
"""m/s: noise standard deviation of the added speed measurement."""


def test_a_measured_output_added_by_the_settings_file_alone(tmp_path, htauv_model):
    path = tmp_path / "speed.toml"
    path.write_text(f"[estimator.measurements]\nV = {SPEED_NOISE}\n")
    ctrl = MpcController(htauv_model, load_settings(path, mission=SHORT))
    assert ctrl.measured == ("z", "theta", "q", "d_p", "delta", "V")
    assert ctrl.noise_std[-1] == SPEED_NOISE
    # the filter's measurement row of V is the exact Jacobian of the speed (it is no state)
    kf = ctrl._phases[Phase.DIVE].kf
    trim = ctrl.mission.phases[Phase.DIVE].trim
    states = ctrl.states
    row = kf.C[-1]
    assert row[states.index("v1")] == pytest.approx(trim["v1"] / trim["V"], rel=1e-12)
    assert row[states.index("v3")] == pytest.approx(trim["v3"] / trim["V"], rel=1e-12)
    assert np.any(kf.M[:, -1] != 0.0)  # the speed innovation corrects the estimate
    result = run_mission(ctrl, seed=4)
    summary = result.summary()
    assert result.completed and summary["solver_failures"] == 0
    assert summary["elevator_sign_violation"] == 0.0 and summary["piston_stroke_violation"] == 0.0
    noise = result.log["V_meas"] - result["V"]
    assert 0.5 * SPEED_NOISE < np.std(noise) < 2.0 * SPEED_NOISE  # the closed loop draws the V noise too
    assert "V_meas [m/s]" in [f"{n} [{u}]" for n, u in result.columns()]


def test_a_q_weight_changed_by_signal_name(tmp_path, htauv_model):
    path = tmp_path / "weights.toml"
    path.write_text("[mpc.weights]\ntheta = 6000.0\nv1 = 5.0\n")
    base = MpcController(htauv_model, load_settings(mission=SHORT))
    heavy = MpcController(htauv_model, load_settings(path, mission=SHORT))
    qb, qh = base.phase_qp(Phase.DIVE), heavy.phase_qp(Phase.DIVE)
    ith, iv1 = qh.dm.index("theta"), qh.dm.index("v1")
    assert qb.Q[ith, ith] == 3000.0 and qh.Q[ith, ith] == 6000.0 and qh.Q[iv1, iv1] == 5.0
    # bit-identical by construction: the other weights are the same settings values, copied
    assert np.array_equal(np.delete(np.diag(qb.Q), [ith, iv1]), np.delete(np.diag(qh.Q), [ith, iv1]))
    assert not np.allclose(qb.unconstrained_gain(), qh.unconstrained_gain())
    moves = MpcController(htauv_model, load_settings(mission=SHORT, mpc={"weights": {"delta_cmd_move": 60.0}}))
    assert moves.phase_qp(Phase.DIVE).S[0, 0] == 60.0


@pytest.mark.parametrize("changes, match", [
    ({"mpc": {"weights": {"x": 1.0}}}, r"unknown setting 'mpc\.weights\.x': expected a state other than x and z"),
    ({"mpc": {"weights": {"z": 1.0}}}, r"unknown setting 'mpc\.weights\.z'"),
    ({"mpc": {"weights": {"thrust_force": 1.0}}}, r"unknown setting 'mpc\.weights\.thrust_force'"),
    ({"mpc": {"weights": {"q": -2.0}}}, r"'mpc\.weights\.q' setting must be in \[0\.0, inf\] s\^2/rad\^2\. Got -2\.0"),
    ({"estimator": {"measurements": {"V": 0.0}}},
     r"'estimator\.measurements\.V' setting must be in \[1e-12, 1000000\.0\] m/s"),
    ({"estimator": {"measurements": {"speed": 0.1}}}, (r"unknown setting 'estimator\.measurements\.speed': expected a "
                                                       r"model output")),
    ({"estimator": {"process_noise": {"x": 0.1}}}, r"unknown setting 'estimator\.process_noise\.x'"),
    ({"estimator": {"std_z": 0.1}}, r"unknown setting 'estimator\.std_z' \(now 'estimator\.measurements\.z'\)"),
])
def test_names_that_name_no_signal_are_refused(changes, match):
    with pytest.raises(ParameterError, match=match):
        load_settings(**changes)


def test_names_of_another_vehicle_are_refused_by_the_controller(htauv_model):
    with pytest.raises(ParameterError, match=r"'mpc\.weights\.r_p1' setting names no state or input of the "
                                             r"'htauv' model"):
        MpcController(htauv_model, load_settings(mpc={"weights": {"r_p1": 1.0}}))
    with pytest.raises(ParameterError, match=r"'estimator\.measurements\.m_b' setting names no output of the "
                                             r"'htauv' model"):
        MpcController(htauv_model, load_settings(estimator={"measurements": {"m_b": 0.01}}))
