"""Parameter sets: presets load, and every kind of bad file is refused with a message naming the key."""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import pytest

from plant.errors import ParameterError
from plant.params import HtauvParams, SlocumParams, load_params, params_from_dict, params_to_dict, replace_params


def preset_text(name: str) -> str:
    return resources.files("plant").joinpath("presets", f"{name}.toml").read_text()


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "params.toml"
    path.write_text(text)
    return path


def test_presets_load_with_documented_values():
    h = load_params("htauv")
    s = load_params("slocum")
    assert isinstance(h, HtauvParams) and isinstance(s, SlocumParams)
    assert h.piston.radius == 0.05  # seed: piston radius 0.05 m
    # seed eqs 3-4: m_0 = 2 rho pi r^2 d_p
    assert h.piston_buoyancy_gain == pytest.approx(2 * 1025.0 * math.pi * 0.05 ** 2)
    assert s.body.moving_mass == 9.0 and s.hydrodynamics.KL == 132.5 and s.environment.g == 9.816


def test_preset_file_round_trips_through_dict():
    h = load_params("htauv")
    assert params_from_dict(params_to_dict(h)) == h


def test_file_path_loads(tmp_path):
    path = write(tmp_path, preset_text("htauv").replace('name = "htauv"', 'name = "mine"'))
    assert load_params(path).name == "mine"


@pytest.mark.parametrize("old, new, match", [
    ("KL = 282.2", "KL = 282.2\nKL2 = 1.0", r"unknown key 'hydrodynamics\.KL2'"),
    ("KD0 = 6.056", "", r"missing key 'hydrodynamics\.KD0'"),
    ("KL = 282.2", 'KL = "big"', r"'hydrodynamics\.KL' parameter must be a number .* Got 'big' \(str\)"),
    ("KL = 282.2", "KL = nan", r"'hydrodynamics\.KL' parameter .* must be in \(0\.0, inf\] kg/m/rad\. Got nan"),
    ("KD0 = 6.056", "KD0 = inf", r"'hydrodynamics\.KD0' .* Got inf instead"),
    ("moving_mass = 3.0", "moving_mass = -1.0", r"'body\.moving_mass' .* must be in \(0\.0, inf\] kg\. Got -1\.0"),
    ("max_angle = 0.4363", "max_angle = 25.0", r"'elevator\.max_angle' .*rad.*not degrees.*Got 25\.0"),
    ("stroke_min = -0.06 ", "stroke_min = 0.07 ",
     r"'piston\.stroke_min' parameter must be below 'piston\.stroke_max'.*limits reversed"),
    ("Kq = -82.84", "Kq = 80.0", r"'hydrodynamics\.Kq' .* Got 80\.0"),
    ("max_speed = 0.002", "max_speed = true", r"'piston\.max_speed' parameter must be a number.*bool"),
    ('kind = "htauv"', 'kind = "submarine"', r"'kind' key must be one of \['htauv', 'slocum'\]\. Got 'submarine'"),
])
def test_bad_values_name_the_key(tmp_path, old, new, match):
    text = preset_text("htauv")
    assert old in text
    with pytest.raises(ParameterError, match=match):
        load_params(write(tmp_path, text.replace(old, new)))


def test_invalid_toml_and_missing_file(tmp_path):
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_params(write(tmp_path, "kind = \n"))
    with pytest.raises(ParameterError, match="unknown parameter set 'nosuch'.*htauv, slocum"):
        load_params("nosuch")


def test_section_must_be_a_table():
    data = params_to_dict(load_params("htauv"))
    data["elevator"] = 3
    with pytest.raises(ParameterError, match="'elevator' must be a table, got int"):
        params_from_dict(data)


def test_slocum_limits_reversed():
    data = params_to_dict(load_params("slocum"))
    data["ballast"]["mass_min"], data["ballast"]["mass_max"] = 1.5, 0.5
    with pytest.raises(ParameterError, match=r"'ballast\.mass_min' parameter must be below 'ballast\.mass_max'"):
        params_from_dict(data)


def test_replace_params_validates():
    h = load_params("htauv")
    assert replace_params(h, body={"cg_z": 0.03}).body.cg_z == 0.03
    with pytest.raises(ParameterError, match=r"'body\.cg_z'"):
        replace_params(h, body={"cg_z": math.nan})
    with pytest.raises(ParameterError, match="unknown section 'bodyy'"):
        replace_params(h, bodyy={"cg_z": 0.0})
