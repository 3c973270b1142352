"""Faults in a closed loop are not crashes: sensor dropouts are predicted through, a plant that cannot
be advanced ends the mission with a clear status and the log so far."""

from __future__ import annotations

import numpy as np
import pytest

from controller.baselines import PidController
from controller.closed_loop import STATUS_PLANT_FAILURE, run_mission
from controller.mpc import MpcController
from controller.settings import load_settings
from plant.errors import ParameterError, SolverError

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
        from plant.simulate import CasadiPlant

        self._inner = CasadiPlant(model)
        self.states, self.inputs, self.outputs = model.states, model.inputs, model.outputs
        self.left = failures_after

    def reset(self, x0, sample_time):
        return self._inner.reset(x0, sample_time)

    def advance(self, u):
        if self.left == 0:
            raise SolverError("integration failed between t = 5 s and 5.5 s: CV_TOO_MUCH_WORK")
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
