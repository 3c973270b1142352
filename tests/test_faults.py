"""Faults in a closed loop are not crashes: sensor dropouts are predicted through, a plant that cannot
be advanced ends the mission with a clear status and the log so far."""

from __future__ import annotations

import numpy as np
import pytest

from controller.baselines import PidController
from controller.missions.closed_loop import STATUS_PLANT_FAILURE, run_mission
from controller.missions.faults import SlowedActuator, StuckActuator, parameter_burst
from controller.modes.sawtooth import SawtoothMission
from controller.mpc.controller import MpcController
from controller.settings import load_settings
from plant.errors import ParameterError, PlantStepError
from plant.simulate import CasadiPlant

DROPOUT = 0.05
"""Share of measured values missing in the dropout missions (acceptance check 4)."""
DEPTH_ENVELOPE_TOL = 0.5
"""m: largest accepted depth-envelope violation (as the mission checks)."""


@pytest.fixture(scope="module")
def settings():
    return load_settings(mission={"cycles": 1, "shallow_depth": 3.0, "deep_depth": 20.0})


@pytest.mark.parametrize("controller", [MpcController, PidController])
def test_five_percent_dropouts_complete_within_the_envelope(htauv_model, settings, controller):
    ctrl = controller(htauv_model, settings)
    result = run_mission(ctrl, dropout=DROPOUT, seed=11)
    summary = result.summary()
    assert result.completed and result.status == "completed"
    assert summary["depth_envelope_violation"] < DEPTH_ENVELOPE_TOL
    assert summary["elevator_sign_violation"] == 0.0 and summary["piston_stroke_violation"] == 0.0
    expected = DROPOUT * result.t.size * len(ctrl.measured)
    assert 0.7 * expected < summary["dropouts"] < 1.3 * expected
    assert summary["dropouts"] == ctrl.dropouts == int(result.log["dropouts"].sum())
    assert np.all(np.isfinite(result.u))


def test_dropouts_leave_the_estimate_on_the_prediction(htauv_model, settings):
    """With every sensor missing the filter's estimate is its prediction, not NaN."""
    ctrl = MpcController(htauv_model, settings)
    y = {n: ctrl.mission.spec.trim[n] for n in ctrl.measured}
    ctrl.step(0.0, y)
    u = ctrl.step(0.5, [np.nan] * len(ctrl.measured))
    log = ctrl.log()
    assert np.all(np.isfinite(u)) and log["dropouts"].tolist() == [0.0, 5.0]
    assert np.all(np.isfinite([log[f"{n}_hat"][-1] for n in ctrl.states]))


class FailingPlant:
    """A plant that can be advanced a few times, then fails as an integrator would."""

    def __init__(self, model, failures_after: int) -> None:
        self._inner = CasadiPlant(model)
        self.states, self.inputs, self.outputs = model.states, model.inputs, model.outputs
        self.left = failures_after

    def reset(self, x0, sample_time):
        return self._inner.reset(x0, sample_time)

    def advance(self, u):
        if self.left == 0:
            raise PlantStepError("integration failed between t = 5 s and 5.5 s: CV_TOO_MUCH_WORK")
        self.left -= 1
        return self._inner.advance(u)


def test_a_plant_failure_ends_the_mission_with_its_status(htauv_model, settings, tmp_path):
    ctrl = MpcController(htauv_model, settings)
    result = run_mission(ctrl, plant=FailingPlant(htauv_model, 10), seed=1)
    assert not result.completed and result.failed
    assert result.status.startswith(f"{STATUS_PLANT_FAILURE} at t = 5 s: integration failed")
    assert result.t.size == 11 and result.log["t"].size == 11
    summary = result.summary()
    assert summary["steps"] == 11
    header = result.to_csv(tmp_path / "run.csv").read_text().splitlines()[0]
    assert "delta_cmd [rad]" in header


@pytest.mark.parametrize("kwargs, match", [
    ({"dropout": 1.0}, r"'dropout' argument must be a probability in \[0, 1\)\. Got 1\.0"),
    ({"dropout": -0.1}, r"'dropout' argument"),
    ({"seed": -1}, r"'seed' argument must be a non-negative integer\. Got -1"),
    ({"seed": 1.5}, r"'seed' argument"),
    ({"t_end": 0.2}, r"'t_end' argument must be at least one sample time \(0\.5 s\)\. Got 0\.2"),
    ({"t_end": 1e9}, r"has 2000000000 steps; at most 1000000"),
])
def test_bad_run_arguments_are_refused(htauv_model, settings, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        run_mission(MpcController(htauv_model, settings), **kwargs)


FAULT_TIME = 20.0
"""s: when the actuator faults of the checks below begin."""
STUCK_ANGLE = 0.1
"""rad: the angle the stuck elevator holds."""


def _plant_run(model, plant, u, steps, dt=0.5):
    x0 = SawtoothMission(model, load_settings().mission).initial_state()
    values = [plant.reset(x0, dt)]
    values += [plant.advance(u) for _ in range(steps)]
    return values


def test_a_stuck_elevator_holds_its_angle_from_its_time_on(htauv_model):
    plant = StuckActuator(CasadiPlant(htauv_model), "delta_cmd", time=FAULT_TIME, value=STUCK_ANGLE)
    u = np.zeros(htauv_model.nu)
    u[htauv_model.input_index("delta_cmd")] = -0.2
    values = _plant_run(htauv_model, plant, u, 80)
    assert values[40]["delta"] < -0.19  # commanded until t = 20 s
    assert abs(values[-1]["delta"] - STUCK_ANGLE) < 1e-6  # then stuck at 0.1 rad, whatever the command


def test_a_slowed_piston_moves_at_its_fraction_of_the_command(htauv_model):
    speed = 1e-3
    u = np.zeros(htauv_model.nu)
    u[htauv_model.input_index("piston_speed_cmd")] = -speed
    plant = SlowedActuator(CasadiPlant(htauv_model), "piston_speed_cmd", time=FAULT_TIME, fraction=0.25)
    values = _plant_run(htauv_model, plant, u, 60)
    before = (values[40]["d_p"] - values[30]["d_p"]) / 5.0
    after = (values[60]["d_p"] - values[50]["d_p"]) / 5.0
    assert before == pytest.approx(-speed, rel=1e-6)
    assert after == pytest.approx(-0.25 * speed, rel=1e-6)


def test_a_parameter_burst_raises_the_parameter_over_its_interval(htauv_model):
    p = parameter_burst(htauv_model, htauv_model.p0, "hydrodynamics.KM0", start=10.0, duration=5.0, increase=2.0)
    i = htauv_model.parameter_index("hydrodynamics.KM0")
    assert [p(t)[i] for t in (9.5, 10.0, 14.5, 15.0)] == [0.0, 2.0, 2.0, 0.0]
    # bit-identical by construction: the burst copies every other parameter unchanged
    assert np.array_equal(np.delete(p(12.0), i), np.delete(htauv_model.p0, i))


@pytest.mark.parametrize("build, match", [
    (lambda m, plant: StuckActuator(plant, "rudder_cmd", time=1.0, value=0.0),
     r"no input 'rudder_cmd' to fault"),
    (lambda m, plant: SlowedActuator(plant, "piston_speed_cmd", time=1.0,
                                                                            fraction=1.5),
     r"'fraction' argument must be in \[0, 1\]"),
    (lambda m, plant: StuckActuator(plant, "delta_cmd", time=-1.0, value=0.0),
     r"'time' argument must be >= 0 s"),
    (lambda m, plant: parameter_burst(m, m.p0, "hydrodynamics.KM9", start=0.0,
                                                                            duration=1.0, increase=1.0),
     r"unknown parameter 'hydrodynamics.KM9'"),
    (lambda m, plant: parameter_burst(m, m.p0, "hydrodynamics.KM0", start=0.0,
                                                                            duration=0.0, increase=1.0),
     r"duration > 0 s"),
])
def test_bad_fault_arguments_are_refused(htauv_model, build, match):
    with pytest.raises(ParameterError, match=match):
        build(htauv_model, CasadiPlant(htauv_model))
