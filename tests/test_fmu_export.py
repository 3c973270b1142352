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
from plant.errors import FMUError, ParameterError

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
    # outputs depend only on states (no direct feed-through of the commands)
    for unknown in md.outputs:
        assert all(dep.causality != "input" for dep in unknown.dependencies)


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
    ({"x0": [0.0, 1.0]}, "x0 must have 8 entries"),
    ({"u0": [float("inf"), 0.0]}, "u0 must be finite. Got inf for 'delta_cmd'"),
    ({"tunable": ["hydrodynamics.nope"]}, "unknown tunable parameter"),
    ({"model_identifier": "1bad"}, "must be a C identifier"),
])
def test_bad_options_raise_parameter_error(tmp_path, htauv_model, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        build_fmu(htauv_model, tmp_path / "x.fmu", **kwargs)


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
    lay = layout(htauv_model)
    funcs = casadi_functions(htauv_model)
    v = list(lay.variables)
    v[2], v[9] = dataclasses.replace(v[2], vr=9), dataclasses.replace(v[9], vr=2)  # swap the second state and der(x)
    with pytest.raises(FMUError, match=r"'state' must be one contiguous range 1\.\.8; got 1, 3, 4, 5, 6, 7, 8, 9$"):
        model_config(htauv_model, dataclasses.replace(lay, variables=tuple(v)), funcs, interface="cs",
                     step_size=DEFAULT_STEP_SIZE, token="{token}")
    shifted = tuple(dataclasses.replace(x, vr=x.vr + 1) if x.kind == "parameter" else x for x in lay.variables)
    with pytest.raises(FMUError, match=r"'parameter' must start at 24, right after those of kind 'output'; got 25$"):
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
