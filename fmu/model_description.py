"""``modelDescription.xml`` and ``sources/buildDescription.xml`` of a model's FMU (FMI 2.0 and 3.0).

Both are written from the :class:`~fmu.layout.FMULayout` of the model; the model structure (which
derivative and output depends on which state and input) comes from the sparsity of CasADi's
Jacobians of ``f`` and ``h``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from datetime import datetime, timezone

import casadi as ca

from fmu.layout import FMULayout, parse_unit
from plant.model import GliderModel

DEFAULT_COMMUNICATION_STEP = 0.5
"""Communication step (s) proposed in the DefaultExperiment."""

DEFAULT_STOP_TIME = 600.0
"""Stop time (s) proposed in the DefaultExperiment."""


def _fmt(value: float) -> str:
    return repr(float(value))


def _xml_bytes(root: ET.Element) -> bytes:
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"


def _dependencies(model: GliderModel) -> tuple[list[list[int]], list[list[int]]]:
    """Structural dependencies of each derivative and each output row of ``h`` on ``(x, u)``.

    Returns
    -------
    derivatives, outputs : list of list of int
        For each row of ``f`` (nx rows) and of ``h`` (ny rows), the sorted column indices into
        ``vertcat(x, u)`` (0 .. nx + nu - 1) it depends on.
    """
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", model.n_params)
    xu = ca.vertcat(x, u)
    deps = []
    for expr in (model.f(x, u, p), model.h(x, u, p)):
        rows, cols = ca.jacobian(expr, xu).sparsity().get_triplet()
        lists: list[list[int]] = [[] for _ in range(expr.numel())]
        for r, c in zip(rows, cols):
            lists[r].append(c)
        deps.append([sorted(set(d)) for d in lists])
    return deps[0], deps[1]


def _source_files(parent: ET.Element, sources: Sequence[str]) -> None:
    el = ET.SubElement(parent, "SourceFiles")
    for name in sources:
        ET.SubElement(el, "File", {"name": name})


def _interfaces(root: ET.Element, lay: FMULayout, fmi3: bool, interface: str, step_size: float,
                sources: Sequence[str]) -> None:
    """The ModelExchange and/or CoSimulation elements with their capability flags."""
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


def _unit_definitions(root: ET.Element, lay: FMULayout) -> None:
    units = ET.SubElement(root, "UnitDefinitions")
    for name in sorted({v.unit for v in lay.variables if v.unit}):
        unit = ET.SubElement(units, "Unit", {"name": name})
        exps = parse_unit(name)
        if exps:
            ET.SubElement(unit, "BaseUnit", {k: str(e) for k, e in exps.items()})


def _model_variables(root: ET.Element, lay: FMULayout, fmi3: bool) -> dict[int, int]:
    """The ModelVariables element; returns ``{value reference: 1-based position}`` (FMI 2.0 indices)."""
    variables = ET.SubElement(root, "ModelVariables")
    index = {v.vr: pos for pos, v in enumerate(lay.variables, start=1)}
    state_vr = [v.vr for v in lay.by_kind("state")]
    for v in lay.variables:
        attrs = {"name": v.name, "valueReference": str(v.vr), "description": v.description,
                 "causality": v.causality, "variability": v.variability}
        if v.kind in ("state", "parameter"):
            attrs["initial"] = "exact"
        elif v.kind in ("output", "derivative"):
            attrs["initial"] = "calculated"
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
            of = state_vr[v.index]
            typed["derivative"] = str(of if fmi3 else index[of])
        if fmi3:
            ET.SubElement(variables, "Float64", {**attrs, **typed})
        else:
            sv = ET.SubElement(variables, "ScalarVariable", attrs)
            ET.SubElement(sv, "Real", typed)
    return index


def _model_structure(root: ET.Element, model: GliderModel, lay: FMULayout, fmi3: bool,
                     index: dict[int, int]) -> None:
    """Outputs, derivatives and initial unknowns with their dependencies on the states and inputs."""
    der_deps, out_deps = _dependencies(model)
    known_vr = [v.vr for v in lay.by_kind("state")] + [v.vr for v in lay.by_kind("input")]

    def ident(vr: int) -> str:
        return str(vr if fmi3 else index[vr])

    def dep_list(cols: list[int]) -> str:
        return " ".join(ident(known_vr[c]) for c in cols)

    outputs = [(v, out_deps[lay.state_output_rows[v.index]] if v.kind == "state" else out_deps[v.index])
               for v in lay.variables if v.causality == "output"]
    derivatives = [(v, der_deps[v.index]) for v in lay.by_kind("derivative")]
    initial = [v for v in lay.variables if v.kind in ("derivative", "output")]
    structure = ET.SubElement(root, "ModelStructure")
    ref = "valueReference" if fmi3 else "index"
    if fmi3:
        groups = {"Output": outputs, "ContinuousStateDerivative": derivatives}
        for tag, items in groups.items():
            for v, deps in items:
                ET.SubElement(structure, tag, {ref: ident(v.vr), "dependencies": dep_list(deps)})
        for v in initial:
            ET.SubElement(structure, "InitialUnknown", {ref: ident(v.vr)})
    else:
        for tag, items in (("Outputs", outputs), ("Derivatives", derivatives)):
            el = ET.SubElement(structure, tag)
            for v, deps in items:
                ET.SubElement(el, "Unknown", {ref: ident(v.vr), "dependencies": dep_list(deps)})
        el = ET.SubElement(structure, "InitialUnknowns")
        for v in initial:
            ET.SubElement(el, "Unknown", {ref: ident(v.vr)})


def model_description(model: GliderModel, lay: FMULayout, *, fmi_version: int, interface: str, step_size: float,
                      token: str, sources: Sequence[str], stop_time: float = DEFAULT_STOP_TIME,
                      communication_step: float = DEFAULT_COMMUNICATION_STEP) -> bytes:
    """``modelDescription.xml`` of the FMU as UTF-8 bytes.

    Parameters
    ----------
    model, lay
        The model and its :func:`~fmu.layout.layout`.
    fmi_version : {2, 3}
    interface : {"cs", "me", "both"}
    step_size : float
        Fixed internal step of the Co-Simulation solver (s).
    token : str
        GUID (FMI 2.0) or instantiation token (FMI 3.0).
    sources : sequence of str
        Names of the C files compiled into the binary (listed under SourceFiles in FMI 2.0).
    stop_time, communication_step : float
        Stop time and communication step (s) proposed in the DefaultExperiment.
    """
    fmi3 = fmi_version == 3
    root = ET.Element("fmiModelDescription")
    root.set("fmiVersion", "3.0" if fmi3 else "2.0")
    root.set("modelName", f"{lay.model_identifier}")
    root.set("instantiationToken" if fmi3 else "guid", token)
    root.set("description", f"Vertical-plane glide model of the '{model.params.name}' vehicle "
                            f"({model.nx} states, {model.nu} inputs), generated from the CasADi model")
    casadi_version = ca.__version__  # type: ignore[attr-defined]  # casadi's stubs omit __version__
    root.set("generationTool", f"htauv fmu.export (CasADi {casadi_version})")
    root.set("generationDateAndTime", datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))
    root.set("variableNamingConvention", "structured")
    if not fmi3:
        root.set("numberOfEventIndicators", "0")
    _interfaces(root, lay, fmi3, interface, step_size, sources)
    _unit_definitions(root, lay)

    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", {"name": "logStatusError", "description": "failed calls, with the values"})
    ET.SubElement(cats, "Category", {"name": "logCalls", "description": "every call (with debug logging on)"})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": _fmt(stop_time), "tolerance": "1e-08",
                                              "stepSize": _fmt(communication_step)})
    solver = {"method": "rk4", "fixedInternalStepSize": _fmt(step_size)}
    if not fmi3:  # FMI 2.0 has no attribute for it: a vendor annotation before the variables
        tool = ET.SubElement(ET.SubElement(root, "VendorAnnotations"), "Tool", {"name": "htauv"})
        ET.SubElement(tool, "CoSimulationSolver", solver)

    index = _model_variables(root, lay, fmi3)
    _model_structure(root, model, lay, fmi3, index)
    if fmi3:  # FMI 3.0: annotations come last
        tool = ET.SubElement(ET.SubElement(root, "Annotations"), "Annotation", {"type": "htauv"})
        ET.SubElement(tool, "CoSimulationSolver", solver)
    return _xml_bytes(root)


def build_description(lay: FMULayout, sources: Sequence[str]) -> bytes:
    """``sources/buildDescription.xml`` (the FMI 3.0 format, also read for FMI 2.0 FMUs)."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": lay.model_identifier})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in sources:
        ET.SubElement(files, "SourceFile", {"name": name})
    ET.SubElement(files, "PreprocessorDefinition", {"name": "CASADI_SYMBOL_EXPORT", "value": ""})
    ET.SubElement(config, "Library", {"name": "m"})
    return _xml_bytes(root)
