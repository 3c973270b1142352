"""Export a :class:`~plant.model.GliderModel` as a standalone native FMU (FMI 2.0 or 3.0, CS and/or ME).

The equations come from CasADi's C code generator only: the right-hand side ``f``, the outputs ``h``,
one Runge-Kutta (RK4) step of symbolic length for Co-Simulation, and the dense Jacobian of ``(f, h)``
with respect to ``(x, u)`` for directional derivatives. The FMI layer in ``fmu/c`` is hand-written once
against the small interface of ``fmu/c/model.h``; the model-specific tables it needs (sizes, value
references, start values, parameter ranges, names) are generated here from the model's names, units
and parameter set, as is ``modelDescription.xml``. Everything is compiled with the system C compiler
with warnings as errors, and the sources and ``buildDescription.xml`` are shipped inside the FMU.

Value references (the same in FMI 2.0 and 3.0)::

    0                       time (independent variable)
    1 .. nx                 states (causality output when the state is also a model output)
    nx+1 .. 2nx             state derivatives der(<state>)
    2nx+1 .. 2nx+nu         inputs
    then                    outputs that are not states (calculated)
    then                    parameters (fixed or tunable)
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import re
import shutil
import subprocess
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Iterable, Optional, Sequence, Union

import casadi as ca
import numpy as np

from plant.errors import FMUError, ParameterError
from plant.model import GliderModel
from plant.simulate import rk4_step
from plant.validate import check_vector

DEFAULT_STEP_SIZE = 0.05
"""Fixed internal step (s) of the Co-Simulation RK4 solver."""

DEFAULT_COMMUNICATION_STEP = 0.5
"""Communication step (s) proposed in the DefaultExperiment."""

DEFAULT_STOP_TIME = 600.0
"""Stop time (s) proposed in the DefaultExperiment."""

FMI_VERSIONS = (2, 3)
INTERFACES = ("cs", "me", "both")

TUNABLE_SECTIONS = ("hydrodynamics",)
"""Parameter sections that are tunable after initialisation: the hydrodynamic coefficients."""

TUNABLE_PREFIX = "K"
"""Keys starting with this letter (the hydrodynamic coefficients of other sections, e.g. elevator.KL_delta)
are tunable too; every other parameter (masses, geometry, limits, time constants) is fixed."""

CFLAGS = ("-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror")
"""Flags of the export-time compilation (warnings are errors)."""

GENERATED_CFLAGS = ("-Wno-unused-parameter",)
"""Extra flag for the CasADi-generated file only."""

HAND_WRITTEN_SOURCES = ("model.h", "model.c", "instance.h", "instance.c")
FMI_SOURCES = {2: "fmi2Functions.c", 3: "fmi3Functions.c"}
FMI_HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
COMPILED_SOURCES = ("model_config.c", "model_casadi.c", "model.c", "instance.c")
"""C files compiled into every binary (generated, then hand-written), before the FMI layer's file."""

DEFAULT_GLIDE_ANGLE_DEG = 30.0
"""Glide angle (deg) of the default start state of vehicles that need one besides the net buoyancy."""

_BUOYANCY_ACTUATOR = {"htauv": "d_p", "slocum": "m_b"}
"""The state that sets the net buoyancy, by vehicle kind."""

_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


# ---------------------------------------------------------------------------------------------- variables
@dataclass(frozen=True)
class Variable:
    """One FMU variable.

    Attributes
    ----------
    name, unit, description : str
        As in the model (``unit`` is ``""`` for dimensionless).
    vr : int
        Value reference.
    kind : {"time", "state", "derivative", "input", "output", "parameter"}
    causality, variability : str
        FMI causality and variability.
    start : float or None
        Start value (None for calculated variables).
    index : int
        Position in the model's vector of this kind (state, input, output row of ``h``, parameter).
    minimum, maximum : float
        Allowed range (parameters; +-inf when unbounded).
    """

    name: str
    unit: str
    description: str
    vr: int
    kind: str
    causality: str
    variability: str
    start: Optional[float]
    index: int
    minimum: float = -math.inf
    maximum: float = math.inf
    min_open: bool = False


@dataclass(frozen=True)
class FMULayout:
    """The variables of the FMU of one model, in value-reference order, and what they map to."""

    model_identifier: str
    variables: tuple[Variable, ...]
    state_output_rows: tuple[int, ...]
    """For each state, its row in ``h`` if the state is also an output, else -1."""
    output_rows: tuple[int, ...]
    """Rows in ``h`` of the outputs that are not states, in value-reference order."""

    def by_kind(self, kind: str) -> list[Variable]:
        return [v for v in self.variables if v.kind == kind]

    def vr(self, name: str) -> int:
        """Value reference of a variable by name; ``FMUError`` listing the names if unknown."""
        for v in self.variables:
            if v.name == name:
                return v.vr
        raise FMUError(f"unknown FMU variable '{name}'; expected one of: {', '.join(v.name for v in self.variables)}")


def is_tunable(name: str) -> bool:
    """Whether a parameter (``"section.key"``) may be changed after initialisation.

    Hydrodynamic coefficients are tunable (they are what a user fits and re-fits during a run);
    masses, geometry, actuator limits and time constants are fixed (they set the structure).
    """
    section, _, key = name.partition(".")
    return section in TUNABLE_SECTIONS or key.startswith(TUNABLE_PREFIX)


def _parameter_ranges(model: GliderModel) -> dict[str, tuple[float, float, bool]]:
    """``{"section.key": (low, high, low_open)}`` from the parameter dataclasses' metadata."""
    out = {}
    for f in dataclasses.fields(type(model.params)):
        section = getattr(model.params, f.name)
        if not dataclasses.is_dataclass(section):
            continue
        for g in dataclasses.fields(type(section)):
            meta = g.metadata
            out[f"{f.name}.{g.name}"] = (float(meta.get("low", -math.inf)), float(meta.get("high", math.inf)),
                                         bool(meta.get("low_open", False)))
    return out


def default_start(model: GliderModel) -> tuple[np.ndarray, np.ndarray]:
    """Start state and input of the FMU when none are given: a steady dive at half the heavy net buoyancy.

    Returns
    -------
    x0 : numpy.ndarray, shape (nx,)
    u0 : numpy.ndarray, shape (nu,)
    """
    from plant.trim import steady_glide

    lo_hi = model.actuator_state_bounds[_BUOYANCY_ACTUATOR[model.kind]]
    m0 = 0.5 * model.net_buoyancy(lo_hi[1])
    try:
        trim = steady_glide(model, net_buoyancy=m0)
    except ParameterError:  # the vehicle needs a second quantity fixed (no elevator to default to zero)
        trim = steady_glide(model, net_buoyancy=m0, glide_angle=math.radians(DEFAULT_GLIDE_ANGLE_DEG))
    return np.asarray(trim.x, dtype=float), np.asarray(trim.u, dtype=float)


def layout(model: GliderModel, *, x0: Optional[Sequence[float]] = None, u0: Optional[Sequence[float]] = None,
           tunable: Optional[Iterable[str]] = None, model_identifier: Optional[str] = None) -> FMULayout:
    """The FMU variables of a model: names, units, value references, causality, start values.

    Parameters
    ----------
    model : GliderModel
    x0 : array_like, shape (nx,), optional
        Start values of the states (SI units); default :func:`default_start` (a steady dive).
    u0 : array_like, shape (nu,), optional
        Start values of the inputs; default the input of that steady dive.
    tunable : iterable of str, optional
        Names of the tunable parameters; default :func:`is_tunable`.
    model_identifier : str, optional
        C identifier of the FMU (default: the parameter set's name).

    Raises
    ------
    ParameterError
        For malformed start values, unknown tunable names or a bad identifier.
    FMUError
        If an output shares a state's name but is not that state.
    """
    ident = model_identifier if model_identifier is not None else re.sub(r"\W", "_", model.params.name)
    if not isinstance(ident, str) or not _IDENTIFIER.match(ident):
        raise ParameterError(f"The 'model_identifier' must be a C identifier. Got {ident!r} instead.")
    x_trim, u_trim = default_start(model) if x0 is None or u0 is None else (None, None)
    xs = x_trim if x0 is None else check_vector("x0", x0, model.nx, model.state_names)
    us = u_trim if u0 is None else check_vector("u0", u0, model.nu, model.input_names)
    if tunable is None:
        tunable_set = {n for n in model.parameter_names if is_tunable(n)}
    else:
        tunable_set = set(tunable)
        unknown = tunable_set - set(model.parameter_names)
        if unknown:
            raise ParameterError(f"unknown tunable parameter(s) {', '.join(sorted(unknown))}; expected names from: "
                                 f"{', '.join(model.parameter_names)}")
    ranges = _parameter_ranges(model)

    # Which outputs are states: same name and the very same expression.
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", model.n_params)
    y = model.h(x, u, p)
    state_rows = [-1] * model.nx
    for j, name in enumerate(model.output_names):
        if name in model.state_names:
            i = model.state_index(name)
            if not ca.is_equal(y[j], x[i]):
                raise FMUError(f"output '{name}' has the name of a state but is not that state")
            state_rows[i] = j
    output_rows = [j for j, name in enumerate(model.output_names) if name not in model.state_names]

    vs: list[Variable] = [Variable("time", "s", "simulation time", 0, "time", "independent", "continuous", None, 0)]
    vr = 1
    for i, s in enumerate(model.states):
        causality = "output" if state_rows[i] >= 0 else "local"
        vs.append(Variable(s.name, s.unit, s.description, vr, "state", causality, "continuous", float(xs[i]), i))
        vr += 1
    for i, s in enumerate(model.states):
        vs.append(Variable(f"der({s.name})", derivative_unit(s.unit), f"time derivative of {s.name}", vr,
                           "derivative", "local", "continuous", None, i))
        vr += 1
    for i, s in enumerate(model.inputs):
        vs.append(Variable(s.name, s.unit, s.description, vr, "input", "input", "continuous", float(us[i]), i))
        vr += 1
    for j in output_rows:
        s = model.outputs[j]
        vs.append(Variable(s.name, s.unit, s.description, vr, "output", "output", "continuous", None, j))
        vr += 1
    for k, s in enumerate(model.parameters):
        lo, hi, lo_open = ranges.get(s.name, (-math.inf, math.inf, False))
        variability = "tunable" if s.name in tunable_set else "fixed"
        vs.append(Variable(s.name, s.unit, s.description, vr, "parameter", "parameter", variability,
                           float(model.p0[k]), k, lo, hi, lo_open))
        vr += 1
    return FMULayout(ident, tuple(vs), tuple(state_rows), tuple(output_rows))


# -------------------------------------------------------------------------------------------------- units
def parse_unit(unit: str) -> dict[str, int]:
    """Exponents of the SI base units (and rad) of a unit string such as ``"kg/m/rad^2"`` or ``"kg m^2"``.

    Raises
    ------
    FMUError
        For a token that is not a base unit.
    """
    exps: dict[str, int] = {}
    if unit in ("", "1"):
        return exps
    for k, part in enumerate(unit.split("/")):
        sign = 1 if k == 0 else -1
        for token in part.split():
            name, _, power = token.partition("^")
            if name == "1" and not power:
                continue
            if name not in _BASE_UNITS:
                raise FMUError(f"unit '{unit}': expected products of {', '.join(_BASE_UNITS)}, got '{name}'")
            try:
                e = int(power) if power else 1
            except ValueError:
                raise FMUError(f"unit '{unit}': expected an integer exponent, got '{power}'") from None
            exps[name] = exps.get(name, 0) + sign * e
    return {k: v for k, v in exps.items() if v != 0}


def derivative_unit(unit: str) -> str:
    """The unit of the time derivative of a quantity in ``unit`` (e.g. ``"m"`` -> ``"m/s"``)."""
    exps = parse_unit(unit)
    exps["s"] = exps.get("s", 0) - 1
    num = [f"{b}" if exps[b] == 1 else f"{b}^{exps[b]}" for b in _BASE_UNITS if exps.get(b, 0) > 0]
    den = [f"{b}" if exps[b] == -1 else f"{b}^{-exps[b]}" for b in _BASE_UNITS if exps.get(b, 0) < 0]
    text = " ".join(num) if num else "1"
    return text + "".join(f"/{d}" for d in den)


# ---------------------------------------------------------------------------------------- modelDescription
def _fmt(value: float) -> str:
    return repr(float(value))


def _dependencies(model: GliderModel) -> tuple[list[list[int]], list[list[int]]]:
    """Structural dependencies of each derivative and each output row of ``h`` on ``(x, u)`` column indices."""
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", model.n_params)
    xu = ca.vertcat(x, u)
    deps = []
    for expr in (model.f(x, u, p), model.h(x, u, p)):
        sp = ca.jacobian(expr, xu).sparsity()
        rows, cols = sp.get_triplet()
        lists: list[list[int]] = [[] for _ in range(expr.numel())]
        for r, c in zip(rows, cols):
            lists[r].append(c)
        deps.append([sorted(set(d)) for d in lists])
    return deps[0], deps[1]


def model_description(model: GliderModel, lay: FMULayout, *, fmi_version: int, interface: str, step_size: float,
                      token: str, sources: Sequence[str], stop_time: float = DEFAULT_STOP_TIME,
                      communication_step: float = DEFAULT_COMMUNICATION_STEP) -> bytes:
    """``modelDescription.xml`` of the FMU as UTF-8 bytes.

    Parameters
    ----------
    model, lay
        The model and its :func:`layout`.
    fmi_version : {2, 3}
    interface : {"cs", "me", "both"}
    step_size : float
        Fixed internal step of the Co-Simulation solver (s).
    token : str
        GUID (FMI 2.0) or instantiation token (FMI 3.0).
    sources : sequence of str
        Names of the C files compiled into the binary (listed under SourceFiles in FMI 2.0).
    """
    fmi3 = fmi_version == 3
    root = ET.Element("fmiModelDescription")
    root.set("fmiVersion", "3.0" if fmi3 else "2.0")
    root.set("modelName", f"{lay.model_identifier}")
    root.set("instantiationToken" if fmi3 else "guid", token)
    root.set("description", f"Vertical-plane glide model of the '{model.params.name}' vehicle "
                            f"({model.nx} states, {model.nu} inputs), generated from the CasADi model")
    root.set("generationTool", "htauv fmu.export (CasADi " + ca.__version__ + ")")
    root.set("generationDateAndTime", datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))
    root.set("variableNamingConvention", "structured")
    if not fmi3:
        root.set("numberOfEventIndicators", "0")

    flag = "canGetAndSetFMUState" if fmi3 else "canGetAndSetFMUstate"
    ser = "canSerializeFMUState" if fmi3 else "canSerializeFMUstate"
    dd = "providesDirectionalDerivatives" if fmi3 else "providesDirectionalDerivative"
    common = {"modelIdentifier": lay.model_identifier, flag: "true", ser: "true", dd: "true"}
    if fmi3:
        common["providesAdjointDerivatives"] = "true"
    else:
        common["canNotUseMemoryManagementFunctions"] = "true"
    if interface in ("me", "both"):
        me = ET.SubElement(root, "ModelExchange", common)
        if fmi3:
            me.set("needsCompletedIntegratorStep", "false")
        else:
            me.set("completedIntegratorStepNotNeeded", "true")
            _source_files(me, sources)
    if interface in ("cs", "both"):
        cs = ET.SubElement(root, "CoSimulation", common)
        cs.set("canHandleVariableCommunicationStepSize", "true")
        if fmi3:
            cs.set("fixedInternalStepSize", _fmt(step_size))
        else:
            _source_files(cs, sources)

    units = ET.SubElement(root, "UnitDefinitions")
    for name in sorted({v.unit for v in lay.variables if v.unit}):
        unit = ET.SubElement(units, "Unit", {"name": name})
        exps = parse_unit(name)
        if exps:
            ET.SubElement(unit, "BaseUnit", {k: str(e) for k, e in exps.items()})

    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", {"name": "logStatusError", "description": "failed calls, with the values"})
    ET.SubElement(cats, "Category", {"name": "logCalls", "description": "every call (with debug logging on)"})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": _fmt(stop_time), "tolerance": "1e-08",
                                              "stepSize": _fmt(communication_step)})
    solver = {"method": "rk4", "fixedInternalStepSize": _fmt(step_size)}
    if not fmi3:  # FMI 2.0 has no attribute for it: a vendor annotation before the variables
        tool = ET.SubElement(ET.SubElement(root, "VendorAnnotations"), "Tool", {"name": "htauv"})
        ET.SubElement(tool, "CoSimulationSolver", solver)

    variables = ET.SubElement(root, "ModelVariables")
    index = {}  # FMI 2.0: 1-based position in ModelVariables
    for pos, v in enumerate(lay.variables, start=1):
        index[v.vr] = pos
        attrs = {"name": v.name, "valueReference": str(v.vr), "description": v.description,
                 "causality": v.causality, "variability": v.variability}
        if v.kind in ("state", "input", "parameter"):
            attrs["initial"] = "exact" if v.kind != "input" else None
        elif v.kind in ("output", "derivative"):
            attrs["initial"] = "calculated"
        attrs = {k: a for k, a in attrs.items() if a is not None}
        typed = {}
        if v.unit:
            typed["unit"] = v.unit
        if v.start is not None:
            typed["start"] = _fmt(v.start)
        if math.isfinite(v.minimum):
            typed["min"] = _fmt(v.minimum)
        if math.isfinite(v.maximum):
            typed["max"] = _fmt(v.maximum)
        if v.kind == "derivative":
            state_vr = 1 + v.index
            typed["derivative"] = str(state_vr if fmi3 else index[state_vr])
        if fmi3:
            ET.SubElement(variables, "Float64", {**attrs, **typed})
        else:
            sv = ET.SubElement(variables, "ScalarVariable", attrs)
            ET.SubElement(sv, "Real", typed)

    der_deps, out_deps = _dependencies(model)
    states = lay.by_kind("state")
    inputs = lay.by_kind("input")
    known_vr = [v.vr for v in states] + [v.vr for v in inputs]

    def dep_list(cols: list[int]) -> str:
        return " ".join(str(known_vr[c] if fmi3 else index[known_vr[c]]) for c in cols)

    outputs = [(v, out_deps[lay.state_output_rows[v.index]] if v.kind == "state" else out_deps[v.index])
               for v in lay.variables if v.causality == "output"]
    derivatives = [(v, der_deps[v.index]) for v in lay.by_kind("derivative")]
    initial = [v for v in lay.variables if v.kind in ("derivative", "output")]
    structure = ET.SubElement(root, "ModelStructure")
    ref = "valueReference" if fmi3 else "index"

    def ident(v: Variable) -> str:
        return str(v.vr if fmi3 else index[v.vr])

    if fmi3:
        for v, deps in outputs:
            ET.SubElement(structure, "Output", {ref: ident(v), "dependencies": dep_list(deps)})
        for v, deps in derivatives:
            ET.SubElement(structure, "ContinuousStateDerivative", {ref: ident(v), "dependencies": dep_list(deps)})
        for v in initial:
            ET.SubElement(structure, "InitialUnknown", {ref: ident(v)})
    else:
        el = ET.SubElement(structure, "Outputs")
        for v, deps in outputs:
            ET.SubElement(el, "Unknown", {ref: ident(v), "dependencies": dep_list(deps)})
        el = ET.SubElement(structure, "Derivatives")
        for v, deps in derivatives:
            ET.SubElement(el, "Unknown", {ref: ident(v), "dependencies": dep_list(deps)})
        el = ET.SubElement(structure, "InitialUnknowns")
        for v in initial:
            ET.SubElement(el, "Unknown", {ref: ident(v)})
    if fmi3:  # FMI 3.0: annotations come last
        tool = ET.SubElement(ET.SubElement(root, "Annotations"), "Annotation", {"type": "htauv"})
        ET.SubElement(tool, "CoSimulationSolver", solver)
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"


def _source_files(parent: ET.Element, sources: Sequence[str]) -> None:
    el = ET.SubElement(parent, "SourceFiles")
    for name in sources:
        ET.SubElement(el, "File", {"name": name})


def build_description(lay: FMULayout, sources: Sequence[str]) -> bytes:
    """``sources/buildDescription.xml`` (the FMI 3.0 format, also read for FMI 2.0 FMUs)."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": lay.model_identifier})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in sources:
        ET.SubElement(files, "SourceFile", {"name": name})
    ET.SubElement(files, "PreprocessorDefinition", {"name": "CASADI_SYMBOL_EXPORT", "value": ""})
    ET.SubElement(config, "Library", {"name": "m"})
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"


# ------------------------------------------------------------------------------------------------ C code
def casadi_functions(model: GliderModel) -> list[ca.Function]:
    """The CasADi functions compiled into the FMU: ``model_f``, ``model_h``, ``model_step``, ``model_jac``.

    ``model_step(x, u, p, h)`` is :func:`plant.simulate.rk4_step`, one classical RK4 step of length
    ``h`` with ``u`` held (the very step of :func:`plant.simulate.step_function`);
    ``model_jac(x, u, p)`` is the dense Jacobian of ``(f, h)`` with respect to ``(x, u)``,
    shape (nx + ny, nx + nu).
    """
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", model.n_params)
    h = ca.SX.sym("h")
    x_next = rk4_step(model)(x, u, p, h)
    jac = ca.densify(ca.jacobian(ca.vertcat(model.f(x, u, p), model.h(x, u, p)), ca.vertcat(x, u)))
    return [
        ca.Function("casadi_model_f", [x, u, p], [model.f(x, u, p)]),
        ca.Function("casadi_model_h", [x, u, p], [model.h(x, u, p)]),
        ca.Function("casadi_model_step", [x, u, p, h], [x_next]),
        ca.Function("casadi_model_jac", [x, u, p], [jac]),
    ]


def _c_array(ctype: str, name: str, values: Sequence, fmt=str) -> str:
    body = ", ".join(fmt(v) for v in values) if len(values) else "0"
    size = max(len(values), 1)
    return f"const {ctype} {name}[{size}] = {{{body}}};\n"


def _c_double(v: float) -> str:
    if math.isinf(v):
        return "INFINITY" if v > 0 else "-INFINITY"
    return repr(float(v))


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def model_config(model: GliderModel, lay: FMULayout, funcs: Sequence[ca.Function], *, interface: str,
                 step_size: float, token: str) -> tuple[str, str]:
    """Texts of ``model_config.h`` and ``model_config.c``: sizes, value-reference layout and tables."""
    states, inputs = lay.by_kind("state"), lay.by_kind("input")
    outputs, params = lay.by_kind("output"), lay.by_kind("parameter")
    sz = {k: max(getattr(f, f"sz_{k}")() for f in funcs) for k in ("arg", "res", "iw", "w")}
    h = f"""/* Generated by fmu.export from the '{model.params.name}' model: do not edit. */
#ifndef HTAUV_MODEL_CONFIG_H
#define HTAUV_MODEL_CONFIG_H

#define MODEL_IDENTIFIER_STRING {_c_string(lay.model_identifier)}
#define INSTANTIATION_TOKEN {_c_string(token)}
#define HAS_MODEL_EXCHANGE {int(interface in ("me", "both"))}
#define HAS_CO_SIMULATION {int(interface in ("cs", "both"))}
#define FIXED_STEP_SIZE {_c_double(step_size)}

#define NX {model.nx}
#define NU {model.nu}
#define NY {model.ny}
#define NP {model.n_params}
#define NYC {len(outputs)}

#define MODEL_SZ_ARG {max(sz["arg"], 1)}
#define MODEL_SZ_RES {max(sz["res"], 1)}
#define MODEL_SZ_IW {max(sz["iw"], 1)}
#define MODEL_SZ_W {max(sz["w"], 1)}

/* value references */
#define VR_TIME 0u
#define VR_STATE0 1u
#define VR_DERIVATIVE0 (VR_STATE0 + NX)
#define VR_INPUT0 (VR_DERIVATIVE0 + NX)
#define VR_OUTPUT0 (VR_INPUT0 + NU)
#define VR_PARAMETER0 (VR_OUTPUT0 + NYC)
#define VR_COUNT (VR_PARAMETER0 + NP)

extern const double STATE_START[];
extern const double INPUT_START[];
extern const double PARAMETER_START[];
extern const double PARAMETER_MIN[];
extern const double PARAMETER_MAX[];
extern const int PARAMETER_MIN_OPEN[];
extern const int PARAMETER_TUNABLE[];
extern const int OUTPUT_ROW[];       /* row in the outputs of h of each calculated output */
extern const int STATE_OUTPUT_ROW[]; /* row in the outputs of h of each state, -1 if it is not an output */
extern const char *const STATE_NAMES[];
extern const char *const OUTPUT_NAMES[];
extern const char *const PARAMETER_NAMES[];

#endif /* HTAUV_MODEL_CONFIG_H */
"""
    c = "/* Generated by fmu.export: do not edit. */\n#include <math.h>\n#include \"model_config.h\"\n\n"
    c += _c_array("double", "STATE_START", [v.start for v in states], _c_double)
    c += _c_array("double", "INPUT_START", [v.start for v in inputs], _c_double)
    c += _c_array("double", "PARAMETER_START", [v.start for v in params], _c_double)
    c += _c_array("double", "PARAMETER_MIN", [v.minimum for v in params], _c_double)
    c += _c_array("double", "PARAMETER_MAX", [v.maximum for v in params], _c_double)
    c += _c_array("int", "PARAMETER_MIN_OPEN", [int(v.min_open) for v in params])
    c += _c_array("int", "PARAMETER_TUNABLE", [int(v.variability == "tunable") for v in params])
    c += _c_array("int", "OUTPUT_ROW", list(lay.output_rows))
    c += _c_array("int", "STATE_OUTPUT_ROW", list(lay.state_output_rows))
    c += _c_array("char *const", "STATE_NAMES", [v.name for v in states], _c_string)
    c += _c_array("char *const", "OUTPUT_NAMES", [v.name for v in outputs], _c_string)
    c += _c_array("char *const", "PARAMETER_NAMES", [v.name for v in params], _c_string)
    return h, c


# -------------------------------------------------------------------------------------------- compiling
def find_compiler(compiler: Optional[str] = None) -> str:
    """Path of the C compiler: ``compiler``, else ``$CC``, else the first of cc, gcc, clang on PATH.

    Raises
    ------
    FMUError
        If no C compiler is found.
    """
    candidates = [compiler] if compiler else ([os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"])
    for name in candidates:
        path = shutil.which(name)
        if path:
            return path
    raise FMUError(f"no C compiler found (looked for {', '.join(candidates)} on PATH); install one "
                   "(e.g. 'apt-get install gcc'), name one (compiler=..., or --cc on the command line) or set CC")


def c_source_dir() -> Path:
    """Directory of the hand-written FMI layer (``fmu/c``)."""
    return Path(__file__).resolve().parent / "c"


def fmi_header_dir() -> Path:
    """Directory of the FMI 2.0 and 3.0 headers shipped with FMPy."""
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi3Functions.h").is_file():
        raise FMUError(f"the FMI headers were not found in the FMPy package (expected {path})")
    return path


def binary_dir(fmi_version: int) -> str:
    """Platform folder under ``binaries/`` (``linux64`` in FMI 2.0, ``x86_64-linux`` in FMI 3.0)."""
    import fmpy

    return fmpy.platform if fmi_version == 2 else fmpy.platform_tuple


def compile_binary(source_dir: Path, sources: Sequence[str], output: Path, compiler: Optional[str] = None) -> None:
    """Compile the FMU's shared library with warnings as errors.

    Each source is compiled with :data:`CFLAGS`; the CasADi-generated file additionally with
    :data:`GENERATED_CFLAGS` (its functions keep CasADi's uniform signature, whose work arguments
    are unused in pure-SX functions).

    Raises
    ------
    FMUError
        If no compiler is found or compilation fails (the message carries the compiler's output).
    """
    cc = find_compiler(compiler)
    output.parent.mkdir(parents=True, exist_ok=True)
    objects = []
    with tempfile.TemporaryDirectory(prefix="htauv_obj_") as tmp:
        for name in sources:
            obj = Path(tmp) / (Path(name).stem + ".o")
            extra = GENERATED_CFLAGS if name == "model_casadi.c" else ()
            _run([cc, *CFLAGS, *extra, "-c", f"-I{source_dir}", "-DCASADI_SYMBOL_EXPORT=", "-o", str(obj),
                  str(source_dir / name)])
            objects.append(str(obj))
        _run([cc, "-shared", "-o", str(output), *objects, "-lm"])


def _run(cmd: list[str]) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FMUError(f"compiling the FMU failed (exit {proc.returncode}): {' '.join(cmd)}\n{proc.stderr.strip()}")


# ------------------------------------------------------------------------------------------------- build
def _token(model: GliderModel, lay: FMULayout, fmi_version: int, interface: str, step_size: float) -> str:
    digest = hashlib.sha256()
    digest.update(repr((lay.model_identifier, fmi_version, interface, step_size, model.hydrodynamics,
                        [(v.name, v.vr, v.causality, v.variability, v.start) for v in lay.variables])).encode())
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"


def _check_options(fmi_version: int, interface: str, step_size: float) -> None:
    if fmi_version not in FMI_VERSIONS:
        raise ParameterError(f"The 'fmi_version' must be 2 or 3. Got {fmi_version!r} instead.")
    if interface not in INTERFACES:
        raise ParameterError(f"The 'interface' must be one of {', '.join(INTERFACES)}. Got {interface!r} instead.")
    if not (isinstance(step_size, (int, float)) and math.isfinite(step_size) and step_size > 0):
        raise ParameterError(f"The 'step_size' must be a positive number of seconds. Got {step_size!r} instead.")


def build_fmu(model: GliderModel, path: Union[str, Path], *, fmi_version: int = 2, interface: str = "both",
              step_size: float = DEFAULT_STEP_SIZE, x0: Optional[Sequence[float]] = None,
              u0: Optional[Sequence[float]] = None, tunable: Optional[Iterable[str]] = None,
              model_identifier: Optional[str] = None, compiler: Optional[str] = None) -> Path:
    """Generate, compile and package the FMU of a model.

    Parameters
    ----------
    model : GliderModel
    path : str or Path
        The ``.fmu`` file to write (its folder is created).
    fmi_version : {2, 3}
    interface : {"cs", "me", "both"}
        Co-Simulation, Model Exchange, or both in one FMU.
    step_size : float
        Fixed internal RK4 step of Co-Simulation (s); a communication step that is not a multiple of it
        ends with one shorter step.
    x0, u0 : array_like, optional
        Start values of the states (nx,) and inputs (nu,), SI units; default :func:`default_start`.
    tunable : iterable of str, optional
        Parameters that may change after initialisation; default :func:`is_tunable`.
    model_identifier : str, optional
        C identifier (file name of the binary); default the parameter set's name.
    compiler : str, optional
        C compiler; default ``$CC`` or cc/gcc/clang on PATH.

    Returns
    -------
    Path
        The written FMU.

    Raises
    ------
    ParameterError
        For bad options.
    FMUError
        If no C compiler is found or compilation fails.
    """
    _check_options(fmi_version, interface, step_size)
    find_compiler(compiler)
    path = Path(path)
    if path.suffix != ".fmu":
        raise ParameterError(f"The output file must end in '.fmu'. Got {str(path)!r} instead.")
    lay = layout(model, x0=x0, u0=u0, tunable=tunable, model_identifier=model_identifier)
    token = _token(model, lay, fmi_version, interface, float(step_size))
    funcs = casadi_functions(model)
    sources = [*COMPILED_SOURCES, FMI_SOURCES[fmi_version]]

    with tempfile.TemporaryDirectory(prefix="htauv_fmu_") as tmp:
        root = Path(tmp)
        src = root / "sources"
        src.mkdir()
        for name in HAND_WRITTEN_SOURCES + (FMI_SOURCES[fmi_version],):
            shutil.copyfile(c_source_dir() / name, src / name)
        for name in FMI_HEADERS[fmi_version]:
            shutil.copyfile(fmi_header_dir() / name, src / name)
        header, body = model_config(model, lay, funcs, interface=interface, step_size=float(step_size), token=token)
        (src / "model_config.h").write_text(header)
        (src / "model_config.c").write_text(body)
        gen = ca.CodeGenerator("model_casadi.c", {"with_header": True, "casadi_real": "double",
                                                  "casadi_int": "long long int"})
        for f in funcs:
            gen.add(f)
        gen.generate(str(src) + os.sep)
        (src / "buildDescription.xml").write_bytes(build_description(lay, sources))
        library = root / "binaries" / binary_dir(fmi_version) / (lay.model_identifier + _library_suffix())
        compile_binary(src, sources, library, compiler)
        (root / "modelDescription.xml").write_bytes(
            model_description(model, lay, fmi_version=fmi_version, interface=interface, step_size=float(step_size),
                              token=token, sources=sources))
        path.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
            for file in sorted(root.rglob("*")):
                if file.is_file():
                    zf.write(file, file.relative_to(root).as_posix())
    return path


def _library_suffix() -> str:
    import fmpy

    return fmpy.sharedLibraryExtension
