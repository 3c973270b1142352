"""The controller FMU (``fmu.controller``): what it ships, its commands against the Python controller's, the
loop of plant and controller FMUs in ecos and libcosim with no Python, two instances in one process, refusals.

Reference runs share one short mission: the 2-cycle sawtooth of the core's settings with the one-step
computational delay (what a fixed-step Jacobi master delivers), every run from the mission's start.
The FMU runs the same generated C as the Python controller's ``"c"`` backend, compiled with the same
flags: their commands are identical by construction. Against the Python backend the commands agree to
the core's parity bound, :data:`PARITY` of each input's range (check 1, the FMU half).
"""

from __future__ import annotations

import sys
import zipfile

import numpy as np
import pytest
from fmpy import extract
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from fmu_support import core_fmu_settings

from controller.missions.closed_loop import run_mission
from controller.mpc.backends.base import QpStatus
from controller.mpc.controller import MpcController
from controller.settings import load_settings
from fmu.controller.fmu_controller import FmuController
from fmu.cosim import FmuPlant
from fmu.errors import FMUError
from fmu.ssp import Component, fmu_variables, loop_connections, write_ssp
from fmu.ssp_run import ECOS_CSV_DECIMALS, run_ecos, run_libcosim
from plant.errors import ParameterError
from plant.simulate import CasadiPlant

PARITY = 1e-9
"""Largest command difference from the Python controller, as a fraction of each input's range (check 1)."""

PITCH_TOLERANCE = 1e-6
"""Largest pitch difference (rad) of the no-Python loop from the Python loop (check 2)."""

DEPTH_TOLERANCE = 1e-4
"""Largest depth difference (m) of the no-Python loop from the Python loop (check 2)."""

DROPOUT = 0.02
"""Probability of a sensor dropout per signal and step in the parity runs."""


@pytest.fixture(scope="module")
def settings():
    return core_fmu_settings()


@pytest.fixture(scope="module", params=(2, 3), ids=("fmi2", "fmi3"))
def controller_fmu(request, built_controller_fmu, htauv_model, settings):
    return built_controller_fmu(htauv_model, request.param, settings)


@pytest.fixture(scope="module")
def fmi2_fmu(built_controller_fmu, htauv_model, settings):
    return built_controller_fmu(htauv_model, 2, settings)


@pytest.fixture(scope="module")
def plant_fmu(built_fmu, htauv_model):
    return built_fmu(htauv_model, 2, "cs")


def relative(a: np.ndarray, b: np.ndarray, model) -> np.ndarray:
    lo, hi = model.input_bounds
    span = np.where(hi > lo, hi - lo, 1.0)
    return (np.abs(a - b) / span).max(axis=0)


def noisy_run(ctrl):
    return run_mission(ctrl, seed=3, dropout=DROPOUT, rk4_step=0.05)


@pytest.fixture(scope="module")
def python_runs(htauv_model, settings):
    """The Python controller's run with noise and dropouts, on its Python and on its compiled-core backend."""
    return {backend: noisy_run(MpcController(htauv_model, core_fmu_settings(backend=backend)))
            for backend in ("python", "c")}


def test_fmu_validates_and_ships_its_sources_and_the_solver_licence(controller_fmu):
    assert validate_fmu(str(controller_fmu)) == []
    with zipfile.ZipFile(controller_fmu) as zf:
        names = set(zf.namelist())
        md = zf.read("modelDescription.xml").decode()
        build = zf.read("sources/buildDescription.xml").decode()
    assert {"sources/buildDescription.xml", "sources/htauv_mpc.c", "sources/block.c", "sources/fmi_common.h",
            "sources/fmi_common.c", "documentation/licenses/LICENSE"} <= names
    assert '<SourceFile name="fmi_common.c"' in build  # the FMI front end shared with the plant FMU
    assert "Apache" in zipfile.ZipFile(controller_fmu).read("documentation/licenses/LICENSE").decode()
    assert "mpc.horizon = 40" in md and "mpc.computational_delay = 'one_step'" in md


def test_commands_are_the_compiled_core_s_and_the_python_controller_s(controller_fmu, htauv_model, settings,
                                                                      python_runs):
    with FmuController(controller_fmu, htauv_model, settings) as ctrl:
        assert ctrl.command_delay == 1
        run = noisy_run(ctrl)
    assert run.completed and ctrl.dropouts > 0
    core = python_runs["c"]
    np.testing.assert_array_equal(run.u, core.u)  # the same generated C, the same flags
    dev = relative(run.u, python_runs["python"].u, htauv_model)
    assert dev.max() <= PARITY, dict(zip(htauv_model.input_names, dev))
    assert set(run.log) == set(core.log)  # the Python MPC's log columns
    # every logged figure but the solves' wall time, up to the last step: there the Python mission is over
    # and stays in its climb, while the core's glide mode turns (that command never acts)
    for name in set(run.log) - {"solve_time"}:
        np.testing.assert_array_equal(run.log[name][:-1], core.log[name][:-1], err_msg=name)


def test_two_instances_in_one_process_give_the_results_of_one(fmi2_fmu, htauv_model, settings, tmp_path):
    """Two controllers on one loaded library, stepped alternately on different noise (run_mission's, written
    out), each gives the commands it gives flying alone."""
    alone = [noisy_run(FmuController(fmi2_fmu, htauv_model, settings)).u,
             run_mission(FmuController(fmi2_fmu, htauv_model, settings), seed=4, rk4_step=0.05).u]
    folder = extract(str(fmi2_fmu), unzipdir=str(tmp_path / "unzipped"))
    a = FmuController(fmi2_fmu, htauv_model, settings, extracted=folder, instance_name="a")
    b = FmuController(fmi2_fmu, htauv_model, settings, extracted=folder, instance_name="b")
    sims = [CasadiPlant(htauv_model, method="rk4", rk4_step=0.05) for _ in range(2)]
    rngs = [np.random.default_rng(3), np.random.default_rng(4)]
    lost = np.random.default_rng([3, 1])
    ctrls = (a, b)
    values = [sim.reset(ctrl.mission.initial_state(), ctrl.sample_time) for sim, ctrl in zip(sims, ctrls)]
    pending = [ctrl.initial_command for ctrl in ctrls]
    applied: list[list[np.ndarray]] = [[], []]
    n = min(len(alone[0]), len(alone[1]))
    pos = values[0].positions(list(a.measured))
    for k in range(n):
        for i, ctrl in enumerate(ctrls):
            y = values[i].array[pos] + a.noise_std * rngs[i].standard_normal(len(a.measured))
            if i == 0:
                y[lost.random(len(a.measured)) < DROPOUT] = np.nan
            u = ctrl.step(k * ctrl.sample_time, y)
            applied[i].append(pending[i])
            pending[i] = u
            values[i] = sims[i].advance(applied[i][-1])
    a.close()
    b.close()
    np.testing.assert_array_equal(np.array(applied[0]), alone[0][:n])
    np.testing.assert_array_equal(np.array(applied[1]), alone[1][:n])


@pytest.fixture(scope="module")
def loop(tmp_path_factory, plant_fmu, fmi2_fmu, htauv_model, settings):
    """The SSP of plant and controller FMUs, and the Python loop of the same plant FMU and the Python
    controller in the same delay mode, without noise."""
    ctrl = MpcController(htauv_model, settings)
    with FmuPlant(plant_fmu) as plant:
        python = run_mission(ctrl, plant=plant, noise=False)
    assert python.completed
    plant_vars, ctrl_vars = fmu_variables(plant_fmu), fmu_variables(fmi2_fmu)
    x0 = dict(zip(htauv_model.state_names, map(float, ctrl.mission.initial_state())))
    links = loop_connections(plant_vars, ctrl_vars, required=ctrl.measured)
    stop = len(python.t) * ctrl.sample_time
    path = write_ssp(tmp_path_factory.mktemp("loop") / "loop.ssp",
                     [Component("plant", plant_fmu, x0), Component("controller", fmi2_fmu)], links,
                     step_size=ctrl_vars.step_size, stop_time=stop)
    return {"ssp": path, "python": python, "stop": stop, "x0": x0, "step": ctrl_vars.step_size}


def compare(model, python, theta: np.ndarray, z: np.ndarray, offset: int) -> None:
    """The master's pitch and depth (from t = offset samples) against the Python loop's states."""
    n = len(python.t) - offset
    theta_dev = np.abs(theta[:n] - python.x[offset:, model.state_index("theta")]).max()
    z_dev = np.abs(z[:n] - python.x[offset:, model.state_index("z")]).max()
    assert theta_dev <= PITCH_TOLERANCE and z_dev <= DEPTH_TOLERANCE, (theta_dev, z_dev)


def test_ecos_simulate_flies_the_sawtooth_of_the_python_loop(loop, htauv_model):
    csv, wall = run_ecos(loop["ssp"], step_size=loop["step"], stop_time=loop["stop"])
    assert wall > 0
    assert len(csv["time"]) == len(loop["python"].t) + 1  # from t = 0, every step
    # the CSV prints 6 decimals: within 5e-7 of ecos's values, inside the tolerances
    assert 0.5 * 10.0 ** -ECOS_CSV_DECIMALS < PITCH_TOLERANCE
    compare(htauv_model, loop["python"], csv["plant.theta"], csv["plant.z"], 0)
    python = loop["python"]
    n = len(python.t)
    # a row's command is the one the plant holds over the next sample (the Python loop's applied input)
    dev = np.abs(csv["controller.delta_cmd"][:n] - python.u[:, 0]).max()
    assert dev <= PITCH_TOLERANCE, dev
    switches = np.count_nonzero(np.diff(csv["controller.phase"][:n]))
    assert switches == np.count_nonzero(np.diff(python.log["phase"])) == 3  # 2 cycles: three turns


@pytest.mark.skipif(sys.version_info < (3, 11), reason="libcosimpy >= 0.0.6 needs Python >= 3.11 (see "
                                                        "test_fmu_importers)")
def test_libcosim_flies_the_same_loop(loop, htauv_model):
    run = run_libcosim(loop["ssp"], {"plant": ["theta", "z"]}, step_size=loop["step"], stop_time=loop["stop"],
                       start={"plant": loop["x0"]})
    compare(htauv_model, loop["python"], run["plant.theta"], run["plant.z"], 1)


# ---------------------------------------------------------------------------------------------- refusals


@pytest.fixture
def raw(fmi2_fmu, tmp_path):
    from fmu_support import LogCapture, open_instance

    log = LogCapture()
    fmu = open_instance(fmi2_fmu, "cs", log)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    from fmpy import read_model_description

    vr = {v.name: v.valueReference for v in read_model_description(fmi2_fmu).modelVariables}
    yield fmu, log, vr
    fmu.freeInstance()


def set_measurements(fmu, vr, settings, values=None) -> None:
    names = list(settings.estimator.measurements)
    fmu.setReal([vr[n] for n in names], list(values) if values is not None else [0.0] * len(names))


def test_a_baked_setting_is_refused_and_the_instance_stays_usable(raw, settings):
    fmu, log, vr = raw
    with pytest.raises(FMICallException):
        fmu.setReal([vr["baked.mpc.horizon"]], [20.0])
    assert any("'baked.mpc.horizon' is baked into this FMU at export (value 40)" in m for m in log.errors())
    set_measurements(fmu, vr, settings, [5.0, 0.0, 0.0, 0.0, 0.0])
    fmu.doStep(0.0, settings.mpc.sample_time)
    assert fmu.getInteger([vr["qp_status"]]) == [int(QpStatus.SOLVED)]


def test_a_non_finite_measurement_is_a_dropout(raw, settings):
    fmu, _, vr = raw
    set_measurements(fmu, vr, settings, [5.0, float("nan"), float("inf"), 0.0, 0.0])
    fmu.doStep(0.0, settings.mpc.sample_time)
    assert fmu.getInteger([vr["dropouts"]]) == [2]
    assert np.isfinite(fmu.getReal([vr["delta_cmd"], vr["piston_speed_cmd"]])).all()


def test_an_unknown_mode_is_refused(raw, settings):
    fmu, log, vr = raw
    set_measurements(fmu, vr, settings)
    fmu.setInteger([vr["mode"]], [17])
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, settings.mpc.sample_time)
    assert any("unknown mode" in m for m in log.errors())


def test_an_unconnected_measurement_and_a_wrong_step_are_refused(raw, settings):
    fmu, log, vr = raw
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 2 * settings.mpc.sample_time)
    assert any("communicationStepSize must be the sample time 0.5 s" in m for m in log.errors())
    fmu.reset()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([vr["z"]], [5.0])
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, settings.mpc.sample_time)
    assert any("the input 'theta' was never set: connect it to the plant's output of that name" in m
               for m in log.errors())


def test_a_controller_of_other_settings_is_refused(fmi2_fmu, htauv_model):
    other = load_settings(mpc={"sample_time": 1.0})
    with pytest.raises(ParameterError, match="samples every 0.5 s; the settings' 'mpc.sample_time' is 1 s"):
        FmuController(fmi2_fmu, htauv_model, other)
    with pytest.raises(FMUError, match="does not exist"):
        FmuController(fmi2_fmu.with_name("none.fmu"), htauv_model)


def test_settings_the_core_cannot_bake_are_refused_naming_the_setting(tmp_path, capsys):
    from htauv_cli.main import main

    bad = tmp_path / "ltv.toml"
    bad.write_text('[mpc]\nmode = "ltv"\n')
    assert main(["fmu", "build", "--controller", "--settings", str(bad), "--out", str(tmp_path / "m.fmu")]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "The 'mpc.mode' setting cannot be baked into the C core" in err[0]
    assert not (tmp_path / "m.fmu").exists()


def test_fmu_ssp_command_connects_the_loop_and_prints_the_ecos_command(plant_fmu, fmi2_fmu, tmp_path, capsys):
    from htauv_cli.main import main

    out = tmp_path / "loop.ssp"
    assert main(["fmu", "ssp", "--plant", str(plant_fmu), "--controller", str(fmi2_fmu), "--stop-time", "60",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"ecos simulate --path {out} --stepSize 0.5 --stopTime 60.0 --parameterSet start" in text
    csv, _ = run_ecos(out, step_size=0.5, stop_time=60.0)
    assert csv["time"][-1] == pytest.approx(60.0)
    assert main(["fmu", "ssp", "--plant", str(plant_fmu), "--controller", str(fmi2_fmu), "--computational-delay",
                 "none", "--out", str(tmp_path / "other.ssp")]) != 0
    assert "was built with a computational delay of 1 sample(s); --computational-delay is 'none'" in \
        capsys.readouterr().err


def test_htauv_cosim_flies_the_controller_fmu_against_both_plants(plant_fmu, fmi2_fmu, tmp_path, capsys):
    import json

    from htauv_cli.main import main

    assert main(["cosim", "--fmu", str(plant_fmu), "--controller-fmu", str(fmi2_fmu), "--cycles", "1", "--no-noise",
                 "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "difference.json").read_text())
    # the plant FMU's RK4 step is CasADi's (bit-identical), so the controller FMU flies both alike
    assert max(report["max_difference_of_input_range"].values()) <= PARITY
    assert report["status"] == {"fmu": "completed", "casadi": "completed"}
