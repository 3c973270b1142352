"""The FMU Compliance Checker's rules where FMI 2.0 applies (and their FMI 3.0 equivalents), as functions that
return the problems they find (an empty list: compliant), in the manner of FMPy's ``validate_fmu``.

The checker itself (fmuchk, the Modelica Association's FMU Compliance Checker) is not on PyPI; its rules come
from the FMI 2.0.4 standard (section 2.2.7: causality, variability, initial and start; 2.2.8: the model
structure; 2.3: the archive) and the FMI 3.0 standard (2.4.7, 2.4.8, 2.5). FMPy's ``validate_fmu`` does the
XML schema; these rules check what the schema cannot.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

PLATFORM = {"2.0": "linux64", "3.0": "x86_64-linux"}
"""The binaries/ folder of this platform in each FMI version."""

FMI2_COMMON = ("fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
               "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
               "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
               "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate",
               "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
               "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative")
FMI2_CS = ("fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep",
           "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus")
FMI2_ME = ("fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep",
           "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators",
           "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates")
"""The functions an FMI 2.0 binary exports: the common ones, and those of each interface it declares (2.1)."""

# (causality, variability) -> (allowed values of initial, its default); None: the combination is not allowed.
# FMI 2.0 table of section 2.2.7 (classes A to E); FMI 3.0 (2.4.7.4) keeps it and adds structuralParameter.
_A = (("exact",), "exact")
_B = (("exact", "approx"), "exact")
_C = (("approx", "calculated"), "calculated")
_D: tuple[tuple[str, ...], str | None] = ((), None)
_E = (("exact", "approx", "calculated"), "calculated")
INITIAL: dict[tuple[str, str], tuple[tuple[str, ...], str | None]] = {
    ("output", "constant"): _A, ("local", "constant"): _A,
    **{(c, v): _B for c in ("parameter", "structuralParameter") for v in ("fixed", "tunable")},
    **{(c, v): _C for c in ("calculatedParameter", "local") for v in ("fixed", "tunable")},
    **{("input", v): _D for v in ("discrete", "continuous")},
    **{(c, v): _E for c in ("output", "local") for v in ("discrete", "continuous")},
    ("independent", "continuous"): _D,
}

_BNAME = r"(?:[A-Za-z_][A-Za-z0-9_]*|'(?:[^'\\]|\\.)+')"
_IDENT = rf"{_BNAME}(?:\[\d+(?:,\d+)*\])?(?:\.{_BNAME}(?:\[\d+(?:,\d+)*\])?)*"
STRUCTURED_NAME = re.compile(rf"^(?:{_IDENT}|der\({_IDENT}(?:,\d+)?\))$")
"""A variable name under ``variableNamingConvention="structured"`` (FMI 2.0 section 2.2.9)."""

C_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

FIXED_STEP_TOLERANCE = 1e-9
"""Largest distance of (stop - start) / step from a whole number, relative to it, for a fixed-step FMU."""


@dataclass(frozen=True)
class Var:
    """One model variable as the rules see it (``index``: its 1-based position, FMI 2.0's reference)."""

    index: int
    name: str
    vr: int
    type: str
    causality: str
    variability: str
    initial: str | None
    start: str | None
    unit: str | None
    display_unit: str | None
    derivative: str | None


def _variables(root: ET.Element, fmi3: bool) -> list[Var]:
    out = []
    listed = root.find("ModelVariables")
    for pos, el in enumerate(list(listed) if listed is not None else [], start=1):
        typed = el if fmi3 else next(iter(el), ET.Element("None"))
        kind = el.tag if fmi3 else typed.tag
        continuous_default = kind in (("Float64", "Float32") if fmi3 else ("Real",))
        out.append(Var(pos, el.get("name", ""), int(el.get("valueReference", "-1")), kind,
                       el.get("causality", "local"),
                       el.get("variability", "continuous" if continuous_default or not fmi3 else "discrete"),
                       el.get("initial"), typed.get("start"), typed.get("unit"), typed.get("displayUnit"),
                       typed.get("derivative")))
    return out


def variable_problems(variables: list[Var], fmi3: bool) -> list[str]:
    """Causality, variability, initial and start of every variable; unique names and value references."""
    problems = []
    real = ("Float64", "Float32") if fmi3 else ("Real",)
    seen: dict[tuple[str, int], str] = {}
    names: set[str] = set()
    for v in variables:
        if v.name in names:
            problems.append(f"variable name '{v.name}' is used twice")
        names.add(v.name)
        group = "all" if fmi3 else ("Integer" if v.type == "Enumeration" else v.type)
        if (group, v.vr) in seen:
            problems.append(f"valueReference {v.vr} of '{v.name}' is already that of '{seen[group, v.vr]}'")
        seen[group, v.vr] = v.name
        rule = INITIAL.get((v.causality, v.variability))
        if rule is None:
            problems.append(f"'{v.name}': causality '{v.causality}' with variability '{v.variability}' is not "
                            "an allowed combination")
            continue
        allowed, default = rule
        if v.variability == "continuous" and v.type not in real:
            problems.append(f"'{v.name}': a {v.type} variable cannot be continuous")
        if v.initial is not None and v.initial not in allowed:
            expected = ", ".join(allowed) if allowed else "no initial attribute"
            problems.append(f"'{v.name}' ({v.causality}, {v.variability}): initial must be {expected}; "
                            f"got '{v.initial}'")
            continue
        initial = v.initial or default
        needs_start = v.causality == "input" or initial in ("exact", "approx")
        if needs_start and v.start is None:
            problems.append(f"'{v.name}' ({v.causality}, initial {initial}) needs a start value; it has none")
        if not needs_start and v.start is not None:
            problems.append(f"'{v.name}' ({v.causality}, initial {initial}) must not have a start value; "
                            f"got {v.start}")
    if sum(v.causality == "independent" for v in variables) > 1:
        problems.append("more than one independent variable")
    return problems


def _ids(text: str | None) -> list[int]:
    return [int(t) for t in (text or "").split()]


def structure_problems(root: ET.Element, variables: list[Var], fmi3: bool, model_exchange: bool) -> list[str]:
    """Outputs in order, derivatives and initial unknowns against the variables, and their dependencies."""
    problems = []
    key = {v.vr: v for v in variables} if fmi3 else {v.index: v for v in variables}

    def ref(v: Var) -> int:
        return v.vr if fmi3 else v.index

    structure = root.find("ModelStructure")
    if structure is None:
        return ["no ModelStructure element"]
    if fmi3:
        groups = {name: list(structure.iter(name)) for name in ("Output", "ContinuousStateDerivative",
                                                                 "InitialUnknown")}
        attr = "valueReference"
    else:
        groups = {tag: list(structure.findall(f"{tag}/Unknown")) for tag in ("Outputs", "Derivatives",
                                                                              "InitialUnknowns")}
        attr = "index"
    outputs, derivatives, initial = groups.values()
    listed = {name: [int(u.get(attr, "-1")) for u in items] for name, items in groups.items()}
    out_name, der_name, init_name = groups
    expected_outputs = [ref(v) for v in variables if v.causality == "output"]
    if listed[out_name] != expected_outputs:
        problems.append(f"ModelStructure {out_name} must list the outputs in order {expected_outputs}; "
                        f"got {listed[out_name]}")
    with_derivative = [v for v in variables if v.derivative is not None]
    states = set()
    for v in with_derivative:
        state = key.get(int(v.derivative or -1))
        if state is None or state.type != v.type:
            problems.append(f"'{v.name}' is the derivative of {v.derivative}, which is no variable of its type")
        else:
            states.add(ref(state))
    if sorted(listed[der_name]) != sorted(ref(v) for v in with_derivative):
        problems.append(f"ModelStructure {der_name} {listed[der_name]} must be the variables with a derivative "
                        f"attribute {[ref(v) for v in with_derivative]}")
    unknown = [v for v in variables
               if (v.causality == "output" and (v.initial or INITIAL.get((v.causality, v.variability), _D)[1])
                   in ("approx", "calculated"))
               or v.causality == "calculatedParameter"
               or ((model_exchange or listed[der_name]) and (ref(v) in states or v.derivative is not None)
                   and (v.initial or "calculated") in ("approx", "calculated"))]
    expected_initial = [ref(v) for v in unknown]
    if listed[init_name] != expected_initial:
        problems.append(f"ModelStructure {init_name} must be {expected_initial} in order; got {listed[init_name]}")
    inputs = {ref(v) for v in variables if v.causality in ("input", "independent")}
    knowns_init = inputs | {ref(v) for v in variables if v.initial in ("exact", "approx")
                            or (v.initial is None and INITIAL.get((v.causality, v.variability), _D)[1] == "exact")}
    for name, items, allowed in ((out_name, outputs, inputs | states), (der_name, derivatives, inputs | states),
                                 (init_name, initial, knowns_init - set(expected_initial))):
        for u in items:
            deps = _ids(u.get("dependencies"))
            bad = [d for d in deps if d not in allowed]
            if bad:
                problems.append(f"{name} {u.get(attr)}: dependencies {bad} are not knowns of that list")
            kinds = u.get("dependenciesKind")
            if kinds is not None and len(kinds.split()) != len(deps):
                problems.append(f"{name} {u.get(attr)}: {len(kinds.split())} dependenciesKind for {len(deps)} "
                                "dependencies")
    return problems


def description_problems(xml: bytes) -> list[str]:
    """Every rule on ``modelDescription.xml`` that the schema does not cover."""
    root = ET.fromstring(xml)
    version = root.get("fmiVersion")
    if version not in PLATFORM:
        return [f"fmiVersion must be 2.0 or 3.0; got {version!r}"]
    fmi3 = version == "3.0"
    problems = []
    token = root.get("instantiationToken" if fmi3 else "guid")
    if not token:
        problems.append(f"no {'instantiationToken' if fmi3 else 'guid'}")
    interfaces = [el for el in root if el.tag in ("ModelExchange", "CoSimulation", "ScheduledExecution")]
    if not interfaces:
        problems.append("no ModelExchange or CoSimulation element")
    for el in interfaces:
        ident = el.get("modelIdentifier", "")
        if not C_IDENTIFIER.match(ident):
            problems.append(f"{el.tag} modelIdentifier {ident!r} is not a C identifier")
    variables = _variables(root, fmi3)
    problems += variable_problems(variables, fmi3)
    if root.get("variableNamingConvention") == "structured":
        problems += [f"'{v.name}' is not a structured name" for v in variables if not STRUCTURED_NAME.match(v.name)]
    model_exchange = any(el.tag == "ModelExchange" for el in interfaces)
    problems += structure_problems(root, variables, fmi3, model_exchange)
    declared = {u.get("name") for u in root.iterfind("UnitDefinitions/Unit")}
    for v in variables:
        for unit in (v.unit, v.display_unit):
            if unit and unit not in declared:
                problems.append(f"'{v.name}' uses the unit '{unit}', which UnitDefinitions does not declare")
    fixed_step = any(el.tag == "CoSimulation" and el.get("canHandleVariableCommunicationStepSize") != "true"
                     for el in interfaces)
    problems += experiment_problems(root.find("DefaultExperiment"), fixed_step)
    return problems


def experiment_problems(de: ET.Element | None, fixed_step: bool) -> list[str]:
    """A DefaultExperiment a master can run: finite start before stop, a step inside it, a positive tolerance;
    for an FMU that cannot vary its communication step, a stop time a whole number of steps away."""
    if de is None:
        return []
    start, stop = float(de.get("startTime", "0")), float(de.get("stopTime", "nan"))
    problems = []
    if not (math.isfinite(start) and math.isfinite(stop) and stop > start):
        problems.append(f"DefaultExperiment: expected startTime < stopTime, both finite; got {start}, {stop}")
        return problems
    if de.get("stepSize") is not None:
        step = float(de.get("stepSize", "nan"))
        if not 0 < step <= stop - start:
            problems.append(f"DefaultExperiment stepSize must be in (0, {stop - start}]; got {step}")
        elif fixed_step:
            steps = (stop - start) / step
            if abs(steps - round(steps)) > FIXED_STEP_TOLERANCE * steps:
                problems.append(f"DefaultExperiment: the fixed step {step} does not reach stopTime {stop} "
                                f"({steps} steps)")
    elif fixed_step:
        problems.append("DefaultExperiment of a fixed-step FMU has no stepSize")
    if de.get("tolerance") is not None and not 0 < float(de.get("tolerance", "nan")) < 1:
        problems.append(f"DefaultExperiment tolerance must be in (0, 1); got {de.get('tolerance')}")
    return problems


def archive_problems(path: Path, *, licences: bool) -> list[str]:
    """The FMU's zip: modelDescription.xml at the root, each interface's binary, the sources and their build
    description, and (``licences``) the licence texts in documentation/licenses."""
    problems = []
    with zipfile.ZipFile(path) as zf:
        names = [n for n in zf.namelist() if not n.endswith("/")]
        if "modelDescription.xml" not in names:
            return ["no modelDescription.xml at the archive's root"]
        root = ET.fromstring(zf.read("modelDescription.xml"))
        build = ET.fromstring(zf.read("sources/buildDescription.xml")) if "sources/buildDescription.xml" in names \
            else None
    problems += [f"entry '{n}' is not a relative path with '/'" for n in names
                 if n.startswith("/") or "\\" in n or ".." in n.split("/")]
    platform = PLATFORM.get(root.get("fmiVersion", ""), "?")
    idents = {el.get("modelIdentifier", "") for el in root if el.tag in ("ModelExchange", "CoSimulation")}
    for ident in sorted(idents):
        if f"binaries/{platform}/{ident}.so" not in names:
            problems.append(f"no binaries/{platform}/{ident}.so for the modelIdentifier '{ident}'")
    if build is None:
        problems.append("no sources/buildDescription.xml")
    else:
        for config in build.iter("BuildConfiguration"):
            if config.get("modelIdentifier") not in idents:
                problems.append(f"buildDescription.xml builds '{config.get('modelIdentifier')}', not one of "
                                f"{sorted(idents)}")
        listed = [f.get("name", "") for f in build.iter("SourceFile")]
        listed += [f.get("name", "") for f in root.iterfind("*/SourceFiles/File")]
        problems += [f"source file '{n}' is listed but not in sources/" for n in sorted(set(listed))
                     if f"sources/{n}" not in names]
    if licences and not any(n.startswith("documentation/licenses/") for n in names):
        problems.append("no licence text in documentation/licenses/")
    return problems


def exported_functions(library: Path) -> set[str]:
    """The functions a shared library defines in its dynamic symbol table (``nm -D --defined-only``)."""
    nm = shutil.which("nm")
    if nm is None:
        raise FileNotFoundError("nm (binutils) is needed to read the FMU binary's dynamic symbols")
    out = subprocess.run([nm, "-D", "--defined-only", str(library)], capture_output=True, text=True, check=True)
    return {line.split()[-1] for line in out.stdout.splitlines() if line.split()[1:2] in (["T"], ["W"])}


def missing_functions(library: Path, fmi_version: str, interfaces: set[str], header: Path) -> list[str]:
    """The FMI functions the binary must export and does not: in FMI 2.0 the common ones and those of its
    interfaces; in FMI 3.0 every function ``fmi3Functions.h`` (``header``) declares."""
    if fmi_version == "2.0":
        required = list(FMI2_COMMON)
        required += list(FMI2_CS) if "CoSimulation" in interfaces else []
        required += list(FMI2_ME) if "ModelExchange" in interfaces else []
    else:
        required = re.findall(r"#define\s+(fmi3\w+)\s+fmi3FullName\(", header.read_text())
    exported = exported_functions(library)
    return [name for name in required if name not in exported]
