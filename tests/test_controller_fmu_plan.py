"""The survey plan's legs in the no-Python loop (check 2): the controller FMU built with the plan's phases,
the legs' modes and set points from a schedule FMU recorded from one Python run
(:mod:`fmu.controller.schedule`), plant, controller and schedule in one SSP archive flown by ecos and libcosim
and compared with that Python run (the same plant FMU, the same one-step computational delay, no noise).
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from controller.missions.closed_loop import run_mission
from controller.missions.plan import load_plan
from controller.missions.plan_flight import PlanMission
from controller.mpc.controller import MpcController
from controller.settings import load_settings
from fmu.controller.build import build_controller_fmu
from fmu.controller.core import MODES
from fmu.controller.fmu_controller import FmuController
from fmu.controller.schedule import build_schedule_fmu, record_schedule
from fmu.cosim import FmuPlant
from fmu.ssp import Component, Connection, fmu_variables, loop_connections, write_ssp
from fmu.ssp_run import run_ecos, run_libcosim

ROOT = Path(__file__).resolve().parents[1]
SURVEY = ROOT / "examples" / "missions" / "survey.toml"

PITCH_TOLERANCE = 1e-6
"""Largest pitch difference (rad) of the no-Python loop from the Python loop (check 2)."""

DEPTH_TOLERANCE = 1e-4
"""Largest depth difference (m) of the no-Python loop from the Python loop (check 2)."""

PARITY = 1e-9
"""Largest command difference from the Python controller, as a fraction of each input's range (check 1)."""

DROPOUT = 0.02
"""Probability of a sensor dropout per signal and step in the parity run."""


@pytest.fixture(scope="module")
def settings():
    path = str(resources.files("controller.mpc.export").joinpath("core.toml"))
    return load_settings(path, mpc={"computational_delay": "one_step"})


@pytest.fixture(scope="module")
def plan():
    return load_plan(SURVEY)


@pytest.fixture(scope="module")
def survey(tmp_path_factory, built_fmu, htauv_model, settings, plan):
    """The SSP of plant, controller and schedule FMUs, and the Python run the schedule was recorded from."""
    folder = tmp_path_factory.mktemp("survey")
    plant_fmu = built_fmu(htauv_model, 2, "cs")
    controller_fmu = build_controller_fmu(htauv_model, folder / "mpc.fmu", settings=settings,
                                          mission=PlanMission(htauv_model, plan, settings))
    ctrl = MpcController(htauv_model, settings, PlanMission(htauv_model, plan, settings))
    with FmuPlant(plant_fmu) as plant:
        schedule, python = record_schedule(ctrl, plant=plant, noise=False)
    assert python.completed
    schedule_fmu = build_schedule_fmu(schedule, folder / "schedule.fmu")
    links = loop_connections(fmu_variables(plant_fmu), fmu_variables(controller_fmu), required=ctrl.measured)
    links += [Connection("schedule", n, "controller", n) for n in fmu_variables(schedule_fmu).outputs]
    x0 = dict(zip(htauv_model.state_names, map(float, ctrl.mission.initial_state())))
    stop = len(python.t) * ctrl.sample_time
    ssp = write_ssp(folder / "survey.ssp", [Component("plant", plant_fmu, x0), Component("controller", controller_fmu),
                                            Component("schedule", schedule_fmu)],
                    links, step_size=ctrl.sample_time, stop_time=stop)
    return {"ssp": ssp, "python": python, "schedule": schedule, "schedule_fmu": schedule_fmu, "x0": x0,
            "stop": stop, "step": ctrl.sample_time, "controller_fmu": controller_fmu}


def compare(model, python, theta: np.ndarray, z: np.ndarray, offset: int) -> None:
    n = len(python.t) - offset
    theta_dev = np.abs(theta[:n] - python.x[offset:, model.state_index("theta")]).max()
    z_dev = np.abs(z[:n] - python.x[offset:, model.state_index("z")]).max()
    assert theta_dev <= PITCH_TOLERANCE and z_dev <= DEPTH_TOLERANCE, (theta_dev, z_dev)


def test_the_schedule_holds_a_row_for_every_phase_change_of_the_run(survey):
    schedule, python = survey["schedule"], survey["python"]
    assert schedule.times[0] == 0.0 and all(np.diff(schedule.times) > 0)
    changes = np.count_nonzero(np.diff(python.log["phase"]) != 0)
    assert len(schedule.times) >= changes + 1  # a row per phase flown, and per new set points of one phase
    assert set(schedule.modes) <= set(MODES.values())
    assert schedule.at(python.t[-1]) == (schedule.modes[-1], schedule.setpoints[-1])


def test_the_schedule_fmu_gives_the_next_sample_s_row_after_each_step(survey):
    from fmpy import simulate_fmu

    schedule, step = survey["schedule"], survey["step"]
    res = simulate_fmu(str(survey["schedule_fmu"]), step_size=step, output_interval=step, stop_time=survey["stop"],
                       output=["mode"])
    # a row at t shows the outputs of the step that ended there: the row in force at t + step
    expected = [schedule.at(t + step)[0] for t in res["time"][:-1]]
    np.testing.assert_array_equal(res["mode"][1:], expected)
    assert res["mode"][0] == schedule.modes[0]


def test_ecos_simulate_flies_the_survey_legs_of_the_python_loop(survey, htauv_model):
    csv, _ = run_ecos(survey["ssp"], step_size=survey["step"], stop_time=survey["stop"])
    compare(htauv_model, survey["python"], csv["plant.theta"], csv["plant.z"], 0)


@pytest.mark.skipif(sys.version_info < (3, 11), reason="libcosimpy >= 0.0.6 needs Python >= 3.11 (see "
                                                        "test_fmu_importers)")
def test_libcosim_flies_the_same_survey(survey, htauv_model):
    run = run_libcosim(survey["ssp"], {"plant": ["theta", "z"]}, step_size=survey["step"], stop_time=survey["stop"],
                       start={"plant": survey["x0"]})
    compare(htauv_model, survey["python"], run["plant.theta"], run["plant.z"], 1)


def test_fmu_commands_replaying_the_survey_are_the_python_controller_s(survey, htauv_model, settings, plan):
    """Check 1 (the FMU half) on the survey: the FMU given the Python run's modes and set points step by step,
    with noise and 2 % dropouts, commands as the Python controller to 1e-9 of each input's range."""
    noisy = {"rk4_step": 0.05, "seed": 5, "dropout": DROPOUT}
    schedule, python = record_schedule(MpcController(htauv_model, settings, PlanMission(htauv_model, plan, settings)),
                                       **noisy)
    assert python.completed
    with FmuController(survey["controller_fmu"], htauv_model, settings, PlanMission(htauv_model, plan, settings),
                       schedule=schedule) as ctrl:
        run = run_mission(ctrl, **noisy)
    n = min(len(run.t), len(python.t))
    assert n >= len(python.t) - 1 and ctrl.dropouts > 0
    lo, hi = htauv_model.input_bounds
    dev = (np.abs(run.u[:n] - python.u[:n]) / np.where(hi > lo, hi - lo, 1.0)).max(axis=0)
    assert dev.max() <= PARITY, dict(zip(htauv_model.input_names, dev))


def test_htauv_mission_flies_the_plan_with_the_controller_fmu_in_the_mpc_s_place(survey, tmp_path, capsys):
    """FmuController in the Python engine: leg by leg, the phases judged in Python on the FMU's navigation
    outputs (one sample after the step)."""
    import csv

    from htauv_cli.main import main

    assert main(["mission", str(SURVEY), "--controller-fmu", str(survey["controller_fmu"]), "--no-baselines",
                 "--out", str(tmp_path)]) == 0
    assert "MPC: completed" in capsys.readouterr().out
    with (tmp_path / "legs.csv").open() as fh:
        legs = {row["leg"] for row in csv.DictReader(fh)}
    assert len(legs) == len(np.unique(survey["python"].log["leg"]))
