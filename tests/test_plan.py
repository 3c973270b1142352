"""Mission plans load from TOML, and bad plans are refused naming the leg and key."""

from __future__ import annotations

import math

import pytest

from controller.missions.plan import LEG_KINDS, load_plan, plan_from_dict
from controller.modes.legs import DEFAULT_GLIDE_ANGLE
from plant.errors import ParameterError

SURVEY = {
    "name": "survey",
    "start": {"depth": 0.0, "rest": True},
    "legs": [
        {"kind": "glide", "cycles": 2, "shallow_depth": 5.0, "deep_depth": 50.0, "glide_angle": 0.4363},
        {"kind": "descend", "depth": 30.0},
        {"kind": "inspect", "depth": 30.0, "speed": 1.0, "distance": 200.0},
        {"kind": "hover", "depth": 30.0, "duration": 120.0},
        {"kind": "surface"},
    ],
}


def test_a_plan_loads_with_its_defaults():
    plan = plan_from_dict(SURVEY, "survey.toml")
    assert [leg.kind for leg in plan.legs] == ["glide", "descend", "inspect", "hover", "surface"]
    assert plan.start_at_rest and plan.start_depth == 0.0
    assert plan.envelope == (0.0, 60.0)  # the deepest leg depth plus 10 m
    assert plan.legs[1]["glide_angle"] == DEFAULT_GLIDE_ANGLE and plan.legs[2]["pitch"] is None
    assert plan.legs[4].label == "legs[4] (surface)" and set(LEG_KINDS) == {leg.kind for leg in plan.legs}


def _with(leg: int, **changes) -> dict:
    data = {**SURVEY, "legs": [dict(leg_) for leg_ in SURVEY["legs"]]}
    for key, value in changes.items():
        if value is None:
            data["legs"][leg].pop(key)
        else:
            data["legs"][leg][key] = value
    return data


@pytest.mark.parametrize("data, match", [
    (_with(0, kind="loiter"), r"legs\[0\]: 'kind' must be one of glide, descend, inspect, hover, surface"),
    (_with(2, speeed=1.0), r"legs\[2\] \(inspect\): unknown key 'speeed'"),
    (_with(2, speed=None), r"legs\[2\] \(inspect\): missing key 'speed'"),
    (_with(2, speed=-1.0), r"legs\[2\] \(inspect\): 'speed' must be in \(0\.0, 10\.0\] m/s"),
    (_with(2, speed="fast"), r"'legs\[2\]\.speed' key must be a number"),
    (_with(0, glide_angle=25.0), r"legs\[0\] \(glide\): 'glide_angle' .*not degrees"),
    (_with(0, cycles=1.5), r"'legs\[0\]\.cycles' key must be an integer"),
    (_with(0, shallow_depth=60.0, deep_depth=50.0), r"'shallow_depth' must be below 'deep_depth'"),
    (_with(3, duration=0.0), r"legs\[3\] \(hover\): 'duration' must be in \(0\.0"),
    (_with(1, depth=float("nan")), r"legs\[1\] \(descend\): 'depth'"),
    (_with(3, timeout=-5.0), r"legs\[3\] \(hover\): 'timeout'"),
    ({**SURVEY, "envelope": {"bottom": 40.0}}, (r"legs\[0\] \(glide\): 'deep_depth' 50 m lies outside the depth "
                                                r"envelope \[0, 40\] m")),
    ({**SURVEY, "envelope": {"top": 20.0, "bottom": 10.0}}, r"'envelope\.top' < 'envelope\.bottom'"),
    ({**SURVEY, "legs": []}, r"'legs' must be a non-empty array"),
    ({**SURVEY, "start": {"rest": "yes"}}, r"'start\.rest' must be true or false"),
    ({**SURVEY, "start": {"speed": 1.0}}, r"unknown key 'start\.speed'"),
    ({**SURVEY, "mission": 3}, r"unknown key 'mission'"),
    ([1, 2], r"a mission plan must be a table"),
])
def test_bad_plans_name_the_leg_and_key(data, match):
    with pytest.raises(ParameterError, match=match):
        plan_from_dict(data, "plan.toml")


def test_plan_files(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        load_plan(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[legs]\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_plan(bad)
    good = tmp_path / "good.toml"
    good.write_text('[[legs]]\nkind = "descend"\ndepth = 20.0\n[[legs]]\nkind = "surface"\n')
    plan = load_plan(good)
    assert plan.name == "good" and plan.legs[0]["glide_angle"] == pytest.approx(math.radians(25))
