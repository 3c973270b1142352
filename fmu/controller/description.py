"""``modelDescription.xml``, ``buildDescription.xml`` and ``block_config.h`` / ``.c`` of the controller FMU.

All three are written from the :class:`~fmu.controller.layout.BlockLayout`, so the XML and the C tables
the FMI layer reads cannot disagree.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from datetime import datetime, timezone

from fmu.codegen import _c_array, _c_double, _c_string
from fmu.controller.core import CoreDescription
from fmu.controller.layout import KINDS, BlockLayout, BlockVariable


def _fmt(value: float) -> str:
    return repr(float(value))


def _xml(root: ET.Element) -> bytes:
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"


def baked_text(core: CoreDescription) -> str:
    """The description text's list of what the export baked in."""
    return "; ".join(core.settings_text)


def mpc_description(core: CoreDescription, vehicle: str) -> str:
    """The controller FMU's description text: what it is, and every setting baked into it."""
    return (f"Pitch MPC of the '{vehicle}' vehicle, sampled every {core.sample_time:g} s (communication step = "
            f"sample time). Baked at export, not settable: {baked_text(core)}")


def model_description(lay: BlockLayout, *, fmi_version: int, token: str, sources: Sequence[str], stop_time: float,
                      sample_time: float, description: str) -> bytes:
    """``modelDescription.xml`` (FMI 2.0 or 3.0 Co-Simulation) of a block as UTF-8 bytes."""
    fmi3 = fmi_version == 3
    root = ET.Element("fmiModelDescription")
    root.set("fmiVersion", "3.0" if fmi3 else "2.0")
    root.set("modelName", lay.model_identifier)
    root.set("instantiationToken" if fmi3 else "guid", token)
    root.set("description", description)
    root.set("generationTool", "htauv fmu.controller")
    root.set("generationDateAndTime", datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))
    root.set("variableNamingConvention", "structured")
    if not fmi3:
        root.set("numberOfEventIndicators", "0")
    cs = ET.SubElement(root, "CoSimulation", {"modelIdentifier": lay.model_identifier,
                                              "canHandleVariableCommunicationStepSize": "false",
                                              "canGetAndSetFMUState" if fmi3 else "canGetAndSetFMUstate": "false",
                                              "canSerializeFMUState" if fmi3 else "canSerializeFMUstate": "false"})
    if fmi3:
        cs.set("fixedInternalStepSize", _fmt(sample_time))
    else:
        cs.set("canNotUseMemoryManagementFunctions", "true")
        files = ET.SubElement(cs, "SourceFiles")
        for name in sources:
            ET.SubElement(files, "File", {"name": name})
    units = sorted({v.unit for v in lay.variables if v.unit})
    if units:
        el = ET.SubElement(root, "UnitDefinitions")
        for name in units:
            ET.SubElement(el, "Unit", {"name": name})
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", {"name": "logStatusError", "description": "failed calls and refusals"})
    ET.SubElement(cats, "Category", {"name": "logCalls", "description": "every call (with debug logging on)"})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": _fmt(stop_time),
                                              "stepSize": _fmt(sample_time)})
    variables = ET.SubElement(root, "ModelVariables")
    for v in lay.variables:
        _variable(variables, v, fmi3)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in lay.variables if v.causality == "output"]
    ref = "valueReference" if fmi3 else "index"

    def ident(v: BlockVariable) -> str:  # FMI 2.0 counts variables from 1
        return str(v.vr if fmi3 else v.vr + 1)

    if fmi3:
        for v in outputs:
            ET.SubElement(structure, "Output", {ref: ident(v), "dependencies": ""})
        for v in outputs:
            ET.SubElement(structure, "InitialUnknown", {ref: ident(v), "dependencies": ""})
    else:
        el = ET.SubElement(structure, "Outputs")
        for v in outputs:
            ET.SubElement(el, "Unknown", {ref: ident(v), "dependencies": ""})
        el = ET.SubElement(structure, "InitialUnknowns")
        for v in outputs:
            ET.SubElement(el, "Unknown", {ref: ident(v), "dependencies": ""})
    return _xml(root)


def _variable(parent: ET.Element, v: BlockVariable, fmi3: bool) -> None:
    attrs = {"name": v.name, "valueReference": str(v.vr), "description": v.description,
             "causality": v.causality, "variability": v.variability}
    if v.kind == "const":
        attrs["initial"] = "exact"
    elif v.causality == "output":
        attrs["initial"] = "calculated"
    typed = {}
    if v.unit and v.is_real:
        typed["unit"] = v.unit
    if v.start is not None:
        typed["start"] = _fmt(v.start) if v.is_real else str(int(v.start))
    if fmi3:
        ET.SubElement(parent, "Float64" if v.is_real else "Int32", {**attrs, **typed})
    else:
        sv = ET.SubElement(parent, "ScalarVariable", attrs)
        ET.SubElement(sv, "Real" if v.is_real else "Integer", typed)


def build_description(lay: BlockLayout, sources: Sequence[str], include_dirs: Sequence[str]) -> bytes:
    """``sources/buildDescription.xml`` (the FMI 3.0 format, also read for FMI 2.0 FMUs)."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": lay.model_identifier})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in sources:
        ET.SubElement(files, "SourceFile", {"name": name})
    for folder in include_dirs:
        ET.SubElement(files, "IncludeDirectory", {"name": folder})
    ET.SubElement(config, "Library", {"name": "m"})
    return _xml(root)


def block_config(lay: BlockLayout, token: str, *, sample_time: float, include: str = "") -> tuple[str, str]:
    """Texts of ``block_config.h`` and ``block_config.c``: the value-reference layout and the tables
    (``include``: a header the model's sizes come from)."""
    first = {kind: lay.first(kind) for kind in KINDS}
    count = len(lay.variables)
    n = {kind: len(lay.by_kind(kind)) for kind in KINDS}
    int_inputs = [v.name for v in lay.by_kind("int_in")]
    reset = int_inputs.index("reset") if "reset" in int_inputs else -1
    required = [v.name for v in lay.by_kind("real_in") if v.required]
    h = f"""/* Generated by fmu.controller: do not edit. */
#ifndef HTAUV_BLOCK_CONFIG_H
#define HTAUV_BLOCK_CONFIG_H

{f'#include "{include}"' if include else ""}

#define MODEL_IDENTIFIER_STRING {_c_string(lay.model_identifier)}
#define INSTANTIATION_TOKEN {_c_string(token)}
#define SAMPLE_TIME {_c_double(sample_time)}

#define N_REAL_IN {n["real_in"]}
#define N_INT_IN {n["int_in"]}
#define N_REAL_OUT {n["real_out"]}
#define N_INT_OUT {n["int_out"]}
#define N_CONST {n["const"]}
#define RESET_INPUT {reset}
#define REQUIRED_NAMES {_c_string(", ".join(required))}

/* value references: the first of each kind; each kind's range ends where the next one starts */
#define VR_TIME 0u
#define VR_REAL_IN0 {first["real_in"]}u
#define VR_INT_IN0 {first["int_in"]}u
#define VR_REAL_OUT0 {first["real_out"]}u
#define VR_INT_OUT0 {first["int_out"]}u
#define VR_CONST0 {first["const"]}u
#define VR_COUNT {count}u

extern const double REAL_IN_START[];
extern const int INT_IN_START[];
extern const int REAL_IN_REQUIRED[];
extern const double CONST_VALUES[];
extern const char *const REAL_IN_NAMES[];
extern const char *const INT_IN_NAMES[];
extern const char *const REAL_OUT_NAMES[];
extern const char *const INT_OUT_NAMES[];
extern const char *const CONST_NAMES[];

#endif /* HTAUV_BLOCK_CONFIG_H */
"""
    c = "/* Generated by fmu.controller: do not edit. */\n#include \"block_config.h\"\n\n"
    c += _c_array("double", "REAL_IN_START", [v.start for v in lay.by_kind("real_in")], _c_double)
    c += _c_array("int", "INT_IN_START", [int(v.start or 0) for v in lay.by_kind("int_in")])
    c += _c_array("int", "REAL_IN_REQUIRED", [int(v.required) for v in lay.by_kind("real_in")])
    c += _c_array("double", "CONST_VALUES", [v.start for v in lay.by_kind("const")], _c_double)
    for kind, name in (("real_in", "REAL_IN_NAMES"), ("int_in", "INT_IN_NAMES"), ("real_out", "REAL_OUT_NAMES"),
                       ("int_out", "INT_OUT_NAMES"), ("const", "CONST_NAMES")):
        c += _c_array("char *const", name, [v.name for v in lay.by_kind(kind)], _c_string)
    return h, c
