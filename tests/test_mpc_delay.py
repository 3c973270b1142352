"""The computational delay (``[mpc] computational_delay``): the setting, the command's timing in the closed
loop, the MPC's one-step prediction against what the plant does, and the default path unchanged."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller.baselines import PidController
from controller.missions.closed_loop import run_mission
from controller.mpc.controller import MpcController
from controller.settings import COMPUTATIONAL_DELAYS, load_settings
from plant.errors import ParameterError
from plant.simulate import CasadiPlant

PITCH_OFFSET = math.radians(1.0)
"""rad: the start's pitch away from the trim, so that the first samples move every state."""
SHORT = 30.0
"""s: the short noise-free runs (60 samples: the transient from the pitch offset and its settling)."""
PREDICTION_TOL = 0.25
"""The one-step prediction's largest error in pitch and elevator angle, as a fraction of the largest
one-sample move of that state. Measured (htauv preset, 1 deg offset): 0.09 in pitch, 0.03 in elevator,
from the servo's rate clip, which the linear phase model does not have."""
MISMATCH_FRACTION = 0.5
"""The elevator prediction of a delaying MPC whose command acts at once misses by at least this fraction
of the elevator's largest one-sample move (measured: 1.0)."""
PREDICTED = ("theta", "delta")


@pytest.fixture(scope="module")
def delayed_settings():
    return load_settings(mpc={"computational_delay": "one_step"})


def _offset_start(ctrl: MpcController) -> np.ndarray:
    x0 = np.array(ctrl.mission.initial_state(), dtype=float)
    x0[ctrl.model.state_index("theta")] += PITCH_OFFSET
    return x0


class _ActsAtOnce:
    """A delaying controller presented to the loop as one without the delay (what a loop must never do
    silently): its commands act over the sample they are computed in."""

    command_delay = 0

    def __init__(self, ctrl: MpcController) -> None:
        self._ctrl = ctrl

    def __getattr__(self, name: str):
        return getattr(self._ctrl, name)


def _logged_inputs(result, model) -> np.ndarray:
    """The inputs of the controller's log, one row a step, shape (n, nu)."""
    return np.column_stack([result.log[n] for n in model.input_names])


def _recording(ctrl) -> list[np.ndarray]:
    """Record every command ``ctrl.step`` returns (the list grows as the loop runs)."""
    returned: list[np.ndarray] = []
    step = ctrl.step

    def recorded(t, y):
        u = step(t, y)
        returned.append(np.array(u))
        return u

    ctrl.step = recorded
    return returned


def _prediction_errors(result, model) -> dict[str, tuple[float, float]]:
    """Per predicted state: the largest |x_{k+1|k} - x_{k+1}| and the largest one-sample move of the state."""
    out = {}
    for name in PREDICTED:
        true = result.x[:, model.state_index(name)]
        error = np.abs(result.log[f"{name}_pred"][:-1] - true[1:]).max()
        out[name] = (float(error), float(np.abs(np.diff(true)).max()))
    return out


@pytest.fixture(scope="module")
def delayed_run(model, delayed_settings):
    ctrl = MpcController(model, delayed_settings)
    first = ctrl.initial_command
    returned = _recording(ctrl)
    return first, returned, run_mission(ctrl, noise=False, x0=_offset_start(ctrl), t_end=SHORT)


# ---------------------------------------------------------------------------- the setting
def test_the_setting_defaults_to_none_and_names_the_samples():
    assert load_settings().mpc.computational_delay == "none"
    assert COMPUTATIONAL_DELAYS == {"none": 0, "one_step": 1}


@pytest.mark.parametrize("value", ["two_steps", 1, True, ""])
def test_a_bad_delay_is_refused_naming_the_key(value):
    with pytest.raises(ParameterError, match=r"The 'mpc.computational_delay' setting must be one of "
                                             r"\['none', 'one_step'\]. Got .* instead"):
        load_settings(mpc={"computational_delay": value})


def test_every_controller_declares_the_settings_delay(model, settings, delayed_settings):
    for cls in (MpcController, PidController):
        assert cls(model, settings).command_delay == 0
        ctrl = cls(model, delayed_settings)
        assert ctrl.command_delay == 1
        np.testing.assert_array_equal(ctrl.initial_command, ctrl.mission.spec.trim.u)


# ---------------------------------------------------------------------------- the loop
class _Counter:
    """A controller whose k-th command is k in every input, declaring ``command_delay``."""

    sample_time = 0.5
    measured = ("z",)

    def __init__(self, model, command_delay: int) -> None:
        self.model = model
        self.command_delay = command_delay
        self.initial_command = np.full(model.nu, -1.0)
        self.k = 0

    def reset(self) -> None:
        self.k = 0

    def step(self, t, y):
        self.k += 1
        return np.full(self.model.nu, float(self.k - 1))


@pytest.fixture(scope="module")
def rk4_plant(model):
    return CasadiPlant(model, method="rk4", rk4_step=0.05)


@pytest.fixture(scope="module")
def dive(glide_trims):
    """The start of the runs of controllers without a mission: the 25 deg dive."""
    return glide_trims["htauv-dive"][1].x


@pytest.mark.parametrize(("declared", "argument", "delayed"), [(0, None, False), (0, 0, False), (0, 1, True),
                                                                (1, None, True), (1, 1, True)])
def test_the_loop_applies_each_command_over_its_sample(model, rk4_plant, dive, declared, argument, delayed):
    ctrl = _Counter(model, declared)
    result = run_mission(ctrl, plant=rk4_plant, noise=False, x0=dive, t_end=2.0, command_delay=argument)
    steps = np.arange(4.0)
    expected = np.concatenate([[-1.0], steps[:-1]]) if delayed else steps
    np.testing.assert_array_equal(result.u, np.repeat(expected[:, None], model.nu, axis=1))


def test_a_delaying_controller_is_refused_a_loop_without_the_delay(model, rk4_plant, dive):
    with pytest.raises(ParameterError, match=r"The 'command_delay' argument must be 1 or None for a controller "
                                             r"that declares a one-sample delay .* Got 0 instead"):
        run_mission(_Counter(model, 1), plant=rk4_plant, x0=dive, t_end=2.0, command_delay=0)


@pytest.mark.parametrize("value", [2, -1, True, 0.5])
def test_a_bad_loop_delay_is_refused(model, rk4_plant, dive, value):
    with pytest.raises(ParameterError, match=r"The 'command_delay' argument must be 0, 1 or None"):
        run_mission(_Counter(model, 0), plant=rk4_plant, x0=dive, t_end=2.0, command_delay=value)


def test_a_bad_declaration_or_initial_command_is_refused(model, rk4_plant, dive):
    ctrl = _Counter(model, 2)
    with pytest.raises(ParameterError, match=r"The controller's 'command_delay' must be 0 or 1 samples. Got 2"):
        run_mission(ctrl, plant=rk4_plant, x0=dive, t_end=2.0)
    ctrl = _Counter(model, 1)
    ctrl.initial_command = np.full(model.nu + 1, 0.0)
    with pytest.raises(ParameterError, match=rf"'initial_command' must have {model.nu} finite inputs"):
        run_mission(ctrl, plant=rk4_plant, x0=dive, t_end=2.0)
    del ctrl.initial_command
    with pytest.raises(ParameterError, match=r"needs the controller's 'initial_command'"):
        run_mission(ctrl, plant=rk4_plant, x0=dive, t_end=2.0)


def test_the_baseline_is_delayed_without_compensation(model, delayed_settings, rk4_plant):
    ctrl = PidController(model, delayed_settings)
    first = ctrl.mission.spec.trim.u.copy()
    returned = _recording(ctrl)
    result = run_mission(ctrl, plant=rk4_plant, noise=False, x0=_offset_start(ctrl), t_end=5.0)
    np.testing.assert_array_equal(result.u[0], first)
    np.testing.assert_array_equal(result.u[1:], returned[:-1])
    np.testing.assert_array_equal(_logged_inputs(result, model), result.u)


# ---------------------------------------------------------------------------- the MPC's prediction
def test_the_delaying_mpc_commands_act_one_sample_late(model, delayed_run):
    first, returned, result = delayed_run
    np.testing.assert_array_equal(result.u[0], first)
    np.testing.assert_array_equal(result.u[1:], returned[:-1])
    assert np.abs(np.diff(result.u[:, 0])).max() > 0.0  # the elevator moves: the timing is visible


def test_the_log_gives_each_row_the_command_acting(model, delayed_run):
    _, _, result = delayed_run
    np.testing.assert_array_equal(_logged_inputs(result, model), result.u)


def test_the_one_step_prediction_matches_the_plant(model, delayed_run):
    _, _, result = delayed_run
    for name, (error, move) in _prediction_errors(result, model).items():
        assert move > 0.0
        assert error < PREDICTION_TOL * move, (name, error, move)


def test_the_prediction_misses_when_the_command_acts_at_once(model, delayed_settings):
    ctrl = MpcController(model, delayed_settings)
    result = run_mission(_ActsAtOnce(ctrl), noise=False, x0=_offset_start(ctrl), t_end=SHORT)
    error, move = _prediction_errors(result, model)["delta"]
    assert error > MISMATCH_FRACTION * move


def test_the_phase_logic_sees_the_vehicle_at_the_next_sample(model):
    """The mission is asked about t + Ts at the predicted depth; the phase it then decides is the one the
    log gives the next row, whose command it bounds (the summary finds no elevator of the wrong sign)."""
    settings = load_settings(mission={"cycles": 1, "shallow_depth": 2.0, "deep_depth": 6.0},
                             mpc={"computational_delay": "one_step"})
    ctrl = MpcController(model, settings)
    seen, decided = [], []
    update = ctrl.mission.update

    def recording(nav):
        seen.append(nav)
        switched = update(nav)
        decided.append(int(ctrl.mission.spec.phase))
        return switched

    ctrl.mission.update = recording  # type: ignore[method-assign]
    result = run_mission(ctrl, noise=False, t_end=40.0)
    ctrl.mission.update = update  # type: ignore[method-assign]
    assert len(seen) == result.t.size
    np.testing.assert_array_equal([n.t for n in seen], result.t + ctrl.sample_time)
    np.testing.assert_array_equal([n.depth for n in seen], result.log["z_pred"])
    np.testing.assert_array_equal(result.log["phase"][1:], decided[:-1])
    assert np.unique(result.log["phase"]).size == 2  # the turn is inside the run
    summary = result.summary()
    assert summary["elevator_sign_violation"] == 0.0
    assert summary["elevator_cmd_rate_violation"] == 0.0


# ---------------------------------------------------------------------------- the default path
def test_the_default_path_has_no_delay(model, settings, rk4_plant):
    """Without the delay the loop applies each command at once and the log is as it always was."""
    ctrl = MpcController(model, settings)
    result = run_mission(ctrl, plant=rk4_plant, seed=1, dropout=0.05, t_end=10.0)
    np.testing.assert_array_equal(result.u, _logged_inputs(result, model))
    assert not [name for name, _ in ctrl.log_columns if name.endswith("_pred")]
    again = run_mission(MpcController(model, load_settings(mpc={"computational_delay": "none"})),
                        plant=rk4_plant, seed=1, dropout=0.05, t_end=10.0, command_delay=0)
    np.testing.assert_array_equal(again.u, result.u)


def test_the_fmu_plant_flies_the_same_delayed_loop(model, built_fmu):
    """Against the plant FMU (``htauv cosim``'s plant) the delayed loop is the one against its RK4 step: the
    same numbers by construction (the FMU step is CasADi's C of that RK4 step), the turn included."""
    from fmu_support import DEFAULT_STEP_SIZE

    from fmu.cosim import FmuPlant

    settings = load_settings(mission={"cycles": 1, "shallow_depth": 2.0, "deep_depth": 6.0},
                             mpc={"computational_delay": "one_step"})
    reference = run_mission(MpcController(model, settings), seed=2, rk4_step=DEFAULT_STEP_SIZE, t_end=40.0)
    with FmuPlant(built_fmu(model, 2, "cs")) as plant:
        result = run_mission(MpcController(model, settings), plant=plant, seed=2, t_end=40.0)
    np.testing.assert_array_equal(result.u, reference.u)
    np.testing.assert_array_equal(result["theta"], reference["theta"])
    assert np.unique(result.log["phase"]).size == 2
    for name in result.log:
        if name != "solve_time":
            np.testing.assert_array_equal(result.log[name], reference.log[name], err_msg=name)


def test_a_campaign_controller_takes_the_delay_from_its_settings():
    """A campaign's controller variant with ``mpc = {computational_delay = "one_step"}`` flies the delayed loop."""
    from controller.campaign import campaign_from_dict
    from controller.campaign.task import fly

    spec = campaign_from_dict({"runs": 1, "mission": {"cycles": 1, "shallow_depth": 2.0, "deep_depth": 5.0},
                               "controllers": {"delayed": {"kind": "mpc",
                                                           "mpc": {"computational_delay": "one_step"}}}})
    row, result = fly(spec, 0, "delayed")
    assert row["completed"] and result is not None
    assert "theta_pred" in result.log
    np.testing.assert_array_equal(np.column_stack([result.log[n] for n in result.model.input_names]), result.u)
