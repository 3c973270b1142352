"""plant.units: parsing, formatting, derivative and inverse-square units."""

from __future__ import annotations

import pytest

from plant.errors import ParameterError
from plant.units import derivative_unit, format_unit, inverse_square_unit, parse_unit


def test_units_parse_to_base_units():
    assert parse_unit("kg/m/rad^2") == {"kg": 1, "m": -1, "rad": -2}
    assert parse_unit("kg m^2") == {"kg": 1, "m": 2}
    assert parse_unit("1/rad^2") == {"rad": -2}
    assert parse_unit("m/m") == {}
    assert parse_unit("") == parse_unit("1") == {}


def test_named_units_are_their_base_units():
    assert parse_unit("N") == parse_unit("kg m/s^2")
    assert parse_unit("J") == parse_unit("N m") == {"kg": 1, "m": 2, "s": -2}
    assert parse_unit("W") == parse_unit("J/s") and parse_unit("Pa") == parse_unit("N/m^2")
    assert parse_unit("N/s") == {"kg": 1, "m": 1, "s": -3}
    assert inverse_square_unit("N") == "s^4/kg^2/m^2"


@pytest.mark.parametrize("unit,match", [
    ("furlong", "unit 'furlong': expected products of kg, m, s, A, K, mol, cd, rad, N, J, W, Pa, got 'furlong'"),
    ("m^two", "unit 'm\\^two': expected an integer exponent, got 'two'"),
])
def test_malformed_units_are_refused_by_name(unit, match):
    with pytest.raises(ParameterError, match=match):
        parse_unit(unit)
    with pytest.raises(ParameterError, match=match):
        inverse_square_unit(unit)


@pytest.mark.parametrize("unit", ["kg/m/rad^2", "kg m^2", "kg s/rad", "s^2/m^2", "1/rad^2", "m/s^2", "rad"])
def test_format_is_the_inverse_of_parse(unit):
    assert format_unit(parse_unit(unit)) == unit


def test_dimensionless_formats_as_empty():
    assert format_unit({}) == format_unit({"m": 0}) == ""


def test_derivative_units():
    assert derivative_unit("m") == "m/s"
    assert derivative_unit("m/s") == "m/s^2"
    assert derivative_unit("kg") == "kg/s"
    assert derivative_unit("") == "1/s"


@pytest.mark.parametrize("unit,expected", [
    ("rad", "1/rad^2"),
    ("m/s", "s^2/m^2"),
    ("rad/s", "s^2/rad^2"),
    ("m", "1/m^2"),
    ("kg/s", "s^2/kg^2"),
    ("kg m^2", "1/kg^2/m^4"),
    ("", ""),
])
def test_inverse_square_units(unit, expected):
    assert inverse_square_unit(unit) == expected
