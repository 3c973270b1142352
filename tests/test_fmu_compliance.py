"""The FMU Compliance Checker's rules where FMI 2.0 applies (:mod:`compliance_rules`), on the controller FMU and
the plant FMU, in FMI 2.0 and (where a rule has an FMI 3.0 equivalent) 3.0 (check 3).

fmuchk itself is not installable here; these tests do what it does: the archive's layout, the model
description (FMPy's ``validate_fmu`` for the schema, the rules for the rest), the binary's exports and
version, the simulation run (instantiate, setupExperiment with the default experiment, initialisation with
every output read, ``doStep`` to the stop time with every variable read after each step, terminate, free),
and the calls the standard says return an error. Like ``fmuchk -h <stepSize> -i <inputs.csv>``, the run takes
the default experiment's step (the controller samples at a fixed step; fmuchk's default, stop time / 500, it
refuses) and feeds the controller a constant measurement (without one it refuses to step: a measurement must be
connected). The plant runs its whole default experiment; the controller, like ``fmuchk -s``, the first
:data:`CONTROLLER_RUN` of its 7200 s one.
"""

from __future__ import annotations

import ctypes
import math
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from compliance_rules import archive_problems, description_problems, missing_functions
from fmpy import calloc, extract, read_model_description
from fmpy import free as fmpy_free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

from fmu.export import fmi_header_dir

FMI_ERROR = 3
INSTANCE = "Test FMI CS"
"""The instance name of every check (fmuchk's is "Test FMI 2.0 CS")."""

ENVIRONMENT = 0x5EED
"""The componentEnvironment pointer handed to the FMI 2.0 instances: the logger must get it back."""

MEASURED = {"z": 20.0, "theta": -0.35, "q": 0.0, "d_p": 0.05, "delta": 0.1}
"""The controller's input table of the run: a constant dive (m, rad, rad/s, m, rad)."""

CONTROLLER_RUN = 1800.0
"""Length (s) of the controller's run. Its setupExperiment discards the stop time, so nothing in the FMU
depends on where the run ends; what a step can change is the filter's state, and under the constant dive of
:data:`MEASURED` the integer outputs (status, iterations, phase) hold from the 14th step on and the depth, speed
and buoyancy estimates stop moving by 1794 s (measured over the whole 7200 s default experiment)."""

CASES = (("controller", 2), ("controller", 3), ("plant", 2), ("plant", 3))


@pytest.fixture(scope="module")
def controller_fmu(built_controller_fmu, htauv_model):
    """``controller_fmu(version)``: the controller FMU of the core's settings (built once per session)."""
    return lambda version: built_controller_fmu(htauv_model, version)


@pytest.fixture(params=CASES, ids=[f"{kind}-fmi{v}" for kind, v in CASES])
def case(request, controller_fmu, built_fmu, htauv_model) -> tuple[str, Path]:
    kind, version = request.param
    path = controller_fmu(version) if kind == "controller" else built_fmu(htauv_model, version, "both")
    return kind, path


class Log:
    """What an instance sends its logger: ``(environment, instance name, status, message)``."""

    def __init__(self) -> None:
        self.records: list[tuple[int | None, str, int, str]] = []

    def worse_than_ok(self) -> list[str]:
        return [m for _, _, s, m in self.records if s > 0]


def open_cs(path: Path, log: Log, guid: str | None = None):
    """An instantiated FMPy Co-Simulation object; in FMI 2.0 with the callbacks of :data:`ENVIRONMENT`."""
    md = read_model_description(path)
    args = {"guid": guid or md.guid, "unzipDirectory": extract(path), "instanceName": INSTANCE,
            "modelIdentifier": md.coSimulation.modelIdentifier}
    if md.fmiVersion == "2.0":
        fmu = FMU2Slave(**args)

        def logger(env, name, status, category, message):
            log.records.append((env, (name or b"").decode(), int(status), (message or b"").decode()))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy_free)
        cb.componentEnvironment = ENVIRONMENT
        addLoggerProxy(ctypes.byref(cb))
        fmu._compliance_callbacks = cb  # kept alive with the instance
        fmu.instantiate(callbacks=cb)
    else:
        fmu = FMU3Slave(**args)
        fmu.instantiate(logMessage=lambda env, status, cat, msg: log.records.append(
            (env, INSTANCE, int(status), (msg or b"").decode())))
    return fmu, md


def close(fmu) -> None:
    fmu.freeInstance()
    if isinstance(fmu, FMU2Slave):
        fmu.freeLibrary()


def initialize(fmu, md, read=None) -> None:
    """setupExperiment with the default experiment (FMI 2.0), enter initialisation, ``read()`` there, exit."""
    start = float(md.defaultExperiment.startTime or 0.0)
    if isinstance(fmu, FMU2Slave):
        fmu.setupExperiment(startTime=start)
        fmu.enterInitializationMode()
    else:
        fmu.enterInitializationMode(startTime=start)
    if read is not None:
        read()
    fmu.exitInitializationMode()


def getters(fmu):
    """(get real, get integer, set real) of either FMI version."""
    if isinstance(fmu, FMU2Slave):
        return fmu.getReal, fmu.getInteger, fmu.setReal
    return fmu.getFloat64, fmu.getInt32, fmu.setFloat64


def test_fmpy_validates_and_the_description_keeps_the_rules(case):
    _, path = case
    assert validate_fmu(str(path)) == []
    with zipfile.ZipFile(path) as zf:
        assert description_problems(zf.read("modelDescription.xml")) == []


def test_the_archive_holds_the_description_binary_sources_and_licences(case):
    kind, path = case
    assert archive_problems(path, licences=kind == "controller") == []


def test_the_binary_exports_the_interface_and_says_its_version(case):
    _, path = case
    md = read_model_description(path)
    platform = "linux64" if md.fmiVersion == "2.0" else "x86_64-linux"
    library = Path(extract(path)) / "binaries" / platform / f"{md.coSimulation.modelIdentifier}.so"
    interfaces = {"CoSimulation"} | ({"ModelExchange"} if md.modelExchange is not None else set())
    assert missing_functions(library, md.fmiVersion, interfaces, fmi_header_dir() / "fmi3Functions.h") == []
    log = Log()
    fmu, _ = open_cs(path, log)
    try:
        assert fmu.getVersion() == md.fmiVersion
        if isinstance(fmu, FMU2Slave):
            assert fmu.getTypesPlatform() == "default"
    finally:
        close(fmu)


def test_the_checker_s_run_over_the_default_experiment_is_clean(case):
    """fmuchk's Co-Simulation run: every variable read in initialisation and after each step to the stop time
    (the controller's: :data:`CONTROLLER_RUN`), no status worse than OK, every output finite."""
    kind, path = case
    log = Log()
    fmu, md = open_cs(path, log)
    get_real, get_int, set_real = getters(fmu)
    real_types = ("Real", "Float64")
    reals = [v.valueReference for v in md.modelVariables if v.type in real_types]
    ints = [v.valueReference for v in md.modelVariables if v.type not in real_types]
    out_reals = [i for i, v in enumerate(v for v in md.modelVariables if v.type in real_types)
                 if v.causality == "output"]
    inputs = {v.name: v.valueReference for v in md.modelVariables if v.causality == "input"}
    table = {inputs[n]: value for n, value in MEASURED.items()} if kind == "controller" else {}
    de = md.defaultExperiment
    start, stop, step = float(de.startTime or 0.0), float(de.stopTime), float(de.stepSize)
    if kind == "controller":
        assert stop - start > CONTROLLER_RUN
        stop = start + CONTROLLER_RUN
    outputs: list[np.ndarray] = []

    def read_all() -> None:
        values = np.array(get_real(reals))
        if ints:
            get_int(ints)
        outputs.append(values[out_reals])

    try:
        if table:
            set_real(list(table), list(table.values()))
        initialize(fmu, md, read_all)
        n = round((stop - start) / step)
        for k in range(n):
            if table:
                set_real(list(table), list(table.values()))
            fmu.doStep(start + k * step, step)
            read_all()
        fmu.terminate()
    finally:
        close(fmu)
    assert log.worse_than_ok() == []
    assert len(outputs) == n + 1 and np.isfinite(np.array(outputs)).all()
    if kind == "controller":  # the commands respond to the dive: not a stuck block
        assert np.ptp(np.array(outputs)[:, 0]) > 0


def expect_error(log: Log, call, *args, match: str) -> None:
    with pytest.raises(FMICallException) as info:
        call(*args)
    assert info.value.status == FMI_ERROR
    assert any(re.search(match, m) for _, _, s, m in log.records if s >= FMI_ERROR), log.records


def test_illegal_calls_return_an_error_and_the_instance_goes_on(case):
    """doStep before initialisation; setting a constant or fixed variable after it; a getter or setter with a
    value reference the FMU does not have, or of another type: each an error (not a crash, not fatal),
    logged under the instance's name. After each, reset (allowed in the error state, FMI 2.0 section 2.1.3)
    and a new initialisation give an instance that steps normally."""
    kind, path = case
    log = Log()
    fmu, md = open_cs(path, log)
    get_real, get_int, set_real = getters(fmu)
    step = float(md.defaultExperiment.stepSize)
    frozen = next(v for v in md.modelVariables if v.variability in ("constant", "fixed")
                  and v.causality != "independent" and v.type in ("Real", "Float64"))
    unknown = max(v.valueReference for v in md.modelVariables) + 1000
    real_output = next(v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64"))
    frozen_text = f"{re.escape(frozen.name)}|{frozen.valueReference}"
    output_text = f"{re.escape(real_output.name)}|{real_output.valueReference}"
    calls = ((fmu.doStep, (0.0, step), r"(?i)illegal call sequence"),
             (set_real, ([frozen.valueReference], [1.0]), frozen_text),
             (get_real, ([unknown],), str(unknown)),
             (set_real, ([unknown], [0.0]), str(unknown)),
             (get_int, ([real_output.valueReference],), output_text))
    try:
        for k, (call, args, match) in enumerate(calls):
            if k > 0:
                initialize(fmu, md)
            expect_error(log, call, *args, match=match)
            fmu.reset()
        initialize(fmu, md)
        if kind == "controller":
            by_name = {v.name: v.valueReference for v in md.modelVariables}
            set_real([by_name[n] for n in MEASURED], list(MEASURED.values()))
        fmu.doStep(0.0, step)
        assert math.isfinite(get_real([real_output.valueReference])[0])
    finally:
        close(fmu)
    assert {name for _, name, _, _ in log.records} == {INSTANCE}
    if isinstance(fmu, FMU2Slave):
        assert {env for env, _, _, _ in log.records} == {ENVIRONMENT}


@pytest.mark.parametrize("kind", ("controller", "plant"))
def test_a_wrong_guid_is_refused_at_instantiation(request, kind):
    path = request.getfixturevalue("controller_fmu")(2) if kind == "controller" else \
        request.getfixturevalue("built_fmu")(request.getfixturevalue("htauv_model"), 2, "both")
    log = Log()
    with pytest.raises(Exception, match="Failed to instantiate"):
        open_cs(path, log, guid="{00000000-0000-0000-0000-000000000000}")
    assert any("guid" in m.lower() or "token" in m.lower() for _, _, s, m in log.records if s >= FMI_ERROR)


# ---------------------------------------------------------------------------------- the rules find faults


BROKEN = {
    "initial on an input": (r'(name="z" valueReference="\d+" [^>]*causality="input" variability="continuous")',
                            r'\1 initial="exact"', r"'z' \(input, continuous\): initial must be no initial"),
    "an input without start": (r'(<Real unit="rad") start="0.0" />', r"\1 />", r"'theta' .* needs a start value"),
    "a calculated output with a start": (r'(name="solve_time".*?\n\s*<Real unit="s") />', r'\1 start="0.0" />',
                                         r"'solve_time' .* must not have a start value"),
    "a constant input": (r'(name="mode" [^>]*)variability="discrete"', r'\1variability="constant"',
                         r"'mode': causality 'input' with variability 'constant' is not an allowed"),
    "a duplicate value reference": (r'valueReference="2"', 'valueReference="1"',
                                    r"valueReference 1 of 'theta' is already that of 'z'"),
    "outputs out of order": (r'(<Outputs>\s*<Unknown index=")(\d+)(" dependencies="" />\s*<Unknown index=")(\d+)',
                             r"\g<1>\g<4>\g<3>\g<2>", r"Outputs must list the outputs in order"),
    "an output missing from the initial unknowns": (r'(<InitialUnknowns>\s*)<Unknown index="\d+" dependencies="" />',
                                                    r"\1", r"InitialUnknowns must be"),
    "an undeclared unit": (r'<Unit name="rad/s" />', "", r"'q' uses the unit 'rad/s', which UnitDefinitions"),
    "a stop time off the fixed step": (r'stopTime="[^"]*"', 'stopTime="7200.25"', r"does not reach stopTime"),
    "an unstructured name": (r'name="x_hat.z"', 'name="x_hat..z"', r"'x_hat..z' is not a structured name"),
    "a model identifier that is no C identifier": (r'modelIdentifier="htauv_mpc"', 'modelIdentifier="htauv-mpc"',
                                                   r"modelIdentifier 'htauv-mpc' is not a C identifier"),
}


@pytest.mark.parametrize("fault", list(BROKEN))
def test_the_rules_find_a_broken_controller_description(controller_fmu, fault):
    pattern, replacement, message = BROKEN[fault]
    xml = zipfile.ZipFile(controller_fmu(2)).read("modelDescription.xml").decode()
    broken, n = re.subn(pattern, replacement, xml, count=1)
    assert n == 1, f"the fault '{fault}' was not applied"
    assert any(re.search(message, p) for p in description_problems(broken.encode())), \
        description_problems(broken.encode())


def test_the_rules_find_a_broken_plant_structure(built_fmu, htauv_model):
    """A derivative left out of Derivatives; a parameter among an output's dependencies (not a known of it)."""
    path = built_fmu(htauv_model, 2, "both")
    xml = zipfile.ZipFile(path).read("modelDescription.xml").decode()
    broken = re.sub(r'(<Derivatives>\s*)<Unknown index="\d+" dependencies="[^"]*" />', r"\1", xml, count=1)
    assert any("ModelStructure Derivatives" in p for p in description_problems(broken.encode()))
    causality = [v.causality for v in read_model_description(path).modelVariables]
    index = 1 + causality.index("parameter")
    broken = re.sub(r'(<Outputs>\s*<Unknown index="\d+" dependencies=")', rf"\g<1>{index} ", xml, count=1)
    assert any("are not knowns of that list" in p for p in description_problems(broken.encode()))


def test_the_archive_and_binary_rules_find_what_is_missing(controller_fmu, tmp_path):
    source = controller_fmu(2)
    stripped = tmp_path / "stripped.fmu"
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(stripped, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith(("binaries/", "documentation/", "sources/block.c")):
                zout.writestr(item, zin.read(item.filename))
    problems = archive_problems(stripped, licences=True)
    assert "no binaries/linux64/htauv_mpc.so for the modelIdentifier 'htauv_mpc'" in problems
    assert "no licence text in documentation/licenses/" in problems
    assert "source file 'block.c' is listed but not in sources/" in problems
    library = Path(extract(source)) / "binaries" / "linux64" / "htauv_mpc.so"
    header = fmi_header_dir() / "fmi3Functions.h"
    assert "fmi3DoStep" in missing_functions(library, "3.0", {"CoSimulation"}, header)  # an FMI 2.0 binary
