"""Co-simulation (check 4): the MPC against the FMU reproduces the MPC against the CasADi plant.

On a two-cycle mission with the same measurement noise: the same phase switch times (within one sample)
and inputs within 1e-4 of their range, for FMI 2.0 and FMI 3.0 Co-Simulation FMUs, with the MPC's QP
solved to 1e-8 and the CasADi plant on CVODES. With the MPC's default QP tolerance (1e-4, polished) the solver's
early termination amplifies the plants' integration differences (RK4 at the FMU's step against CVODES)
to a few 1e-4 of the input range -- the CasADi closed loop differs from itself by as much when only its
integrator tolerance is tightened -- so at the default tolerance the check compares the FMU with the
CasADi plant on the FMU's own RK4 step, which isolates the FMU from integration error.
Both closed loops are the one master loop (:func:`controller.missions.closed_loop.run_mission`) over two plants;
on the RK4 plant of the FMU's own step they produce identical logs. Also: the master drives any object
with the controller interface, and its error paths.

Mission plans: the survey of ``examples/missions/survey.toml`` (glides, a descent, level flight on the
thrusters, a hover, the climb to the surface) flown by the MPC against the FMU ends its legs at the same
samples as against the CasADi plant on the FMU's RK4 step, with the inputs within 1e-6 of their range
(identical in practice); ``htauv cosim --plan`` writes both runs and their leg events.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from fmu_support import fmu_variant as built_fmu

from controller.missions.closed_loop import STATUS_PLANT_FAILURE, compare, run_mission
from controller.missions.plan import load_plan
from controller.missions.plan_flight import PlanMission
from controller.modes.phases import Phase
from controller.mpc.controller import MpcController
from controller.settings import load_settings
from fmu.cosim import FmuPlant
from fmu.errors import FMUError, FMUStepError
from htauv_cli.cmd_cosim import leg_end_times
from htauv_cli.main import main
from plant.errors import ParameterError, PlantStepError

INPUT_TOLERANCE = 1e-4
"""Largest input difference, as a fraction of each input's range (acceptance check 4)."""

QP_TOLERANCE = 1e-8
"""OSQP eps_abs and eps_rel of the MPC in the check-4 runs."""

DEFAULT_QP_INPUT_TOLERANCE = 2e-3
"""Largest input difference (fraction of range) with the MPC's default QP tolerance."""

SEED = 3

ROOT = Path(__file__).resolve().parents[1]
SURVEY = ROOT / "examples" / "missions" / "survey.toml"
"""The reference mission plan."""

PLAN_INPUT_TOLERANCE = 1e-6
"""Largest input difference of a plan flown against the FMU and against the CasADi plant on the FMU's RK4
step, as a fraction of each input's range, with the QP solved to :data:`QP_TOLERANCE`."""

SHORT_PLAN = """name = "short survey"
[start]
depth = 0.0
rest = true
[envelope]
top = 0.0
bottom = 20.0
[[legs]]
kind = "glide"
cycles = 1
shallow_depth = 3.0
deep_depth = 12.0
[[legs]]
kind = "descend"
depth = 8.0
[[legs]]
kind = "inspect"
depth = 8.0
speed = 1.0
distance = 40.0
[[legs]]
kind = "hover"
depth = 8.0
duration = 20.0
[[legs]]
kind = "surface"
"""
"""Every kind of leg in a quarter of the survey's time (264 s), for the command-line run."""


@pytest.fixture(scope="module")
def settings():
    return load_settings(mission={"cycles": 2}, mpc={"osqp": {"eps_abs": QP_TOLERANCE, "eps_rel": QP_TOLERANCE}})


@pytest.fixture(scope="module")
def casadi_run(htauv_model, settings):
    return run_mission(MpcController(htauv_model, settings), noise=True, seed=SEED)


def fmu_run(path, ctrl, **kwargs):
    """The controller against the FMU through the one closed-loop master."""
    with FmuPlant(path) as plant:
        return run_mission(ctrl, plant=plant, **kwargs)


def switch_times(t, phase):
    return t[1:][phase[1:] != phase[:-1]]


def input_difference(model, a, b):
    lo, hi = model.input_bounds
    n = min(a.t.size, b.t.size)
    return np.abs(a.u[:n] - b.u[:n]) / (hi - lo)


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_mpc_against_the_fmu_reproduces_the_casadi_closed_loop(tmp_path_factory, htauv_model, settings,
                                                                casadi_run, fmi_version):
    m = htauv_model
    ctrl = MpcController(m, settings)
    res = fmu_run(built_fmu(tmp_path_factory, m, fmi_version, "cs"), ctrl, seed=SEED)
    ref = casadi_run
    assert res.completed and ref.completed
    assert abs(res.t.size - ref.t.size) <= 1
    sw_fmu, sw_ref = switch_times(res.t, res.log["phase"]), switch_times(ref.t, ref.log["phase"])
    assert len(sw_fmu) == len(sw_ref) == 3  # dive -> climb -> dive -> climb of two cycles
    assert np.max(np.abs(sw_fmu - sw_ref)) <= ref.sample_time
    rel = input_difference(m, res, ref).max(axis=0)
    assert rel.max() <= INPUT_TOLERANCE, dict(zip(m.input_names, rel))
    # the controller's log is kept, as in the CasADi closed loop
    assert set(ref.log) == set(res.log)
    diff = compare(res, ref, ["theta", "z"])
    assert diff["theta_rel"] < 1e-4 and diff["z_rel"] < 1e-4


def test_with_the_default_qp_tolerance_only_the_solver_floor_remains(tmp_path_factory, htauv_model):
    m = htauv_model
    settings = load_settings(mission={"cycles": 2})
    ref = run_mission(MpcController(m, settings), noise=True, seed=SEED)
    res = fmu_run(built_fmu(tmp_path_factory, m, 2, "cs"), MpcController(m, settings), seed=SEED)
    sw_fmu, sw_ref = switch_times(res.t, res.log["phase"]), switch_times(ref.t, ref.log["phase"])
    assert len(sw_fmu) == len(sw_ref) and np.max(np.abs(sw_fmu - sw_ref)) <= ref.sample_time
    assert input_difference(m, res, ref).max() <= DEFAULT_QP_INPUT_TOLERANCE


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_default_qp_tolerance_against_the_same_integrator(tmp_path_factory, htauv_model, fmi_version):
    m = htauv_model
    settings = load_settings(mission={"cycles": 2})
    path = built_fmu(tmp_path_factory, m, fmi_version, "cs")
    with FmuPlant(path, instance_name="probe") as probe:
        step = probe.fixed_step_size
    assert step == pytest.approx(0.05)
    ref = run_mission(MpcController(m, settings), noise=True, seed=SEED, rk4_step=step)
    res = fmu_run(path, MpcController(m, settings), seed=SEED)
    sw_fmu, sw_ref = switch_times(res.t, res.log["phase"]), switch_times(ref.t, ref.log["phase"])
    assert len(sw_fmu) == len(sw_ref) == 3
    assert np.max(np.abs(sw_fmu - sw_ref)) <= ref.sample_time
    assert input_difference(m, res, ref).max() <= INPUT_TOLERANCE


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_one_master_loop_gives_identical_logs_on_the_fmu_and_its_rk4_step(tmp_path_factory, htauv_model,
                                                                         fmi_version):
    """The FMU's Co-Simulation step is the CasADi RK4 step compiled, and both closed loops are the one
    master loop: the same controller against either plant logs the same numbers (all but wall time)."""
    m = htauv_model
    settings = load_settings(mission={"cycles": 1, "shallow_depth": 3.0, "deep_depth": 15.0})
    path = built_fmu(tmp_path_factory, m, fmi_version, "cs")
    ref = run_mission(MpcController(m, settings), seed=SEED, rk4_step=0.05)
    res = fmu_run(path, MpcController(m, settings), seed=SEED)
    assert res.completed and ref.completed and res.t.size == ref.t.size
    # bit for bit by construction: the FMU step is CasADi's C of the RK4 step the reference plant evaluates,
    # and the one deterministic controller sees the same numbers from both
    np.testing.assert_array_equal(res.u, ref.u)
    for name in ("z", "theta", "q", "V", "d_p", "delta"):
        np.testing.assert_array_equal(res[name], ref[name], err_msg=name)
    assert set(res.log) == set(ref.log)
    for name in res.log:
        if name != "solve_time":
            np.testing.assert_array_equal(res.log[name], ref.log[name], err_msg=name)


def test_rk4_reference_step_must_divide_the_sample_time(htauv_model):
    with pytest.raises(ParameterError, match=r"'rk4_step' argument must divide the sample time 0\.5 s\. Got 0\.3"):
        run_mission(MpcController(htauv_model, load_settings(mission={"cycles": 1})), rk4_step=0.3)


class HoldController:
    """The smallest controller: holds one input, reports what it measured."""

    name = "hold"
    sample_time = 0.5

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)
        self.seen = []
        self.done = False

    def step(self, t, y):
        self.seen.append((t, np.array(y)))
        self.done = t >= 9.5
        return self.u


HOLD = {"delta_cmd": 0.1, "piston_speed_cmd": 0.001, "thrust_cmd": 2.0}
"""Inputs the hold controller holds (rad, m/s, N)."""


def hold(model, **changes) -> list[float]:
    """The :data:`HOLD` inputs over the model's inputs, some changed by name."""
    values = {**HOLD, **changes}
    return [values[n] for n in model.input_names]


def test_master_drives_any_controller_and_writes_csv(tmp_path_factory, tmp_path, htauv_model):
    path = built_fmu(tmp_path_factory, htauv_model, 2, "cs")
    ctrl = HoldController(hold(htauv_model))
    res = fmu_run(path, ctrl, t_end=100.0, measured=("theta", "V"))
    assert res.completed and res.t.tolist() == [0.5 * k for k in range(20)]
    assert np.allclose(res.u, hold(htauv_model))
    assert ctrl.seen[3][1].tolist() == [res["theta"][3], res["V"][3]]
    out = res.to_csv(tmp_path / "run.csv")
    with out.open() as fh:
        header = next(csv.reader(fh))
    assert header[:3] == ["t [s]", "x [m]", "z [m]"] and "delta_cmd [rad]" in header and "alpha [rad]" in header
    assert {"thrust_cmd [N]", "thrust [N]", "P_propulsion [W]", "E_total [J]"} <= set(header)


def test_plant_errors_name_the_problem(tmp_path_factory, tmp_path, htauv_model):
    with pytest.raises(FMUError, match="does not exist"):
        FmuPlant(tmp_path / "missing.fmu")
    (tmp_path / "junk.fmu").write_bytes(b"not a zip")
    with pytest.raises(FMUError, match="is not a readable FMU"):
        FmuPlant(tmp_path / "junk.fmu")
    with pytest.raises(FMUError, match="has no Co-Simulation interface"):
        FmuPlant(built_fmu(tmp_path_factory, htauv_model, 2, "me"))
    with FmuPlant(built_fmu(tmp_path_factory, htauv_model, 3, "cs")) as plant:
        with pytest.raises(FMUError, match="has no variable 'nope'"):
            plant.get(["nope"])
        plant.start()
        with pytest.raises(FMUError, match="fixed parameter body.static_mass .* cannot be set in step mode"):
            plant.set(["body.static_mass"], [70.0])


class _LateFmuPlant(FmuPlant):
    """An FMU plant whose clock falls behind the master's after 2 s: the FMU refuses that doStep."""

    def advance(self, u):
        if self.time >= 2.0:
            self.time += 1.0
        return super().advance(u)


def test_a_refused_fmu_step_ends_the_mission_as_a_plant_failure(tmp_path_factory, htauv_model, settings):
    with _LateFmuPlant(built_fmu(tmp_path_factory, htauv_model, 2, "cs")) as plant:
        plant.reset(None, settings.mpc.sample_time)
        plant.time += 1.0
        with pytest.raises(FMUStepError, match="doStep at t = 1.0 s failed") as info:
            plant.advance([0.0] * htauv_model.nu)
        assert isinstance(info.value, PlantStepError) and isinstance(info.value, FMUError)
        result = run_mission(MpcController(htauv_model, settings), plant=plant, t_end=5.0)
    assert result.failed and not result.completed
    assert result.status.startswith(f"{STATUS_PLANT_FAILURE} at t = 2 s: doStep at t = 3.0 s failed")
    assert result.t.size == 5


def test_master_refuses_bad_arguments(tmp_path_factory, htauv_model):
    m = htauv_model
    path = built_fmu(tmp_path_factory, m, 2, "cs")
    measured = ("z", "theta", "q", "d_p", "delta")
    zero = [0.0] * m.nu
    with pytest.raises(ParameterError, match="'t_end' argument must be at least one sample time"):
        fmu_run(path, HoldController(zero), t_end=0.1, measured=measured)
    with pytest.raises(ParameterError, match="noise_std must have 5 finite non-negative entries"):
        fmu_run(path, HoldController(zero), t_end=10.0, measured=measured, noise_std=[1.0])
    for name in m.input_names:
        with pytest.raises(ParameterError, match=rf"controller.step must return {m.nu} finite inputs \("
                                                 rf"{', '.join(m.input_names)}\)"):
            fmu_run(path, HoldController(hold(m, **{name: float("nan")})), t_end=10.0, measured=measured)
    with pytest.raises(ParameterError, match=f"controller.step must return {m.nu} finite inputs"):
        fmu_run(path, HoldController(zero[:-1]), t_end=10.0, measured=measured)
    with pytest.raises(ParameterError, match=f"x0 must have {m.nx} entries"):
        fmu_run(path, HoldController(zero), t_end=10.0, measured=measured, x0=[0.0])
    with pytest.raises(ParameterError, match="needs the measured outputs"):
        fmu_run(path, HoldController(zero), t_end=10.0)
    with pytest.raises(ParameterError, match="the plant has no output 'nope'"):
        fmu_run(path, HoldController(zero), t_end=10.0, measured=("nope",))

    class NoSample:
        def step(self, t, y):
            return zero

    with pytest.raises(ParameterError, match="'sample_time' must be a positive number"):
        fmu_run(path, NoSample(), t_end=10.0, measured=measured)


def test_cosim_command_writes_csv_figure_summary_and_difference(tmp_path_factory, tmp_path, htauv_model, capsys):
    path = built_fmu(tmp_path_factory, htauv_model, 3, "cs")
    out = tmp_path / "cosim"
    assert main(["cosim", "--fmu", str(path), "--cycles", "2", "--qp-tol", str(QP_TOLERANCE), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| quantity | MPC vs FMU | MPC vs CasADi |" in text and ": the same" in text
    for name in ("mission_mpc_vs_fmu.csv", "mission_mpc_vs_casadi.csv", "mission.png", "summary.md",
                 "difference.json"):
        assert (out / name).is_file(), name
    report = json.loads((out / "difference.json").read_text())
    assert report["phase_switch_times"]["fmu"] == report["phase_switch_times"]["casadi"]
    assert max(report["max_difference_of_input_range"].values()) <= INPUT_TOLERANCE


def test_cosim_command_errors(tmp_path_factory, tmp_path, htauv_model, slocum_model, capsys):
    assert main(["cosim", "--fmu", str(tmp_path / "none.fmu"), "--out", str(tmp_path)]) == 2
    assert "does not exist" in capsys.readouterr().err
    slocum = built_fmu(tmp_path_factory, slocum_model, 3, "cs")
    assert main(["cosim", "--fmu", str(slocum), "--out", str(tmp_path)]) == 2
    assert "does not match the 'htauv' model" in capsys.readouterr().err


# --------------------------------------------------------------------------- mission plans
@pytest.fixture(scope="module")
def plan_settings():
    return load_settings(mpc={"osqp": {"eps_abs": QP_TOLERANCE, "eps_rel": QP_TOLERANCE}})


def plan_controller(model, settings, plan):
    return MpcController(model, settings, PlanMission(model, plan, settings))


@pytest.fixture(scope="module")
def survey_casadi_run(htauv_model, plan_settings):
    """The survey against the CasADi plant on fixed-step RK4 of the FMU's step: the run and its leg events."""
    ctrl = plan_controller(htauv_model, plan_settings, load_plan(SURVEY))
    res = run_mission(ctrl, rk4_step=0.05, noise=True, seed=SEED)
    return res, list(ctrl.mission.events)


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_the_survey_against_the_fmu_ends_its_legs_as_against_casadi(tmp_path_factory, htauv_model, plan_settings,
                                                                     survey_casadi_run, fmi_version):
    m = htauv_model
    plan = load_plan(SURVEY)
    path = built_fmu(tmp_path_factory, m, fmi_version, "cs")
    with FmuPlant(path, instance_name="probe") as probe:
        assert probe.fixed_step_size == 0.05  # the reference's RK4 step
    ctrl = plan_controller(m, plan_settings, plan)
    res = fmu_run(path, ctrl, noise=True, seed=SEED)
    ref, ref_events = survey_casadi_run
    assert res.completed and ref.completed, (res.status, ref.status)
    ends, ref_ends = leg_end_times(ctrl.mission.events), leg_end_times(ref_events)
    assert len(ends) == len(plan.legs) == 5
    assert ends == ref_ends  # the same samples
    assert ctrl.mission.events == ref_events  # every start, turn, settling and end
    assert res.t.size == ref.t.size
    rel = input_difference(m, res, ref).max(axis=0)
    assert rel.max() <= PLAN_INPUT_TOLERANCE, dict(zip(m.input_names, rel))
    # the run flies every mode: level flight on the thrusters and the hover among the glides
    phases = set(res.log["phase"].astype(int))
    assert {int(Phase.DIVE), int(Phase.CLIMB), int(Phase.LEVEL), int(Phase.HOVER)} <= phases
    assert res["thrust"].max() > 1.0 and res["E_propulsion"][-1] > 0.0  # N, J
    diff = compare(res, ref, ["theta", "z", "E_total"])
    assert max(diff["theta_rel"], diff["z_rel"], diff["E_total_rel"]) <= PLAN_INPUT_TOLERANCE


def test_cosim_command_flies_a_plan_and_writes_the_leg_events(tmp_path_factory, tmp_path, htauv_model, capsys):
    path = built_fmu(tmp_path_factory, htauv_model, 2, "cs")
    plan = tmp_path / "short.toml"
    plan.write_text(SHORT_PLAN)
    out = tmp_path / "cosim"
    assert main(["cosim", "--fmu", str(path), "--plan", str(plan), "--qp-tol", str(QP_TOLERANCE),
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "plan 'short survey': 5 legs (glide, descend, inspect, hover, surface)" in text
    assert text.count(": the same") == 2  # phase switches and leg ends
    for name in ("mission_mpc_vs_fmu.csv", "mission_mpc_vs_casadi.csv", "mission.png", "summary.md",
                 "difference.json", "leg_events.csv"):
        assert (out / name).is_file(), name
    report = json.loads((out / "difference.json").read_text())
    ends = report["leg_end_times"]
    assert len(ends["fmu"]) == 5 and ends["fmu"] == ends["casadi"]
    assert report["leg_events"]["fmu"] == report["leg_events"]["casadi"]
    assert report["status"] == {"fmu": "completed", "casadi": "completed"}
    assert max(report["max_difference_of_input_range"].values()) <= PLAN_INPUT_TOLERANCE
    assert set(report["max_difference_of_input_range"]) == set(htauv_model.input_names)
    with (out / "leg_events.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert {r["run"] for r in rows} == {"fmu", "casadi"}
    ends_csv = [float(r["t [s]"]) for r in rows if r["run"] == "fmu" and r["event"] == "end"]
    assert ends_csv == ends["fmu"]
    assert [r["kind"] for r in rows if r["run"] == "fmu" and r["event"] == "start"] == [
        "glide", "descend", "inspect", "hover", "surface"]
    assert "leg ends at" in (out / "summary.md").read_text()
