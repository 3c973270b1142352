"""Vehicles declare their capabilities; no code asks a vehicle's kind.

Each vehicle is one entry of plant.params.vehicles.VEHICLES. These tests hold the declarations of the
two vehicles against their models, and scan the packages for kind comparisons, isinstance tests on a
vehicle's parameter class and tables keyed by kind outside the registry.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from controller.campaign.quantities import fault_quantities
from plant import GliderModel, load_params
from plant.errors import ParameterError
from plant.params import (
    KINDS,
    PRESETS,
    VEHICLES,
    HtauvParams,
    SlocumParams,
    elevator_drag_form,
    present_sections,
    replace_params,
    section_classes,
    vehicle,
    vehicle_of,
)

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("plant", "controller", "fmu", "htauv_cli")
REGISTRY = ROOT / "plant" / "params" / "vehicles.py"
PARAMETER_CLASSES = tuple(v.params_class.__name__ for v in VEHICLES.values())

KIND_COMPARISON = re.compile(r"""kind\s*(==|!=)\s*["']|["']\s*(==|!=)\s*\w*\.?kind\b""")
"""A comparison of a ``kind`` with a string literal, either way round."""


def _vehicle_kind_checks(text: str, where: str) -> list[str]:
    """``where:line: code`` of each vehicle-kind comparison, isinstance test on a vehicle's parameter class and
table keyed by vehicle kind."""
    found = []
    for number, line in enumerate(text.splitlines(), start=1):
        if KIND_COMPARISON.search(line) and any(f'"{k}"' in line or f"'{k}'" in line for k in VEHICLES):
            found.append(f"{where}:{number}: {line.strip()}")
    for node in ast.walk(ast.parse(text, filename=where)):
        if _is_call(node, "isinstance", "issubclass"):
            assert isinstance(node, ast.Call)
            tested = node.args[1:]
        elif isinstance(node, ast.Compare) and _is_call(node.left, "type"):
            tested = node.comparators
        elif isinstance(node, ast.Dict):  # a table keyed by vehicle kind
            keys = {k.value for k in node.keys if isinstance(k, ast.Constant)}
            if len(keys & set(VEHICLES)) > 1:
                found.append(f"{where}:{node.lineno}: {ast.unparse(node)}")
            continue
        else:
            continue
        names = {getattr(n, "id", getattr(n, "attr", "")) for arg in tested for n in ast.walk(arg)}
        if names & set(PARAMETER_CLASSES):
            found.append(f"{where}:{node.lineno}: {ast.unparse(node)}")
    return found


def _is_call(node: ast.AST, *functions: str) -> bool:
    return isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in functions


def _package_files() -> list[Path]:
    return sorted(p for package in PACKAGES for p in (ROOT / package).rglob("*.py")
                  if "__pycache__" not in p.parts and p != REGISTRY)


def test_no_code_asks_the_vehicle_kind() -> None:
    found = [hit for path in _package_files()
             for hit in _vehicle_kind_checks(path.read_text(), str(path.relative_to(ROOT)))]
    assert not found, "ask a capability of the vehicle, not its kind:\n" + "\n".join(found)


def _probe(line: str) -> list[str]:
    body = f"{line} pass" if line.endswith(":") else line
    return _vehicle_kind_checks(f"def probe(model, params, p, self, leg, trim, s):\n    {body}\n", "probe.py")


@pytest.mark.parametrize("line", [
    'if model.kind == "htauv":', "if params.kind != 'slocum':", 'x = "d_p" if self.kind == "htauv" else "m_b"',
    'if "htauv" == model.kind:', "ok = isinstance(p, HtauvParams)", "ok = isinstance(p, (SlocumParams, int))",
    "ok = type(p) is plant.params.HtauvParams", 'STATE = {"htauv": "d_p", "slocum": "m_b"}',
])
def test_the_scan_finds_kind_checks(line: str) -> None:
    assert len(_probe(line)) == 1


@pytest.mark.parametrize("line", ['if leg.kind == "glide":', 'if trim.kind != "level":', "isinstance(s, Piston)",
                                  'kind = params.kind  # "htauv"', 'name = "htauv"', "ok = type(p) is float",
                                  "ok = isinstance(HtauvParams, type)"])
def test_the_scan_leaves_other_kinds_alone(line: str) -> None:
    assert _probe(line) == []


def test_one_registry_lists_the_vehicles() -> None:
    assert KINDS == tuple(VEHICLES) == ("htauv", "slocum") == PRESETS
    assert [v.params_class for v in VEHICLES.values()] == [HtauvParams, SlocumParams]
    for kind, v in VEHICLES.items():
        assert v.kind == kind and vehicle(kind) is v
        assert section_classes(kind) == dict(v.sections)
        params = load_params(kind)
        assert vehicle_of(params) is v and params.kind == kind


def test_htauv_declares_piston_elevator_and_thrusters() -> None:
    v = VEHICLES["htauv"]
    assert (v.buoyancy_state, v.buoyancy_input, v.pitch_state, v.pitch_actuator) == (
        "d_p", "piston_speed_cmd", "delta", "elevator")
    assert v.has_elevator and v.may_have_thrusters
    assert dict(v.glide_knobs) == {"piston": "d_p", "elevator": "delta"}
    assert v.glide_knob("d_p") == "piston" and v.glide_knob("m_b") is None
    assert [p[0] for p in v.plot_panels] == ["z", "theta", "V", "alpha", "delta", "d_p"]
    model = GliderModel(load_params("htauv"))
    assert model.has_elevator and model.has_piston and model.has_thruster
    assert (model.buoyancy_state, model.buoyancy_input, model.pitch_state) == ("d_p", "piston_speed_cmd", "delta")
    bare = GliderModel(replace_params(load_params("htauv"), thruster=None))
    assert not bare.has_thruster and "thrust_cmd" not in bare.input_names and bare.has_elevator


def test_slocum_declares_slider_and_pump_without_elevator() -> None:
    v = VEHICLES["slocum"]
    assert (v.buoyancy_state, v.buoyancy_input, v.pitch_state, v.pitch_actuator) == (
        "m_b", "ballast_rate_cmd", "r_p1", "sliding mass")
    assert not v.has_elevator and not v.may_have_thrusters
    assert dict(v.glide_knobs) == {"slider": "r_p1"} and v.glide_knob("m_b") is None
    assert [p[0] for p in v.plot_panels] == ["z", "theta", "V", "alpha", "r_p1", "m_0"]
    params = load_params("slocum")
    assert params.piston is None and params.elevator is None and params.thruster is None
    assert present_sections(params) == ["environment", "body", "hydrodynamics", "sliding_mass", "ballast", "energy"]
    model = GliderModel(params)
    assert not model.has_elevator and not model.has_piston and not model.has_thruster
    assert (model.buoyancy_state, model.buoyancy_input, model.pitch_state) == ("m_b", "ballast_rate_cmd", "r_p1")


@pytest.mark.parametrize("kind", list(VEHICLES))
def test_declarations_agree_with_the_model(kind: str) -> None:
    v = VEHICLES[kind]
    model = GliderModel(load_params(kind))
    assert model.vehicle is v
    core_states, core_inputs, _ = v.signals
    assert model.state_names[:len(core_states)] == tuple(s.name for s in core_states)
    assert model.input_names[:len(core_inputs)] == tuple(s.name for s in core_inputs)
    assert model.actuator(v.buoyancy_state).input == v.buoyancy_input
    assert v.pitch_state in model.state_names and v.pitch_state in model.actuator_state_bounds
    assert set(v.glide_knobs.values()) <= set(model.actuator_state_bounds)
    assert model.has_elevator == v.has_elevator == ("delta" in model.state_names)
    assert model.has_thruster == ("thrust_cmd" in model.input_names)
    outputs = set(model.output_names)
    assert all(name in outputs for name, _, _ in v.plot_panels)
    guess = v.glide_guess(model.params, model.actuator_state_bounds, 1.0)
    assert set(guess) == set(model.glide_actuator_bounds)


def test_the_elevator_drag_form_comes_from_the_elevator() -> None:
    square = replace_params(load_params("htauv"), elevator={"drag_form": "square"})
    assert elevator_drag_form(square) == GliderModel(square).drag_form == "square"
    assert elevator_drag_form(load_params("slocum")) == "abs"


def test_an_unknown_kind_and_a_foreign_class_say_what_is_expected() -> None:
    with pytest.raises(ParameterError, match=r"The 'kind' key must be one of \['htauv', 'slocum'\]. Got 'glider'"):
        vehicle("glider")
    with pytest.raises(ParameterError, match="params must be HtauvParams or SlocumParams, got dict"):
        GliderModel({"kind": "htauv"})  # type: ignore[arg-type]


def test_the_stuck_elevator_fault_needs_an_elevator() -> None:
    table = {"stuck_elevator": {"time": 10.0, "angle": 0.0}}
    assert len(fault_quantities(table, load_params("htauv"))) == 2
    with pytest.raises(ParameterError, match=r"'campaign.faults.stuck_elevator' fault needs a vehicle with an "
                                             r"elevator. Got a slocum parameter set \(no elevator\)"):
        fault_quantities(table, load_params("slocum"))
