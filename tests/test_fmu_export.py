"""FMU export: validation of every variant (check 1), generated model description, packaging, errors."""

from __future__ import annotations

import copy
import dataclasses
import re
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmu.errors import FMUError
from fmu.export import (
    DEFAULT_STEP_SIZE,
    build_fmu,
    casadi_functions,
    default_start,
    derivative_unit,
    find_compiler,
    is_tunable,
    layout,
    model_config,
    parse_unit,
)
from plant.errors import ParameterError

VARIANTS = [(v, i) for v in (2, 3) for i in ("cs", "me", "both")]


@pytest.mark.parametrize("fmi_version,interface", VARIANTS)
def test_every_variant_validates_without_problems(built_fmu, htauv_model, fmi_version, interface):
    path = built_fmu(htauv_model, fmi_version, interface)
    assert validate_fmu(str(path)) == []
    md = read_model_description(path)
    assert md.fmiVersion == f"{fmi_version}.0"
    assert (md.coSimulation is not None) == (interface in ("cs", "both"))
    assert (md.modelExchange is not None) == (interface in ("me", "both"))


def test_slocum_preset_exports_with_its_own_names(built_fmu, slocum_model):
    path = built_fmu(slocum_model, 3, "cs")
    assert validate_fmu(str(path)) == []
    names = {v.name for v in read_model_description(path).modelVariables}
    assert {"r_p1", "m_b", "der(m_b)", "slider_speed_cmd", "ballast_rate_cmd"} <= names
    assert "d_p" not in names


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_variables_follow_the_model_names_units_and_parameters(built_fmu, htauv_model, fmi_version):
    m = htauv_model
    md = read_model_description(built_fmu(m, fmi_version, "both"))
    by_name = {v.name: v for v in md.modelVariables}
    x0, u0 = default_start(m)
    for i, s in enumerate(m.states):
        v = by_name[s.name]
        assert v.valueReference == 1 + i
        assert v.unit == s.unit
        assert v.initial == "exact" and float(v.start) == pytest.approx(x0[i], abs=0, rel=0)
        assert v.causality == ("output" if s.name in m.output_names else "local")
        der = by_name[f"der({s.name})"]
        assert der.derivative is v
    for j, s in enumerate(m.inputs):
        v = by_name[s.name]
        assert v.causality == "input" and v.unit == s.unit and float(v.start) == u0[j]
    assert {v.name for v in md.modelVariables if v.causality == "output"} == set(m.output_names)
    for k, s in enumerate(m.parameters):
        v = by_name[s.name]
        assert v.causality == "parameter" and float(v.start) == m.p0[k] and (v.unit or "") == s.unit
        assert v.variability == ("tunable" if is_tunable(s.name) else "fixed")
    assert by_name["hydrodynamics.KL"].variability == "tunable"
    assert by_name["elevator.KM_delta"].variability == "tunable"
    assert by_name["body.static_mass"].variability == "fixed"
    assert by_name["elevator.max_angle"].variability == "fixed"
    assert by_name["elevator.time_constant"].min == "0.0"  # the range of the parameter set
    assert len(md.outputs) == m.ny
    assert len(md.derivatives) == m.nx
    assert [d.variable.derivative.name for d in md.derivatives] == list(m.state_names)
    assert md.defaultExperiment.stepSize == "0.5"
    # the outputs depend on the states only, but for the buoyancy engine's power, which follows the piston
    # speed command without a lag (the command is the piston's speed, gated at the stroke ends)
    feed_through = {u.variable.name: {d.name for d in u.dependencies if d.causality == "input"} for u in md.outputs}
    assert {name: deps for name, deps in feed_through.items() if deps} == {"P_buoyancy": {"piston_speed_cmd"}}
    # the thrusters and the energy bookkeeping: units and descriptions from the model's signal tables
    for name, unit in (("thrust_cmd", "N"), ("thrust", "N"), ("P_propulsion", "W"), ("P_buoyancy", "W"),
                       ("P_hotel", "W"), ("E_propulsion", "J"), ("E_buoyancy", "J"), ("E_hotel", "J"),
                       ("E_total", "J")):
        v = by_name[name]
        assert v.unit == unit and v.description == m.signal(name).description != "", name
    assert by_name["thrust_cmd"].causality == "input"
    assert by_name["E_hotel"].causality == "output" and by_name["E_hotel"].initial == "exact"  # a state
    assert by_name["P_hotel"].initial == "calculated" and by_name["E_total"].initial == "calculated"
    # a derivative is named in the unit the model already uses for its dimension
    assert by_name["der(thrust)"].unit == "N/s" and by_name["der(E_propulsion)"].unit == "W"
    assert by_name["der(d_p)"].unit == "m/s" and by_name["der(q)"].unit == "rad/s^2"


BASE_UNITS_OF = {"N": {"kg": 1, "m": 1, "s": -2}, "J": {"kg": 1, "m": 2, "s": -2}, "W": {"kg": 1, "m": 2, "s": -3},
                 "N/s": {"kg": 1, "m": 1, "s": -3}, "m/s": {"m": 1, "s": -1}, "kg/m^3": {"kg": 1, "m": -3}}
"""Base-unit exponents of units the FMU declares (the SI brochure, 9th edition, table 4: N = kg m s^-2,
J = N m, W = J/s)."""


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_unit_definitions_carry_the_base_unit_exponents(built_fmu, htauv_model, fmi_version):
    """Every unit a variable uses is defined once, with the exponents of its SI base units: the named units
    N, J and W resolved (a named unit is no base unit of FMI)."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(built_fmu(htauv_model, fmi_version, "both")) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    defined = {}
    for unit in root.iter("Unit"):
        base = unit.find("BaseUnit")
        exps = {} if base is None else {k: int(v) for k, v in base.attrib.items()}
        assert set(exps) <= {"kg", "m", "s", "A", "K", "mol", "cd", "rad"}, unit.get("name")
        assert unit.get("name") not in defined, unit.get("name")
        defined[unit.get("name")] = exps
    used = {el.get("unit") for el in root.iter() if el.get("unit")}
    assert used == set(defined)
    for name, exps in BASE_UNITS_OF.items():
        assert defined[name] == exps, name
    for name, exps in defined.items():
        assert exps == parse_unit(name), name
    dimensions = [tuple(sorted(e.items())) for e in defined.values()]
    assert len(dimensions) == len(set(dimensions)), "one dimension, one unit name"


def test_fixed_internal_step_is_declared(built_fmu, htauv_model):
    md3 = read_model_description(built_fmu(htauv_model, 3, "both"))
    assert float(md3.coSimulation.fixedInternalStepSize) == DEFAULT_STEP_SIZE
    with zipfile.ZipFile(built_fmu(htauv_model, 2, "both")) as zf:
        xml = zf.read("modelDescription.xml").decode()
    assert f'fixedInternalStepSize="{DEFAULT_STEP_SIZE!r}"' in xml


@pytest.mark.parametrize("fmi_version,platform", ((2, "linux64"), (3, "x86_64-linux")))
def test_fmu_ships_binary_sources_and_build_description(built_fmu, htauv_model, fmi_version, platform):
    path = built_fmu(htauv_model, fmi_version, "both")
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
    assert f"binaries/{platform}/htauv.so" in names
    assert "sources/buildDescription.xml" in names
    md = read_model_description(path)
    files = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert {f"sources/{f}" for f in files} <= names
    assert "model_casadi.c" in files and f"fmi{fmi_version}Functions.c" in files
    assert {"fmi_common.c", f"fmi{fmi_version}_common.c"} <= set(files)  # the front end shared with the controller
    assert f"sources/fmi{fmi_version}Functions.h" in names  # the headers FMPy ships


def test_shipped_sources_rebuild_with_fmpy(built_fmu, tmp_path, htauv_model):
    """The sources and buildDescription.xml suffice to rebuild the binary (FMPy's CMake build)."""
    import shutil

    from fmpy import extract
    from fmpy.build import build_platform_binary
    from fmpy.simulation import simulate_fmu

    assert shutil.which("cmake"), "cmake is needed (.ci/system_deps.sh installs it)"
    src = extract(built_fmu(htauv_model, 2, "cs"), unzipdir=tmp_path / "unzipped")
    lib = Path(src) / "binaries" / "linux64" / "htauv.so"
    original = simulate_fmu(src, stop_time=10.0, output_interval=0.5)
    lib.unlink()
    (tmp_path / "build").mkdir()
    build_platform_binary(src, tmp_path / "build")
    assert lib.is_file()
    rebuilt = simulate_fmu(src, stop_time=10.0, output_interval=0.5)
    assert rebuilt["theta"].tolist() == original["theta"].tolist()


def test_no_compiler_is_a_clear_error(tmp_path, htauv_model, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(FMUError, match="no C compiler found"):
        find_compiler()
    with pytest.raises(FMUError, match="no C compiler found"):
        build_fmu(htauv_model, tmp_path / "x.fmu")
    with pytest.raises(FMUError, match="no-such-cc"):
        find_compiler("no-such-cc")


@pytest.mark.parametrize("kwargs,match", [
    ({"fmi_version": 4}, "'fmi_version' must be 2 or 3. Got 4"),
    ({"interface": "xx"}, "'interface' must be one of cs, me, both. Got 'xx'"),
    ({"step_size": 0.0}, "'step_size' must be a positive number"),
    ({"step_size": float("nan")}, "'step_size' must be a positive number"),
    ({"tunable": ["hydrodynamics.nope"]}, "unknown tunable parameter"),
    ({"model_identifier": "1bad"}, "must be a C identifier"),
])
def test_bad_options_raise_parameter_error(tmp_path, htauv_model, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        build_fmu(htauv_model, tmp_path / "x.fmu", **kwargs)


def test_bad_start_values_name_the_entry(tmp_path, htauv_model):
    m = htauv_model
    with pytest.raises(ParameterError, match=f"x0 must have {m.nx} entries"):
        build_fmu(m, tmp_path / "x.fmu", x0=[0.0, 1.0])
    with pytest.raises(ParameterError, match=f"u0 must have {m.nu} entries"):
        build_fmu(m, tmp_path / "x.fmu", u0=[0.0, 0.0])
    for j, name in enumerate(m.input_names):
        u0 = [0.0] * m.nu
        u0[j] = float("inf")
        with pytest.raises(ParameterError, match=f"u0 must be finite. Got inf for '{name}'"):
            build_fmu(m, tmp_path / "x.fmu", u0=u0)
    assert not (tmp_path / "x.fmu").exists()


def test_output_file_must_be_an_fmu(tmp_path, htauv_model):
    with pytest.raises(ParameterError, match="must end in '.fmu'"):
        build_fmu(htauv_model, tmp_path / "x.zip")


def test_compile_errors_carry_the_compiler_output(tmp_path, htauv_model):
    fake = tmp_path / "failing-cc"
    fake.write_text("#!/bin/sh\necho 'fake: error: nothing compiled' >&2\nexit 1\n")
    fake.chmod(0o755)
    with pytest.raises(FMUError, match="(?s)compiling the FMU failed.*fake: error: nothing compiled"):
        build_fmu(htauv_model, tmp_path / "x.fmu", compiler=str(fake))


def test_units_parse_to_base_units():
    assert parse_unit("kg/m/rad^2") == {"kg": 1, "m": -1, "rad": -2}
    assert parse_unit("kg m^2") == {"kg": 1, "m": 2}
    assert parse_unit("kg s/rad") == {"kg": 1, "s": 1, "rad": -1}
    assert parse_unit("") == {}
    assert derivative_unit("m") == "m/s"
    assert derivative_unit("m/s") == "m/s^2"
    assert derivative_unit("rad/s") == "rad/s^2"
    assert derivative_unit("kg") == "kg/s"
    assert derivative_unit("N") == "kg m/s^3"  # no name for the dimension given
    assert derivative_unit("N", ("m", "N/s")) == "N/s" and derivative_unit("J", ("J", "W")) == "W"
    assert derivative_unit("m", ("kg", "m/s", "m s^-1")) == "m/s"  # the first of the dimension
    assert parse_unit("N") == {"kg": 1, "m": 1, "s": -2} and parse_unit("W/m^2") == {"kg": 1, "s": -3}
    with pytest.raises(FMUError, match="unit 'furlong': expected products of"):
        parse_unit("furlong")


def test_layout_refuses_an_output_named_like_a_state_that_is_not_it(htauv_model):
    from plant.model import Signal

    model = copy.copy(htauv_model)  # its own outputs: the session's model stays as it is
    x0, u0 = default_start(model)
    outputs = list(model.outputs)
    outputs[4] = Signal("theta", "rad", "not the state")  # alpha renamed to a state's name
    model.outputs = tuple(outputs)
    with pytest.raises(FMUError, match="output 'theta' has the name of a state but is not that state"):
        layout(model, x0=x0, u0=u0)


@pytest.mark.parametrize("model_fixture", ["htauv_model", "slocum_model"])
def test_value_reference_macros_are_the_layouts_first_value_references(request, model_fixture):
    model = request.getfixturevalue(model_fixture)
    lay = layout(model)
    header, _ = model_config(model, lay, casadi_functions(model), interface="both", step_size=DEFAULT_STEP_SIZE,
                             token="{token}")
    macros = dict(re.findall(r"^#define (VR_\w+) (\d+)u$", header, flags=re.MULTILINE))
    assert int(macros["VR_TIME"]) == lay.vr("time") == 0
    for kind in ("state", "derivative", "input", "output", "parameter"):
        assert int(macros[f"VR_{kind.upper()}0"]) == lay.by_kind(kind)[0].vr
    assert int(macros["VR_COUNT"]) == len(lay.variables) == lay.variables[-1].vr + 1


def test_a_layout_whose_kinds_are_not_contiguous_is_refused(htauv_model):
    nx = htauv_model.nx
    lay = layout(htauv_model)
    funcs = casadi_functions(htauv_model)
    v = list(lay.variables)
    d = nx + 1  # der(x), the first derivative
    v[2], v[d] = dataclasses.replace(v[2], vr=d), dataclasses.replace(v[d], vr=2)  # swap the second state and der(x)
    got = ", ".join(map(str, [1, *range(3, nx + 2)]))
    with pytest.raises(FMUError, match=rf"'state' must be one contiguous range 1\.\.{nx}; got {got}$"):
        model_config(htauv_model, dataclasses.replace(lay, variables=tuple(v)), funcs, interface="cs",
                     step_size=DEFAULT_STEP_SIZE, token="{token}")
    first = lay.by_kind("parameter")[0].vr
    assert first == 1 + 2 * nx + htauv_model.nu + len(lay.by_kind("output"))
    shifted = tuple(dataclasses.replace(x, vr=x.vr + 1) if x.kind == "parameter" else x for x in lay.variables)
    with pytest.raises(FMUError, match=rf"'parameter' must start at {first}, right after those of kind 'output'; "
                                       rf"got {first + 1}$"):
        model_config(htauv_model, dataclasses.replace(lay, variables=shifted), funcs, interface="cs",
                     step_size=DEFAULT_STEP_SIZE, token="{token}")


def test_tunability_is_the_parameter_metadata(htauv_model, slocum_model):
    for model in (htauv_model, slocum_model):
        lay = layout(model)
        for spec, v in zip(model.parameter_specs, lay.by_kind("parameter")):
            assert is_tunable(spec.name) == spec.tunable
            assert v.variability == ("tunable" if spec.tunable else "fixed")
            assert (v.minimum, v.maximum, v.min_open) == (spec.low, spec.high, spec.low_open)
    assert is_tunable("hydrodynamics.Kq") and not is_tunable("ballast.max_rate")


@pytest.mark.parametrize("name,match", [
    ("hull.KL", r"unknown parameter 'hull.KL': expected 'section.key' with a section among environment, body"),
    ("elevator.gain", r"unknown parameter 'elevator.gain': section 'elevator' has the keys KL_delta, KD_delta"),
    ("KL", r"unknown parameter 'KL'"),
])
def test_is_tunable_refuses_unknown_names(name, match):
    with pytest.raises(ParameterError, match=match):
        is_tunable(name)
