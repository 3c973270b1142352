"""SSP 1.0 archives of co-simulation loops: FMUs connected name to name, start values in a parameter set.

:func:`write_ssp` writes a ``.ssp`` archive (a zip) that both standard masters installed with the test
dependencies load as it is:

* ``SystemStructure.ssd``: the system, one ``Component`` per FMU (``resources/<name>.fmu``) with its inputs
  and outputs as connectors, the connections, and a ``DefaultExperiment`` (start and stop time) whose
  ``com.opensimulationplatform`` annotation carries the master's fixed communication step (libcosim reads
  it; ``ecos simulate`` takes it from its ``--stepSize`` flag, see :func:`ecos_command`);
* ``resources/<name>.ssv``: each component's start values as one parameter set, named
  :data:`PARAMETER_SET` in every file (ecos merges the components' sets by name and applies it with
  ``--parameterSet``; libcosim applies a component's first set).

Both masters read the XML by its literal prefixes (``ssd:``, ``ssc:``, ``ssv:``), so the files use exactly
those prefixes for the SSP 1.0 namespaces.

:func:`loop_connections` connects a plant FMU and a controller FMU by name: every controller output that
is a plant input, every plant output that is a controller input. A controller input the plant does not
provide (a measured signal of another vehicle) is refused here, when the loop is built from the two model
descriptions.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from fmu.errors import FMUError
from plant.errors import ParameterError
from plant.files import atomic_file, check_writable_folder

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"

PARAMETER_SET = "start"
"""Name of the parameter set of start values in every component's ``.ssv`` file."""

_TYPES = {"Real": "Real", "Float64": "Real", "Integer": "Integer", "Int32": "Integer", "Boolean": "Boolean"}
"""SSP connector/parameter type of each FMI 2.0 / 3.0 variable type the archives carry."""


@dataclass(frozen=True)
class FmuVariables:
    """The variables of an FMU that a loop connects or starts, read from its model description.

    Attributes
    ----------
    path : Path
    inputs, outputs : dict of str to str
        SSP type (``"Real"``, ``"Integer"``, ``"Boolean"``) of each input and output, in the model
        description's order.
    settable : dict of str to str
        SSP type of every variable a start value may be given (inputs, parameters, variables with
        ``initial="exact"``).
    step_size : float or None
        The communication step its DefaultExperiment proposes (s).
    """

    path: Path
    inputs: dict[str, str]
    outputs: dict[str, str]
    settable: dict[str, str]
    step_size: float | None


def fmu_variables(path: str | Path) -> FmuVariables:
    """The connectable and settable variables of an FMU (FMI 2.0 or 3.0).

    Raises
    ------
    FMUError
        If the file does not exist or is no readable FMU.
    """
    from fmpy import read_model_description

    path = Path(path)
    if not path.is_file():
        raise FMUError(f"FMU file '{path}' does not exist")
    try:
        md = read_model_description(str(path))
    except Exception as exc:  # noqa: BLE001 (fmpy raises plain Exception/ValidationError for bad archives)
        first = next((line.strip() for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
        raise FMUError(f"'{path}' is not a readable FMU: {first}") from None
    inputs: dict[str, str] = {}
    outputs: dict[str, str] = {}
    settable: dict[str, str] = {}
    for v in md.modelVariables:
        kind = _TYPES.get(v.type)
        if kind is None:
            continue
        if v.causality == "input":
            inputs[v.name] = kind
        elif v.causality == "output":
            outputs[v.name] = kind
        if v.causality in ("input", "parameter") or v.initial == "exact":
            settable[v.name] = kind
    step = md.defaultExperiment.stepSize if md.defaultExperiment is not None else None
    return FmuVariables(path, inputs, outputs, settable, None if step is None else float(step))


@dataclass(frozen=True)
class Component:
    """One FMU of a loop: its element name, the file and its start values by variable name (SI units)."""

    name: str
    fmu: Path
    start: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    """An output of one component to an input of another, by element and variable name."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str


def loop_connections(plant: FmuVariables, controller: FmuVariables, *, plant_name: str = "plant",
                     controller_name: str = "controller", required: Sequence[str] = ()) -> list[Connection]:
    """The connections of a plant and a controller FMU, name to name, both directions.

    Parameters
    ----------
    plant, controller : FmuVariables
    plant_name, controller_name : str
        Their element names in the system.
    required : sequence of str, optional
        Controller inputs the plant must provide (its measured signals); default every controller input
        that is not a plant output is left unconnected (a mode or set point the parameter set gives).

    Raises
    ------
    FMUError
        If a required input is no output of the plant (the controller was built for another vehicle), if
        no plant input is driven by the controller, or if a connected pair's types differ.
    """
    missing = [n for n in required if n not in plant.outputs]
    if missing:
        raise FMUError(f"the controller FMU '{controller.path.name}' measures {', '.join(missing)}, which the plant "
                       f"FMU '{plant.path.name}' does not provide (its outputs: {', '.join(plant.outputs)}); "
                       "build the controller for this plant's parameter set")
    out = []
    for name, kind in controller.outputs.items():
        if name in plant.inputs:
            _check_types(name, kind, plant.inputs[name])
            out.append(Connection(controller_name, name, plant_name, name))
    if not out:
        raise FMUError(f"no output of the controller FMU '{controller.path.name}' is an input of the plant FMU "
                       f"'{plant.path.name}' (expected {', '.join(plant.inputs)})")
    for name, kind in plant.outputs.items():
        if name in controller.inputs:
            _check_types(name, kind, controller.inputs[name])
            out.append(Connection(plant_name, name, controller_name, name))
    return out


def _check_types(name: str, a: str, b: str) -> None:
    if a != b:
        raise FMUError(f"'{name}' is {a} on one side and {b} on the other; a connection needs one type")


def _check_step(step_size: float, start_time: float, stop_time: float) -> None:
    if isinstance(step_size, bool) or not (isinstance(step_size, (int, float)) and math.isfinite(step_size)
                                           and step_size > 0):
        raise ParameterError(f"The 'step_size' must be a positive number of seconds. Got {step_size!r} instead.")
    if not (math.isfinite(start_time) and math.isfinite(stop_time) and stop_time > start_time):
        raise ParameterError(f"The 'stop_time' must be a finite time after the start time ({start_time!r} s). "
                             f"Got {stop_time!r} instead.")


def _xml(root: ET.Element) -> bytes:
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"


def _value(kind: str, value: float) -> str:
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Integer":
        return str(int(value))
    return repr(float(value))


def parameter_set(component: str, start: Mapping[str, float], types: Mapping[str, str]) -> bytes:
    """A component's ``.ssv`` file: its start values as the parameter set :data:`PARAMETER_SET`."""
    root = ET.Element("ssv:ParameterSet", {"xmlns:ssv": SSV_NS, "xmlns:ssc": SSC_NS, "version": "1.0",
                                           "name": PARAMETER_SET,
                                           "description": f"start values of the component '{component}'"})
    params = ET.SubElement(root, "ssv:Parameters")
    for name, value in start.items():
        kind = types[name]
        p = ET.SubElement(params, "ssv:Parameter", {"name": name})
        ET.SubElement(p, f"ssv:{kind}", {"value": _value(kind, value)})
    return _xml(root)


def system_structure(name: str, components: Sequence[tuple[Component, FmuVariables]],
                     connections: Sequence[Connection], *, step_size: float, start_time: float,
                     stop_time: float) -> bytes:
    """``SystemStructure.ssd`` of the loop (SSP 1.0)."""
    root = ET.Element("ssd:SystemStructureDescription",
                      {"xmlns:ssd": SSD_NS, "xmlns:ssc": SSC_NS, "xmlns:ssv": SSV_NS, "xmlns:osp": OSP_NS,
                       "version": "1.0", "name": name, "generationTool": "htauv fmu.ssp"})
    system = ET.SubElement(root, "ssd:System", {"name": name})
    elements = ET.SubElement(system, "ssd:Elements")
    for comp, variables in components:
        el = ET.SubElement(elements, "ssd:Component", {"name": comp.name, "source": f"resources/{comp.name}.fmu",
                                                        "type": "application/x-fmu-sharedlibrary"})
        connectors = ET.SubElement(el, "ssd:Connectors")
        for kind, group in (("input", variables.inputs), ("output", variables.outputs)):
            for var, typ in group.items():
                connector = ET.SubElement(connectors, "ssd:Connector", {"name": var, "kind": kind})
                ET.SubElement(connector, f"ssc:{typ}")
        if comp.start:
            bindings = ET.SubElement(el, "ssd:ParameterBindings")
            ET.SubElement(bindings, "ssd:ParameterBinding", {"source": f"resources/{comp.name}.ssv"})
    links = ET.SubElement(system, "ssd:Connections")
    for c in connections:
        ET.SubElement(links, "ssd:Connection", {"startElement": c.start_element, "startConnector": c.start_connector,
                                                "endElement": c.end_element, "endConnector": c.end_connector})
    experiment = ET.SubElement(root, "ssd:DefaultExperiment", {"startTime": repr(float(start_time)),
                                                              "stopTime": repr(float(stop_time))})
    annotation = ET.SubElement(ET.SubElement(experiment, "ssd:Annotations"), "ssc:Annotation",
                               {"type": "com.opensimulationplatform"})
    ET.SubElement(ET.SubElement(annotation, "osp:Algorithm"), "osp:FixedStepAlgorithm",
                  {"baseStepSize": repr(float(step_size))})
    return _xml(root)


def write_ssp(path: str | Path, components: Sequence[Component], connections: Sequence[Connection], *,
              step_size: float, stop_time: float, start_time: float = 0.0, name: str = "loop") -> Path:
    """Write an SSP 1.0 archive of FMUs, their connections and their start values.

    Parameters
    ----------
    path : str or Path
        The ``.ssp`` file to write (its folder must exist and be writable).
    components : sequence of Component
        The FMUs; each component's start values become its ``resources/<name>.ssv``.
    connections : sequence of Connection
        Output-to-input connections by element and variable name (e.g. :func:`loop_connections`).
    step_size : float
        The master's fixed communication step (s).
    stop_time, start_time : float
        The DefaultExperiment's span (s).
    name : str
        The system's name.

    Returns
    -------
    Path
        The written archive.

    Raises
    ------
    ParameterError
        For a bad file name, step or span, or a start value of a variable the FMU cannot take one for.
    FMUError
        For an unreadable FMU, a repeated component name, or a connection naming an unknown element or
        variable.
    """
    path = Path(path)
    if path.suffix != ".ssp":
        raise ParameterError(f"The SSP file must end in '.ssp'. Got {str(path)!r} instead.")
    check_writable_folder(path.parent, "the SSP file's folder")
    _check_step(step_size, start_time, stop_time)
    names = [c.name for c in components]
    if len(set(names)) != len(names):
        raise FMUError(f"component names must be unique; got {', '.join(names)}")
    described = [(c, fmu_variables(c.fmu)) for c in components]
    by_name = {c.name: v for c, v in described}
    for comp, variables in described:
        unknown = [n for n in comp.start if n not in variables.settable]
        if unknown:
            raise ParameterError(f"the start value of '{comp.name}.{unknown[0]}' names no variable of "
                                 f"'{comp.fmu.name}' that takes one; expected one of: {', '.join(variables.settable)}")
        bad = [n for n, v in comp.start.items() if not math.isfinite(float(v))]
        if bad:
            raise ParameterError(f"the start value of '{comp.name}.{bad[0]}' must be finite. "
                                 f"Got {comp.start[bad[0]]!r} instead.")
    for c in connections:
        for element, var, group in ((c.start_element, c.start_connector, "outputs"),
                                    (c.end_element, c.end_connector, "inputs")):
            if element not in by_name:
                raise FMUError(f"the connection {c.start_element}.{c.start_connector} -> {c.end_element}."
                               f"{c.end_connector} names no component '{element}'; expected one of: {', '.join(names)}")
            if var not in getattr(by_name[element], group):
                raise FMUError(f"the connection {c.start_element}.{c.start_connector} -> {c.end_element}."
                               f"{c.end_connector}: '{var}' is none of the {group} of '{element}'")
    with atomic_file(path, "wb") as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", system_structure(name, described, connections, step_size=step_size,
                                                            start_time=start_time, stop_time=stop_time))
        for comp, variables in described:
            zf.write(comp.fmu, f"resources/{comp.name}.fmu")
            if comp.start:
                zf.writestr(f"resources/{comp.name}.ssv", parameter_set(comp.name, comp.start, variables.settable))
    return path

