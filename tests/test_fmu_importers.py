"""Importers other than FMPy (check 3): libcosim (libcosimpy) and Vico/ecos (ecospy) load and step the FMU.

Each run holds a piecewise input over 0.5 s communication steps and is compared with CasADi's fixed-step
RK4 run of the same method and step (the CS FMU's solver) within 1e-6 of each output's range.
Both packages are test dependencies (pyproject extra "test"); ecospy's TBB runtime comes from ``.ci/system_deps.sh``.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from fmu_support import DT, reference_rk4, relative_deviation, vrs

TOLERANCE = 1e-6
"""Largest deviation from the CasADi run, as a fraction of each output's range (acceptance check 3)."""

N_STEPS = 400
"""Communication steps of each run (200 s: the dive and climb phases of the open-loop case)."""


@pytest.fixture(scope="module")
def case(htauv_model, htauv_open_loop):
    _, x0, U = htauv_open_loop
    U = U[:N_STEPS]
    _, Y = reference_rk4(htauv_model, x0, U)
    return {"x0": x0, "U": U, "Y": Y}


@pytest.mark.skipif(sys.version_info < (3, 11),
                    reason="libcosimpy >= 0.0.6 needs Python >= 3.11; the older releases for Python 3.10 bundle an "
                           "FMI Library that stops at 'Start attribute is required for this causality, variability "
                           "and initial combination' on a model description that FMPy's validator and libcosim "
                           "0.0.6 accept. ecos checks a second importer on every Python; CI (3.11) runs this test")
def test_libcosim_steps_the_fmi2_cs_fmu(built_fmu, htauv_model, case):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    m = htauv_model
    path = built_fmu(m, 2, "cs")
    vr = vrs(path)
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(round(DT * 1e9))  # ns
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(path), instance_name="plant"))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator)
    for name, value in zip(m.state_names, case["x0"]):
        execution.real_initial_value(index, vr[name], float(value))
    u_vr = [vr[n] for n in m.input_names]
    y_vr = [vr[n] for n in m.output_names]
    for name, value in zip(m.input_names, case["U"][0]):
        execution.real_initial_value(index, vr[name], float(value))
    rows = []
    for k, u in enumerate(case["U"]):
        if k > 0:
            manipulator.slave_real_values(index, u_vr, [float(v) for v in u])
        assert execution.step(1)
        rows.append(observer.last_real_values(index, y_vr))
    Y = np.array(rows)
    dev = relative_deviation(Y, case["Y"][1:])
    assert dev.max() <= TOLERANCE, dict(zip(m.output_names, dev))


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_ecos_steps_the_cs_fmu(built_fmu, htauv_model, case, fmi_version):
    import ecospy
    m = htauv_model
    path = built_fmu(m, fmi_version, "cs")
    structure = ecospy.EcosSimulationStructure()
    structure.add_model("plant", str(path))
    structure.add_parameter_set("start", {f"plant::{n}": float(v) for n, v in zip(m.state_names, case["x0"])})
    sim = ecospy.EcosSimulation(structure=structure, step_size=DT)
    try:
        sim.init(parameter_set="start")
        rows = []
        for u in case["U"]:
            for name, value in zip(m.input_names, u):
                sim.set_real(f"plant::{name}", float(value))
            sim.step(1)
            rows.append([sim.get_real(f"plant::{n}") for n in m.output_names])
        assert sim.get_time() == pytest.approx(DT * len(case["U"]))
    finally:
        sim.terminate()
        sim.free()
    dev = relative_deviation(np.array(rows), case["Y"][1:])
    assert dev.max() <= TOLERANCE, dict(zip(m.output_names, dev))
