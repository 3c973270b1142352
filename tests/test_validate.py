"""The one validator of the TOML files (plant.validate): types, ranges, choices, unknown and missing keys,
the hint that angles are in rad, and each kind of file's words."""

from __future__ import annotations

import math

import pytest

from plant.errors import ParameterError
from plant.validate import KEYS, Field, Wording, check_keys, check_mapping, check_table, check_value

ANGLE = Field("glide_angle", float, 0.0, math.pi / 2, True, "rad", doc="glide angle")
CYCLES = Field("cycles", int, 1, 1000)
SETTING = Wording(noun="setting", missing="setting")
PARAMETER = Wording(noun="parameter", option="option", describe=True, choices="quoted")
CAMPAIGN = Wording(whole=True)
PLAN = Wording(bare=True, choices="plain")


def test_numbers_are_floats_and_integers_stay_integers():
    assert check_value(ANGLE, 1, "glide_angle") == 1.0 and isinstance(check_value(ANGLE, 1, "glide_angle"), float)
    assert check_value(CYCLES, 3, "cycles") == 3 and isinstance(check_value(CYCLES, 3, "cycles"), int)
    assert check_value(Field("rest", bool), False, "rest") is False
    assert check_value(Field("mode", str, choices=("lti", "ltv")), "ltv", "mode") == "ltv"


@pytest.mark.parametrize("field, value, words, match", [
    (ANGLE, "0.4", KEYS, r"^The 'k' key must be a number in \(0\.0, 1\.57\d+\] rad\. Got '0\.4' \(str\) instead\.$"),
    (ANGLE, True, KEYS, r"must be a number .* Got True \(bool\)"),
    (ANGLE, 10 ** 400, KEYS, r"Got an integer too large for a float \(401 digits\) instead"),
    (ANGLE, 25.0, KEYS, (r"^The 'k' key must be in \(0\.0, 1\.57\d+\] rad \(angles are in rad, not degrees\)\. "
                         r"Got 25\.0 instead\.$")),
    (ANGLE, math.nan, PARAMETER, r"^The 'k' parameter \(glide angle\) must be in .* Got nan instead\.$"),
    (ANGLE, math.inf, SETTING, r"^The 'k' setting must be in .*not degrees\)\. Got inf instead\.$"),
    (CYCLES, 2.5, SETTING, r"^The 'k' setting must be an integer in \[1, 1000\]\. Got 2\.5 \(float\) instead\.$"),
    (CYCLES, 0, SETTING, r"^The 'k' setting must be in \[1, 1000\]\. Got 0 instead\.$"),
    (CYCLES, 0, CAMPAIGN, r"^The 'k' key must be a whole number in \[1, 1000\]\. Got 0 instead\.$"),
    (CYCLES, 10 ** 40, SETTING, r"Got an integer of 41 digits instead\.$"),
    (Field("x", float, 0.0, low_open=True, unit="m"), 0.0, KEYS, r"must be in \(0\.0, inf\] m\. Got 0\.0"),
    (Field("rest", bool), 1, SETTING, r"^The 'k' setting must be true or false\. Got 1 instead\.$"),
    (Field("form", str, choices=("abs", "square")), "cubic", PARAMETER,
     r"^The 'k' option must be one of 'abs', 'square'\. Got 'cubic' instead\.$"),
    (Field("mode", str, choices=("lti", "ltv")), "nmpc", SETTING,
     r"^The 'k' setting must be one of \['lti', 'ltv'\]\. Got 'nmpc' instead\.$"),
    (Field("mode", str, choices=("lti", "ltv")), 3, KEYS, r"must be one of \['lti', 'ltv'\]\. Got 3 instead"),
    (Field("name", str), "", KEYS, r"^The 'k' key must be a non-empty string\. Got '' instead\.$"),
])
def test_bad_values_name_the_key_what_was_expected_and_what_was_found(field, value, words, match):
    with pytest.raises(ParameterError, match=match):
        check_value(field, value, "k", words)


def test_a_bare_wording_names_the_key_after_its_place_and_keeps_the_full_key_for_types():
    with pytest.raises(ParameterError, match=r"^legs\[0\] \(glide\): 'glide_angle' must be in .*not degrees"):
        check_value(ANGLE, 25.0, "legs[0].glide_angle", PLAN, place="legs[0] (glide)")
    with pytest.raises(ParameterError, match=r"^The 'legs\[0\]\.glide_angle' key must be a number"):
        check_value(ANGLE, "steep", "legs[0].glide_angle", PLAN, place="legs[0] (glide)")
    with pytest.raises(ParameterError, match=r"^'start\.rest' must be true or false\. Got 'yes' instead\.$"):
        check_value(Field("rest", bool), "yes", "start.rest", PLAN)
    with pytest.raises(ParameterError, match=r"^legs\[1\]: 'kind' must be one of glide, hover\. Got 'loiter'"):
        check_value(Field("kind", str, choices=("glide", "hover")), "loiter", "legs[1].kind", PLAN, place="legs[1]")


def test_unknown_keys_come_before_missing_ones():
    names = ["horizon", "blocks", "osqp"]
    with pytest.raises(ParameterError, match=r"^unknown key 'mpc\.a'; expected one of: horizon, blocks, osqp$"):
        check_keys({"z": 1, "a": 2}, names, "mpc", required=names)
    with pytest.raises(ParameterError, match=r"^missing setting 'mpc\.blocks'$"):
        check_keys({"horizon": 1}, names, "mpc", SETTING, required=names)
    with pytest.raises(ParameterError, match=r"^unknown key 'kinds'; expected one of: kind$"):
        check_keys({"kinds": 1}, ["kind"])
    check_keys({"horizon": 1}, names, "mpc", required=["horizon"])


def test_unknown_keys_name_their_new_place_or_what_was_expected():
    with pytest.raises(ParameterError, match=(r"^unknown setting 'estimator\.std_z' "
                                              r"\(now 'estimator\.measurements\.z'\); expected one of: prediction$")):
        check_keys({"std_z": 0.1}, ["prediction"], "estimator", SETTING,
                   renamed={"estimator.std_z": "estimator.measurements.z"})
    with pytest.raises(ParameterError, match=r"^unknown setting 'mpc\.weights\.x': expected a state$"):
        check_keys({"x": 1.0}, [], "mpc.weights", SETTING, expected=": expected a state")
    with pytest.raises(ParameterError, match=r"^legs\[2\] \(inspect\): unknown key 'speeed'; an inspect leg takes: "
                                             r"speed$"):
        check_keys({"speeed": 1.0}, ["speed"], "legs[2]", place="legs[2] (inspect)",
                   expected="; an inspect leg takes: speed")
    with pytest.raises(ParameterError, match=r"^legs\[2\] \(inspect\): missing key 'speed'$"):
        check_keys({}, ["speed"], "legs[2]", required=["speed"], place="legs[2] (inspect)")


def test_a_table_of_plain_keys_gets_its_defaults():
    fields = (CYCLES, Field("glide_angle", float, 0.0, math.pi / 2, True, "rad", False, 0.4),
              Field("timeout", float, 0.0, 1e6, True, "s", False))
    assert check_table({"cycles": 2}, fields, "legs[0]") == {"cycles": 2, "glide_angle": 0.4, "timeout": None}
    values = check_table({"cycles": 2, "glide_angle": 1}, fields)
    assert values["glide_angle"] == 1.0 and isinstance(values["glide_angle"], float)
    with pytest.raises(ParameterError, match=r"^missing key 'legs\[0\]\.cycles'$"):
        check_table({}, fields, "legs[0]")
    with pytest.raises(ParameterError, match=r"^The 'legs\[0\]\.cycles' key must be an integer"):
        check_table({"cycles": "2"}, fields, "legs[0]")


def test_a_table_must_be_a_table():
    assert check_mapping({"a": 1}, "mpc") == {"a": 1}
    with pytest.raises(ParameterError, match=r"^'elevator' must be a table, got int$"):
        check_mapping(3, "elevator")
