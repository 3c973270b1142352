"""Trim as users log it, parameters as users keep them (issue check 6), and the optional keys.

Check 6: ``steady_glide(pitch=...)`` reproduces a trim found by the other quantities to 1e-9 for both
presets, dive and climb; ``save_params``/``load_params`` round-trip exactly (property-based over random
valid sets).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from htauv_cli.main import main
from plant import GliderModel, load_params
from plant.errors import ParameterError
from plant.params import (
    PRESETS,
    params_from_dict,
    params_to_dict,
    params_to_toml,
    replace_params,
    save_params,
    section_classes,
)
from plant.params.fields import NUMBER, OPTION, TABLE, kind_of
from plant.trim import steady_glide

PITCH_TOL = 1e-9
"""Check 6: agreement of a trim by pitch with the trim it reproduces (SI units)."""

TRIMS = {
    "htauv": [{"glide_angle": math.radians(25), "piston": 0.05}, {"piston": 0.04, "elevator": math.radians(8)},
              {"speed": 0.6, "elevator": 0.1}],
    "slocum": [{"glide_angle": math.radians(25), "speed": 0.3}, {"net_buoyancy": 0.08, "slider": 0.015}],
}


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("climb", [False, True], ids=["dive", "climb"])
def test_trim_by_pitch_reproduces_the_other_trims(name, climb, htauv_model, slocum_model):
    model = htauv_model if name == "htauv" else slocum_model
    for given_ in TRIMS[name]:
        kw = dict(given_)
        if climb:
            for key in ("piston", "net_buoyancy", "slider", "elevator"):
                if key in kw:
                    kw[key] = -kw[key]
        ref = steady_glide(model, climb=climb, **kw)
        # the pitch with each other quantity of the reference in turn
        others = {"glide_angle": abs(ref["zeta"]), "speed": ref["V"]}
        others.update({"piston": ref["d_p"], "elevator": ref["delta"]} if name == "htauv"
                      else {"slider": ref["r_p1"], "net_buoyancy": ref["m_0"]})
        if name == "slocum":  # pitch and glide angle fix alpha, which tan|zeta| = D/L(alpha) fixes already
            del others["glide_angle"]
        for key, value in others.items():
            trim = steady_glide(model, climb=climb, pitch=ref["theta"], **{key: value})
            np.testing.assert_allclose(trim.x, ref.x, rtol=0, atol=PITCH_TOL, err_msg=f"pitch + {key}")


def test_trim_by_pitch_from_the_command_line(capsys):
    ref = steady_glide(GliderModel(load_params("htauv")), glide_angle=math.radians(25), piston=0.05)
    assert main(["trim", "--pitch", repr(math.degrees(ref["theta"])), "--piston", "0.05", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["zeta"] == pytest.approx(ref["zeta"], abs=1e-9) and data["V"] == pytest.approx(ref["V"], abs=1e-9)


# --- save_params / load_params --------------------------------------------------------------------------------

def _finite_in(meta) -> st.SearchStrategy[float]:
    low = max(meta["low"], -1e6)
    high = min(meta["high"], 1e6)
    return st.floats(low, high, allow_nan=False, allow_infinity=False, exclude_min=meta["low_open"])


@st.composite
def valid_sets(draw):
    """A random parameter set: every numeric field in its range, every option, maybe a density table."""
    kind = draw(st.sampled_from(PRESETS))
    data = params_to_dict(load_params(kind))
    data["name"] = draw(st.text(min_size=1, max_size=20))
    for section, cls in section_classes(kind).items():
        for f in dataclasses.fields(cls):
            k = kind_of(f)
            if k == NUMBER and draw(st.booleans()):
                data[section][f.name] = draw(_finite_in(f.metadata))
            elif k == OPTION:
                data[section][f.name] = draw(st.sampled_from(f.metadata["choices"]))
            elif k == TABLE and draw(st.booleans()):
                depths = sorted(draw(st.sets(st.floats(0.5, 10000.0, allow_nan=False), min_size=1, max_size=4)))
                data[section][f.name] = [[d, draw(st.floats(900.0, 1100.0))] for d in depths]
                data[section]["density_gradient"] = 0.0
    _repair(data)
    try:
        return params_from_dict(data)
    except ParameterError:  # a cross-field rule the repair did not meet (equal limits, say): rare
        return load_params(kind)


def _repair(data: dict) -> None:
    """Meet the cross-field rules of :mod:`plant.params.load` with the values drawn."""
    h = data["hydrodynamics"]
    h["stall_angle"] = min(h["stall_angle"], 1.4)
    h["stall_width"] = min(h["stall_width"], math.pi / 2 - h["stall_angle"])
    h["fit_alpha_max"] = min(h["fit_alpha_max"], h["stall_angle"])
    h["fit_speed_min"], h["fit_speed_max"] = sorted((h["fit_speed_min"], h["fit_speed_max"]))
    for section, low, high in (("piston", "stroke_min", "stroke_max"), ("sliding_mass", "position_min",
                                                                         "position_max"),
                               ("ballast", "mass_min", "mass_max")):
        if section in data:
            values = data[section]
            values[low], values[high] = sorted((values[low], values[high]))
    if "piston" in data:
        data["piston"]["stroke_min"] = -abs(data["piston"]["stroke_min"])
        data["piston"]["stroke_max"] = abs(data["piston"]["stroke_max"])


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(params=valid_sets())
def test_save_and_load_round_trip_exactly(tmp_path_factory, params):
    path = save_params(params, tmp_path_factory.mktemp("saved") / "p.toml")
    assert load_params(path) == params


@pytest.mark.parametrize("name", PRESETS)
def test_saved_file_has_the_presets_layout(name, tmp_path):
    params = load_params(name)
    text = params_to_toml(params, header="a header line")
    assert text.startswith("# a header line\n")
    doc = tomllib.loads(text)
    assert list(doc) == ["kind", "name", *section_classes(name)]
    # every value with its unit and meaning beside it
    assert "KL = 282.2  # kg/m/rad: lift slope" in text if name == "htauv" else "KL = 132.5  # kg/m/rad" in text
    assert load_params(save_params(params, tmp_path / "p.toml")) == params


def test_files_without_the_new_keys_load_with_their_defaults():
    """A parameter file written before the water column and the large-angle model: every new key is
    optional, and the defaults reproduce that model (a uniform still column, ballast at the CB)."""
    data = params_to_dict(load_params("htauv"))
    for key in ("density_gradient", "density_table", "temperature_gradient", "current_x", "current_x_gradient",
                "current_z"):
        del data["environment"][key]
    for key in ("compressibility", "thermal_expansion"):
        del data["body"][key]
    for key in ("form", "damping_form", "damping_speed", "Kqq", "KD90", "KM90", "KMsep", "stall_angle", "stall_width",
                "fit_alpha_max", "fit_speed_min", "fit_speed_max", "reference_area", "reference_length"):
        del data["hydrodynamics"][key]
    del data["elevator"]["drag_form"]
    for key in ("water_x", "water_z"):
        del data["piston"][key]
    old = params_from_dict(data)
    h = old.hydrodynamics
    assert h.KD90 == pytest.approx(h.KD0 + h.KD * (math.pi / 2) ** 2) and h.KM90 == pytest.approx(h.KD90 * h.KM / h.KL)
    assert (old.environment.current_x, old.body.compressibility, old.piston.water_x) == (0.0, 0.0, 0.0)
    assert (h.form, h.damping_form, old.elevator.drag_form, h.Kqq, h.KMsep) == ("dimensional", "qV2", "abs", 0.0, 0.0)
    # the glides (all inside the stall angle) are the preset's with the seed's elevator drag |delta|, the
    # earlier default (the preset's own is the geometry's induced drag, delta^2)
    a = steady_glide(GliderModel(old), glide_angle=math.radians(25), piston=0.05)
    seed_drag = replace_params(load_params("htauv"), elevator={"drag_form": "abs"})
    b = steady_glide(GliderModel(seed_drag), glide_angle=math.radians(25), piston=0.05)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)


def test_coefficient_form_scales_with_the_density_at_depth():
    """``form = "coefficients"``: C = K / (rho/2 S) (moments also / l) gives the dimensional model at the
    surface; in denser water the forces grow with the density (they are fixed by K otherwise)."""
    base = replace_params(load_params("slocum"), environment={"density_gradient": 0.2})
    h, e = base.hydrodynamics, base.environment
    S, ell = 0.12, 1.5
    q = 0.5 * e.rho * S
    coefficients = {f.name: getattr(h, f.name) / (q * ell if f.metadata["force"] == "M" else q)
                    for f in dataclasses.fields(h) if f.metadata.get("role")}
    nondim = replace_params(base, hydrodynamics={"form": "coefficients", "reference_area": S,
                                                 "reference_length": ell, **coefficients})
    model_k, model_c = GliderModel(base), GliderModel(nondim)
    assert model_c.parameter_specs[model_c.parameter_index("hydrodynamics.KL")].unit == "1/rad"
    for depth, ratio in ((0.0, 1.0), (100.0, (e.rho + 0.2 * 100.0) / e.rho)):
        x = model_k.rest_state(depth)
        x[model_k.state_index("v1")], x[model_k.state_index("v3")] = 0.4, 0.03
        u = np.zeros(model_k.nu)
        F_k = np.array([float(v) for v in model_k.hydro_loads(x, u, model_k.p0)[:3]])
        F_c = np.array([float(v) for v in model_c.hydro_loads(x, u, model_c.p0)[:3]])
        np.testing.assert_allclose(F_c, ratio * F_k, rtol=1e-12)


def test_a_fit_applied_to_a_coefficient_form_set_keeps_the_forces():
    from plant.hydro.fit import fit_hydro
    from plant.hydro.synth import steady_loads, table_from_model

    params = load_params("htauv")
    model = GliderModel(params)
    V, alpha, delta = (a.ravel() for a in np.meshgrid([0.5, 1.0], np.radians([-10, 0, 10]), np.radians([-10, 0, 10]),
                                                      indexing="ij"))
    nondim = replace_params(params, hydrodynamics={"form": "coefficients", "reference_area": 0.2,
                                                   "reference_length": 1.6})
    fit = fit_hydro(table_from_model(model, V, alpha, delta), params=nondim)
    applied = fit.apply_to(nondim)
    assert applied.hydrodynamics.KL == pytest.approx(params.hydrodynamics.KL / (0.5 * params.environment.rho * 0.2))
    assert fit.coefficient_units(applied)["KL"] == "1/rad"
    a, b = steady_loads(model, 0.7, 0.1, 0.05), steady_loads(GliderModel(applied), 0.7, 0.1, 0.05)
    for name in ("L", "D", "M"):
        assert float(b[name]) == pytest.approx(float(a[name]), rel=1e-12)
