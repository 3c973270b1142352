"""The MPC's compiled C core against the Python controller: ``[mpc] backend = "c"`` and the core's own phase
rule (``htauv_mpc_step`` through a commanded mission) give the Python backend's commands on recorded and random
measurement sequences, through every branch: each mode and switch, both fallbacks, dropouts (single and all),
the projection onto the bounds, the command rate and the reachable travel; instances are independent; the
settings the core cannot bake are refused naming the setting.

Both sides compute the same floating-point operations in the same order (generated constant arrays, the
ordered products of :mod:`controller.mpc.ordered`, OSQP's code set up from the exact matrices), so the
commands agree far inside the tolerance asked of them (1e-9 of each input's range); the largest difference
seen here is 0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from core_support import LEGS_PLAN

from controller.missions.closed_loop import run_mission
from controller.missions.plan import load_plan
from controller.missions.plan_flight import PlanMission
from controller.modes.phases import Phase
from controller.mpc.controller import FALLBACK_LQR, FALLBACK_NONE, FALLBACK_PLAN, MpcController
from controller.mpc.export.build import check_bakeable, write_sources
from controller.mpc.export.commanded import CommandedMission, leg_commands
from controller.mpc.export.tables import GLIDE_MODE, SETPOINT_NAMES
from controller.settings import replace_settings
from plant.errors import ParameterError

COMMAND_TOL = 1e-9
"""Largest difference of a command between the backends, as a fraction of the input's range (the issue's
bound; by construction both compute the same bits)."""


def _backend(settings, backend: str, **mpc):
    return replace_settings(settings, mpc={"backend": backend, **mpc})


def _ranges(model) -> np.ndarray:
    return np.array([a.high - a.low for a in model.actuators])


def _replay(ctrl, t, y) -> np.ndarray:
    return np.array([ctrl.step(tk, yk) for tk, yk in zip(t, y)])


def _assert_same(model, up, uc, lp, lc) -> float:
    diff = float(np.max(np.abs(up - uc) / _ranges(model)))
    assert diff <= COMMAND_TOL
    for key in ("phase", "status", "iterations", "fallback", "dropouts"):
        np.testing.assert_array_equal(lp[key], lc[key], err_msg=key)
    for key in lp:
        if key.endswith("_hat"):
            np.testing.assert_allclose(lc[key], lp[key], rtol=0, atol=1e-12 * (1.0 + np.max(np.abs(lp[key]))))
    return diff


def test_recorded_sawtooth_gives_the_same_commands(model, core_settings, core_sawtooth_record):
    """Dive, turn, climb, turn, with noise and dropouts: the same commands, phases, statuses and estimates."""
    t, y = core_sawtooth_record
    py = MpcController(model, _backend(core_settings, "python"))
    c = MpcController(model, _backend(core_settings, "c"))
    up, uc = _replay(py, t, y), _replay(c, t, y)
    lp, lc = py.log(), c.log()
    _assert_same(model, up, uc, lp, lc)
    assert set(lp["phase"]) == {Phase.DIVE, Phase.CLIMB}
    assert np.count_nonzero(np.diff(lp["phase"])) >= 2
    assert lp["dropouts"].sum() > 0
    assert c.failures == py.failures == 0
    # a reset keeps both solvers' warm start and step size, as the Python backend does
    py.reset()
    c.reset()
    _assert_same(model, _replay(py, t[:80], y[:80]), _replay(c, t[:80], y[:80]), py.log(), c.log())


def test_computational_delay_gives_the_same_commands(model, core_settings, core_sawtooth_record):
    """With ``computational_delay = "one_step"`` the core optimises from the same one-step prediction."""
    t, y = core_sawtooth_record
    s = replace_settings(core_settings, mpc={"computational_delay": "one_step"})
    py = MpcController(model, _backend(s, "python"))
    c = MpcController(model, _backend(s, "c"))
    up, uc = _replay(py, t, y), _replay(c, t, y)
    lp, lc = py.log(), c.log()
    _assert_same(model, up, uc, lp, lc)
    for key in (k for k in lp if k.endswith("_pred")):
        np.testing.assert_array_equal(lp[key], lc[key], err_msg=key)
    assert np.count_nonzero(np.diff(lp["phase"])) >= 2


def test_fallbacks_projection_and_dropouts_on_random_sequences(model, core_settings, core_sawtooth_record):
    """A solver starved of iterations (both fallbacks), measurements shaken far off (the elevator at its
    bounds and rate, the piston at its speed and travel) and dropped (one, and all at once)."""
    t, y = core_sawtooth_record
    rng = np.random.default_rng(11)
    y = y[:300] + rng.normal(0.0, 1.0, (300, y.shape[1])) * np.array([2.0, 0.3, 0.2, 0.02, 0.2])
    y[rng.random(y.shape) < 0.05] = math.nan
    y[40:43] = math.nan  # every measurement lost for three samples
    y[200:260:2, 3] = np.inf  # a non-finite value is a dropout too
    s = replace_settings(core_settings, mpc={"osqp": {"max_iter": 12}})
    py = MpcController(model, _backend(s, "python"))
    c = MpcController(model, _backend(s, "c"))
    up, uc = _replay(py, t[:300], y), _replay(c, t[:300], y)
    lp = py.log()
    _assert_same(model, up, uc, lp, c.log())
    fallbacks = set(lp["fallback"].astype(int))
    assert {FALLBACK_NONE, FALLBACK_PLAN, FALLBACK_LQR} <= fallbacks
    delta, piston = model.actuator("delta_cmd"), model.actuator("piston_speed_cmd")
    assert np.any(np.isclose(np.abs(up[:, 0]), delta.high, rtol=0, atol=1e-12))
    moves = np.abs(np.diff(up[:, 0]))
    assert np.any(np.isclose(moves, delta.rate_limit * s.mpc.sample_time, rtol=1e-9))
    assert np.any(np.isclose(np.abs(up[:, 1]), piston.high, rtol=0, atol=1e-15))
    assert lp["dropouts"].max() == len(py.measured)


@pytest.fixture(scope="module")
def short_plan(tmp_path_factory):
    path = tmp_path_factory.mktemp("plan") / "short.toml"
    path.write_text(LEGS_PLAN)
    return load_plan(path)


@pytest.fixture(scope="module")
def commanded_controllers(model, core_settings, short_plan):
    """A Python and a C controller over the short plan's phases, each on a commanded mission."""
    out = {}
    for backend in ("python", "c"):
        s = _backend(core_settings, backend)
        mission = CommandedMission(PlanMission(model, short_plan, s), s.mission.turn_lead_time)
        out[backend] = (MpcController(model, s, mission), mission)
    return out


def test_plan_replayed_through_the_cores_phase_rule(model, core_settings, short_plan, commanded_controllers):
    """Every leg of a plan as the core's mode and set points (glide, dive, level, hover, climb): the compiled
    phase rule (htauv_mpc_step) and its Python twin (CommandedMission) select the same phases and give the
    same commands; both fly the recorded plan's phases."""
    plan = short_plan
    base = MpcController(model, core_settings, PlanMission(model, plan, core_settings))
    res = run_mission(base, noise=True, dropout=0.02, seed=2, x0=base.mission.rest_state())
    assert res.completed
    log = res.log
    y = np.column_stack([log[f"{n}_meas"] for n in base.measured])
    commands = leg_commands(base.mission.phases, [leg.values for leg in plan.legs])
    assert [mode for mode, _ in commands] == [GLIDE_MODE, Phase.DIVE, Phase.LEVEL, Phase.HOVER, Phase.CLIMB]

    def replay(backend: str):
        ctrl, mission = commanded_controllers[backend]
        ctrl.reset()
        u = []
        for k, (tk, yk) in enumerate(zip(log["t"], y)):
            mission.command(*commands[int(log["leg"][k])])
            u.append(ctrl.step(tk, yk))
        return np.array(u), ctrl.log()

    (up, lp), (uc, lc) = replay("python"), replay("c")
    _assert_same(model, up, uc, lp, lc)
    np.testing.assert_array_equal(lp["phase"], log["phase"])
    assert set(lp["phase"].astype(int)) == set(map(int, Phase))


def test_instances_are_independent(model, core_settings, core_sawtooth_record):
    """Two C instances stepped in turn (their solver workspaces swapped) give what each gives alone."""
    t, y = core_sawtooth_record
    s = _backend(core_settings, "c")
    a, b = MpcController(model, s), MpcController(model, s)
    other = y[::-1].copy()
    ua, ub = [], []
    for k in range(150):
        ua.append(a.step(t[k], y[k]))
        ub.append(b.step(t[k], other[k]))
    np.testing.assert_array_equal(np.array(ua), _replay(MpcController(model, s), t[:150], y[:150]))
    np.testing.assert_array_equal(np.array(ub), _replay(MpcController(model, s), t[:150], other[:150]))


def test_modes_and_set_points_refused(commanded_controllers):
    """An unknown mode and set points no baked phase holds: refused by the Python rule and by the core."""
    for backend, (ctrl, mission) in commanded_controllers.items():
        sp = np.full(len(SETPOINT_NAMES), math.nan)
        with pytest.raises(ParameterError, match="unknown mode: expected one of 0 \\(dive\\)"):
            mission.command(7, sp)
        sp[SETPOINT_NAMES.index("depth")] = 25.0
        with pytest.raises(ParameterError, match="no phase of the mission holds mode 'hover'"):
            mission.command(Phase.HOVER, sp)
        with pytest.raises(ParameterError, match="must have 6 entries"):
            mission.command(Phase.HOVER, sp[:3])
        if backend == "c":
            assert ctrl._core is not None
            y = np.zeros(len(ctrl.measured))
            with pytest.raises(ParameterError, match="htauv_mpc_step refused the step \\(-3\\): set points"):
                ctrl._core.core.step(0.0, y, Phase.HOVER, sp)
            with pytest.raises(ParameterError, match="htauv_mpc_step refused the step \\(-2\\): unknown mode"):
                ctrl._core.core.step(0.0, y, 9, sp)


def test_the_core_comes_from_a_controller_that_never_solved(model, core_settings, core_sawtooth_record, tmp_path):
    t, y = core_sawtooth_record
    ctrl = MpcController(model, core_settings)
    ctrl.step(t[0], y[0])
    with pytest.raises(ParameterError, match="whose QPs never ran"):
        write_sources(ctrl, tmp_path)


@pytest.mark.parametrize(("changes", "key"), [
    ({"mpc": {"mode": "ltv"}}, "mpc.mode"),
    ({"mpc": {"solver": "daqp"}}, "mpc.solver"),
    ({"mpc": {"osqp": {"polishing": True}}}, "mpc.osqp.polishing"),
    ({"estimator": {"prediction": "nonlinear"}}, "estimator.prediction"),
])
def test_settings_the_core_cannot_bake_are_refused(model, core_settings, changes, key):
    s = replace_settings(core_settings, **changes)
    with pytest.raises(ParameterError, match=f"The '{key}' setting cannot be baked into the C core: expected"):
        check_bakeable(s)
    with pytest.raises(ParameterError, match=f"'{key}'"):
        MpcController(model, _backend(s, "c"))
