"""SSP 1.0 archives (:mod:`fmu.ssp`) in the standard masters (:mod:`fmu.ssp_run`): the plant FMU alone.

One archive of the plant FMU with constant inputs from its parameter set runs in ``ecos simulate`` and in
libcosim and is compared with FMPy's run of the same FMU with the same start values: libcosim and FMPy
call the same binary with the same values (identical by construction); the ecos CSV is compared within
its printed resolution (:data:`fmu.ssp_run.ECOS_CSV_DECIMALS` decimals).
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from fmu.errors import FMUError
from fmu.ssp import PARAMETER_SET, Component, Connection, fmu_variables, loop_connections, write_ssp
from fmu.ssp_run import ECOS_CSV_DECIMALS, run_ecos, run_libcosim
from plant.errors import ParameterError

STEP = 0.5
"""Communication step of the runs (s)."""

STOP = 60.0
"""Length of the runs (s)."""

COMPARED = ("x", "z", "theta", "q", "d_p", "delta")

ECOS_RESOLUTION = 0.5 * 10.0 ** -ECOS_CSV_DECIMALS * (1.0 + 1e-6)
"""Largest difference the CSV's fixed-point printing makes: half its last decimal, and the round-off of reading
the decimal back (a few units in the last place of the value)."""


@pytest.fixture(scope="module")
def plant_fmu(built_fmu, htauv_model):
    return built_fmu(htauv_model, 2, "cs")


@pytest.fixture(scope="module")
def inputs(htauv_model):
    """Constant inputs: a fifth of the elevator's deflection down, the piston at a third of its speed."""
    hi = htauv_model.input_bounds[1]
    values = {"delta_cmd": 0.2 * hi[0], "piston_speed_cmd": hi[1] / 3.0, "thrust_cmd": 0.0}
    return {n: float(values[n]) for n in htauv_model.input_names}


@pytest.fixture(scope="module")
def open_loop_ssp(tmp_path_factory, plant_fmu, inputs):
    path = tmp_path_factory.mktemp("ssp") / "open_loop.ssp"
    return write_ssp(path, [Component("plant", plant_fmu, inputs)], [], step_size=STEP, stop_time=STOP)


@pytest.fixture(scope="module")
def fmpy_run(plant_fmu, inputs):
    from fmpy import simulate_fmu

    res = simulate_fmu(str(plant_fmu), start_values=inputs, step_size=STEP, output_interval=STEP, stop_time=STOP,
                       output=list(COMPARED))
    return {n: np.asarray(res[n]) for n in ("time", *COMPARED)}


def test_archive_holds_the_structure_the_fmus_and_the_parameter_set(open_loop_ssp, inputs):
    with zipfile.ZipFile(open_loop_ssp) as zf:
        names = set(zf.namelist())
        assert names == {"SystemStructure.ssd", "resources/plant.fmu", "resources/plant.ssv"}
        ssd = ET.fromstring(zf.read("SystemStructure.ssd"))
        ssv = ET.fromstring(zf.read("resources/plant.ssv"))
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    assert ssd.get("version") == "1.0"
    step = ssd.find("ssd:DefaultExperiment//{http://opensimulationplatform.com/SSP/OSPAnnotations}"
                    "FixedStepAlgorithm", ns)
    assert step is not None and float(step.get("baseStepSize")) == STEP
    assert ssv.get("name") == PARAMETER_SET
    values = {p.get("name"): float(p[0].get("value")) for p in ssv.findall("ssv:Parameters/ssv:Parameter", ns)}
    assert values == inputs  # repr() round-trips a double exactly


def test_ecos_simulate_runs_the_archive_as_fmpy_runs_the_fmu(open_loop_ssp, fmpy_run):
    csv, wall = run_ecos(open_loop_ssp, step_size=STEP, stop_time=STOP)
    assert wall > 0.0
    np.testing.assert_allclose(csv["time"], fmpy_run["time"], rtol=0, atol=1e-9)
    for name in COMPARED:
        dev = np.abs(csv[f"plant.{name}"] - fmpy_run[name]).max()
        assert dev <= ECOS_RESOLUTION, (name, dev)


@pytest.mark.skipif(sys.version_info < (3, 11), reason="libcosimpy >= 0.0.6 needs Python >= 3.11 (see "
                                                        "test_fmu_importers)")
def test_libcosim_runs_the_archive_as_fmpy_runs_the_fmu(open_loop_ssp, fmpy_run):
    run = run_libcosim(open_loop_ssp, {"plant": COMPARED}, step_size=STEP, stop_time=STOP)
    np.testing.assert_allclose(run["time"], fmpy_run["time"][1:], rtol=0, atol=1e-9)
    for name in COMPARED:  # the same binary called with the same values
        np.testing.assert_array_equal(run[f"plant.{name}"], fmpy_run[name][1:], err_msg=name)


def test_loop_connections_go_name_to_name_and_refuse_an_unknown_measurement(plant_fmu, tmp_path):
    plant = fmu_variables(plant_fmu)
    controller = type(plant)(tmp_path / "mpc.fmu", inputs={"theta": "Real", "z": "Real", "mode": "Integer"},
                             outputs={"delta_cmd": "Real", "thrust_cmd": "Real", "qp_status": "Integer"},
                             settable={}, step_size=STEP)
    links = loop_connections(plant, controller, required=("theta", "z"))
    assert links == [Connection("controller", "delta_cmd", "plant", "delta_cmd"),
                     Connection("controller", "thrust_cmd", "plant", "thrust_cmd"),
                     Connection("plant", "z", "controller", "z"), Connection("plant", "theta", "controller", "theta")]
    with pytest.raises(FMUError, match="measures roll, which the plant FMU 'htauv.fmu' does not provide"):
        loop_connections(plant, controller, required=("theta", "roll"))


def test_bad_archives_are_refused_naming_the_value(plant_fmu, tmp_path):
    with pytest.raises(ParameterError, match=r"must end in '\.ssp'"):
        write_ssp(tmp_path / "loop.zip", [Component("plant", plant_fmu)], [], step_size=STEP, stop_time=STOP)
    with pytest.raises(ParameterError, match="'plant.delta_cmdd' names no variable"):
        write_ssp(tmp_path / "loop.ssp", [Component("plant", plant_fmu, {"delta_cmdd": 0.0})], [], step_size=STEP,
                  stop_time=STOP)
    with pytest.raises(ParameterError, match="The 'step_size' must be a positive number of seconds. Got 0"):
        write_ssp(tmp_path / "loop.ssp", [Component("plant", plant_fmu)], [], step_size=0, stop_time=STOP)
    with pytest.raises(FMUError, match="names no component 'mpc'"):
        write_ssp(tmp_path / "loop.ssp", [Component("plant", plant_fmu)], [Connection("mpc", "u", "plant", "x")],
                  step_size=STEP, stop_time=STOP)
    assert not (tmp_path / "loop.ssp").exists()
