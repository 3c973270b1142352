"""The mode and leg-kind registries: every entry has every part, the controllers read their settings
through them, and a leg kind registered here alone flies through a plan, the MPC, the PID baseline and
the leg report."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.colors import is_color_like

from controller.kinds import plan_controllers
from controller.missions.plan import plan_from_dict
from controller.missions.plan_flight import PlanMission, fly_plan
from controller.modes.legs import LEG_KINDS, HoverLeg, leg_kind
from controller.modes.mode import (
    MODES,
    LegContext,
    LegKind,
    LegProgress,
    LegStep,
    LegValues,
    PidLaw,
    PlanKey,
    mode_of,
    tabled_modes,
)
from controller.modes.phases import Navigation, Phase
from controller.mpc.controller import phase_process_noise, phase_weights
from controller.reports.legs import leg_summaries, write_plan_outputs
from controller.settings import replace_settings
from plant.errors import ParameterError

SAMPLE_LEGS = {
    "glide": {"kind": "glide", "cycles": 2, "shallow_depth": 5.0, "deep_depth": 50.0},
    "descend": {"kind": "descend", "depth": 40.0},
    "inspect": {"kind": "inspect", "depth": 30.0, "speed": 1.0, "distance": 200.0},
    "hover": {"kind": "hover", "depth": 30.0, "duration": 120.0},
    "surface": {"kind": "surface"},
}
"""One leg of every registered kind (a new kind adds its own here)."""
START_DEPTH = 20.0
"""m: where the sample legs begin (above the descent's depth, below the surface)."""
DWELL = 40.0
"""s: how long the toy leg holds its depth."""


@pytest.fixture(scope="module")
def ctx(model, settings) -> LegContext:
    return LegContext(model, settings, (0.0, 60.0))


def _leg(kind: str) -> LegValues:
    plan = plan_from_dict({"start": {"depth": START_DEPTH}, "envelope": {"bottom": 60.0},
                           "legs": [SAMPLE_LEGS[kind]]}, "sample.toml")
    return plan.legs[0]


def test_every_leg_kind_has_a_sample_leg():
    assert set(SAMPLE_LEGS) == set(LEG_KINDS)


@pytest.mark.parametrize("name", list(SAMPLE_LEGS))
def test_every_leg_kind_has_every_part(name, ctx):
    kind = leg_kind(name)
    assert isinstance(kind, LegKind) and kind.name == name and kind.description
    assert kind.phases and all(isinstance(p, Phase) and p in MODES for p in kind.phases)
    assert all(isinstance(k, PlanKey) and k.unit is not None for k in kind.keys)
    names = {k.name for k in kind.keys}
    assert len(names) == len(kind.keys) and all({a, b} <= names for a, b in kind.ordered)
    assert is_color_like(kind.colour)
    leg = _leg(name)
    specs = kind.phase_specs(leg, ctx)
    assert tuple(specs) == kind.phases
    assert all(spec.phase is phase and spec.leg == leg.index for phase, spec in specs.items())
    assert kind.first_phase(leg, START_DEPTH) in kind.phases
    end = kind.end_depth(leg, START_DEPTH, ctx)
    assert ctx.envelope[0] <= end <= ctx.envelope[1]
    expected = kind.expected_duration(leg, specs, START_DEPTH, end)
    assert math.isfinite(expected) and expected > 0.0
    nav = Navigation(10.0, START_DEPTH, 0.0, 5.0)
    progress = LegProgress(kind.first_phase(leg, START_DEPTH), Navigation(0.0, START_DEPTH, 0.0))
    step = kind.advance(leg, progress, nav, ctx)
    assert isinstance(step, LegStep) and (step.phase is None or step.phase in kind.phases)
    assert isinstance(kind.waiting_for(leg, progress, nav, ctx), str)
    t = np.arange(0.0, 100.0, 0.5)
    held = kind.depth_hold(leg, t, np.full(t.shape, 30.0), np.zeros(t.shape))
    assert held.dtype == bool and held.shape == t.shape


def test_an_unknown_leg_kind_is_refused():
    with pytest.raises(ParameterError, match=r"leg kind must be one of glide, descend, inspect, hover, surface\. "
                                             r"Got 'loiter' instead"):
        leg_kind("loiter")


def test_every_phase_has_a_mode_and_the_modes_own_settings_go_over_the_shared_ones(settings):
    assert set(MODES) == set(Phase)
    assert [m.phase for m in tabled_modes()] == [Phase.LEVEL, Phase.HOVER]
    assert mode_of(Phase.HOVER).pid is PidLaw.DEPTH_BY_PISTON and mode_of(Phase.LEVEL).pid is PidLaw.DEPTH_BY_PITCH
    for phase in (Phase.DIVE, Phase.CLIMB):
        m = mode_of(phase)
        assert m.pid is PidLaw.PITCH and m.overrides(settings) is None
        assert m.weights(settings) == settings.mpc.weights
        assert m.process_noise(settings) == settings.estimator.process_noise
        assert (m.weights_key, m.noise_key) == ("mpc.weights", "estimator.process_noise")
    level = mode_of(Phase.LEVEL)
    assert (level.weights_key, level.noise_key) == ("mpc.level.weights", "mpc.level.process_noise")
    assert level.weights(settings) == {**settings.mpc.weights, **settings.mpc.level.weights}
    assert mode_of(Phase.HOVER).process_noise(settings) == {**settings.estimator.process_noise,
                                                           **settings.mpc.hover.process_noise}


def test_the_mpc_takes_each_phases_weights_and_noise_from_its_mode(model, settings):
    changed = replace_settings(settings, mpc={"hover": {"weights": {"z": 7.0}, "process_noise": {"z": 0.003}}})
    plan = plan_from_dict({"start": {"depth": 30.0}, "legs": [SAMPLE_LEGS["hover"], SAMPLE_LEGS["inspect"]]})
    mission = PlanMission(model, plan, changed)
    hover, level = mission.phases[(0, Phase.HOVER)], mission.phases[(1, Phase.LEVEL)]
    assert phase_weights(changed, hover)["z"] == 7.0 and phase_process_noise(changed, hover)["z"] == 0.003
    assert phase_weights(changed, level) == mode_of(Phase.LEVEL).weights(changed)
    assert phase_process_noise(changed, level) == mode_of(Phase.LEVEL).process_noise(changed)


class DwellLeg(HoverLeg):
    """A toy leg kind: the hover's trim and depth hold, complete a fixed time after the leg began."""

    name = "dwell"
    description = "a depth hold for a fixed time, settled or not"
    keys = (PlanKey("depth", float, 0.0, 100.0, True, "m", True, None),
            PlanKey("hold", float, 0.0, 1e4, True, "s", True, None))
    colour = "tab:olive"

    def expected_duration(self, leg, specs, start, end):
        return float(leg["hold"])

    def advance(self, leg, progress, nav, ctx):
        return LegStep(complete=nav.t - progress.start.t >= leg["hold"])

    def waiting_for(self, leg, progress, nav, ctx):
        return f"{nav.t - progress.start.t:.4g} s of {leg['hold']:g} s"


@pytest.fixture()
def dwell(monkeypatch):
    monkeypatch.setitem(LEG_KINDS, DwellLeg.name, DwellLeg())


def _dwell_plan(**leg):
    return plan_from_dict({"name": "dwell", "start": {"depth": 30.0}, "legs": [
        {"kind": "dwell", "depth": 30.0, "hold": DWELL, **leg}, {"kind": "surface"}]}, "dwell.toml")


def test_a_registered_leg_kind_is_read_checked_and_timed_from_its_entry_alone(dwell, model, settings):
    with pytest.raises(ParameterError, match=r"legs\[0\] \(dwell\): unknown key 'duration'; a dwell leg takes: "
                                             r"depth, hold, timeout"):
        _dwell_plan(duration=3.0)
    with pytest.raises(ParameterError, match=r"dwell\.toml: legs\[0\] \(dwell\): 'timeout' 30 s is shorter than "
                                             r"the 40 s the leg takes"):
        PlanMission(model, _dwell_plan(timeout=30.0), settings)
    mission = PlanMission(model, _dwell_plan(timeout=DWELL + 1.0), settings)
    assert list(mission.phases) == [(0, Phase.HOVER), (1, Phase.CLIMB)] and mission.timeouts[0] == DWELL + 1.0
    assert not mission.update(Navigation(DWELL - 1.0, 30.0, 0.0)) and not mission.done
    mission.update(Navigation(DWELL + 2.0, 30.0, 0.0))  # past the timeout: the toy's own status
    assert mission.done and mission.status == (f"legs[0] (dwell) did not complete within its timeout of "
                                               f"{DWELL + 1.0:g} s: {DWELL + 2.0:.4g} s of {DWELL:g} s")


def test_a_registered_leg_kind_flies_under_the_mpc_and_the_pid_and_is_reported(dwell, model, settings, tmp_path):
    plan = plan_from_dict({"name": "dwell", "start": {"depth": 30.0}, "legs": [
        {"kind": "dwell", "depth": 30.0, "hold": DWELL}, {"kind": "hover", "depth": 30.0, "duration": 20.0}]})
    controllers = plan_controllers(model, plan, settings)
    results = fly_plan(controllers, seed=0)
    for ctrl, r in zip(controllers, results):
        assert r.completed and r.status == "completed", (r.name, r.status)
        starts = {leg: t for t, leg, e in ctrl.mission.events if e == "start"}
        ends = {leg: t for t, leg, e in ctrl.mission.events if e == "end"}
        assert ends[0] - starts[0] == pytest.approx(DWELL, abs=ctrl.sample_time), ctrl.mission.events
        assert set(np.unique(r.log["leg"]).astype(int)) == {0, 1}
    rows = write_plan_outputs(results, plan, tmp_path, "dwell")
    assert [row["kind"] for row in rows] == ["dwell", "hover"] * len(results)
    assert all(math.isfinite(row["depth_error_max"]) for row in rows if row["kind"] == "dwell")
    assert (tmp_path / "mission.png").stat().st_size > 0
    assert leg_summaries(results[0], plan)[0]["leg"] == 0


def test_a_leg_refusal_names_the_plan_leg_and_key(model, settings):
    plan = plan_from_dict({"start": {"depth": 30.0}, "legs": [{"kind": "descend", "depth": 20.0}]}, "up.toml")
    with pytest.raises(ParameterError, match=r"^up\.toml: legs\[0\] \(descend\): 'depth' 20 m is not below 30 m"):
        PlanMission(model, plan, settings)
