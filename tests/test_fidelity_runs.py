"""Runs from rest, excursion reports, and the commands that use them (issue checks 3 and 7).

Check 3: ``simulate`` from rest with the piston driven to +0.05 m reaches the same steady glide as the
elevator study's default start (to 1e-6); the result reports the excursion outside the fitted range.
Check 7: the FMU exposes the new parameters; its Co-Simulation step is CasADi's RK4 step bit for bit, also
from its new default start at rest and with a tunable current changed during the run.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from fmu.cosim import FmuPlant
from fmu.export import default_start, is_tunable
from htauv_cli.main import main
from plant import load_params
from plant.elevator_study import run_study
from plant.params import replace_params
from plant.simulate import CasadiPlant, simulate
from plant.trim import steady_glide

GLIDE_TOL = 1e-6
"""Check 3: the glide reached from rest against the study's default start (SI units)."""
DEFLECTIONS_DEG = (0.0, 10.0)
@pytest.fixture(scope="module")
def studies(htauv_model):
    return {start: run_study(htauv_model, piston=0.05, deflections_deg=DEFLECTIONS_DEG, duration=300.0,
                             from_rest=start == "rest") for start in ("glide", "rest")}


def test_without_the_separated_flows_munk_correction_the_vehicle_deep_stalls_from_rest(htauv_model):
    # What KMsep is for: with the whole Munk moment kept past the stall (m_f3 - m_f1 = 130 kg, wing plate and
    # hulls) it outweighs the cross-flow moment once the flow has separated, and the vehicle released from rest
    # descends steadily at an angle of attack past the stall blend, where the elevator has no authority.
    # The preset's KMsep (the stalled plate's share and the hulls' separated after-body) lets it pitch over.
    h = htauv_model.params.hydrodynamics
    assert h.KMsep < 0.0
    full_munk = htauv_model.with_params(replace_params(htauv_model.params, hydrodynamics={"KMsep": 0.0}))
    for model, stalls in ((full_munk, True), (htauv_model, False)):
        final = run_study(model, piston=0.05, deflections_deg=(10.0,), duration=300.0, from_rest=True)[0].final()
        if stalls:
            assert final["alpha"] > h.stall_angle + h.stall_width and 0.1 < final["V"] < 0.3
        else:
            assert abs(final["alpha"]) < h.fit_alpha_max and final["V"] > 0.5


def test_from_rest_reaches_the_studys_steady_glide(htauv_model, studies):
    for glide, rest in zip(studies["glide"], studies["rest"]):
        assert rest.result["d_p"][-1] == pytest.approx(math.copysign(0.05, -1 if rest.climb else 1), abs=1e-12)
        trim = steady_glide(htauv_model, piston=rest.result["d_p"][-1], elevator=rest.elevator, climb=rest.climb)
        for name in ("V", "theta", "alpha", "zeta"):
            assert rest.final()[name] == pytest.approx(glide.final()[name], abs=GLIDE_TOL), name
            assert rest.final()[name] == pytest.approx(trim[name], abs=GLIDE_TOL), name


def test_runs_report_their_excursion_outside_the_fitted_range(htauv_model, studies):
    h = htauv_model.params.hydrodynamics
    for run in studies["rest"]:
        ex = run.result.fitted_range
        # from rest the vehicle first sinks in heave: near 90 deg, at no speed
        assert ex.alpha_max > math.radians(80.0) and ex.speed_min == 0.0 and math.isnan(ex.speed_max)
        assert 10.0 < ex.time_outside < 100.0 and ex.time_alpha_outside <= ex.time_outside
        assert "outside the fitted range" in ex.describe() and ex.as_dict()["speed_max"] is None
    trim = steady_glide(htauv_model, glide_angle=math.radians(25), piston=0.05)
    inside = simulate(htauv_model, trim.x, np.arange(0.0, 60.5, 0.5), trim.u + np.array([0.02, 0.0, 0.0]))
    assert inside.fitted_range.inside and inside.fitted_range.alpha_range == h.fit_alpha_max
    assert inside.fitted_range.describe().startswith("within the fitted range")


def test_mpc_mission_from_rest(htauv_model):
    from controller.missions.closed_loop import run_mission
    from controller.mpc.controller import MpcController
    from controller.reports.mission import summary_table
    from controller.settings import load_settings

    ctrl = MpcController(htauv_model, load_settings(mission={"cycles": 1, "shallow_depth": 3.0, "deep_depth": 20.0,
                                                               "glide_angle": math.radians(35.0)}))
    result = run_mission(ctrl, x0=ctrl.mission.rest_state(), seed=1)
    s = result.summary()
    assert result.completed and s["solver_failures"] == 0
    assert s["elevator_sign_violation"] == 0.0 and s["depth_envelope_violation"] < 0.5
    assert s["fit_range_time_s"] > 0.0 and s["fit_range_speed_min"] == pytest.approx(0.0, abs=0.02)
    assert "time outside the fitted hydrodynamic range [s]" in summary_table([result])


def test_demo_from_rest_command(tmp_path, capsys):
    assert main(["demo", "--from-rest", "--duration", "60", "--deflections", "10", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "from rest, the piston driven to d_p = +-0.05 m" in out and "outside the fitted range" in out
    assert (tmp_path / "elevator_effect_dive_10deg.csv").stat().st_size > 0


def test_fit_hydro_writes_a_complete_parameter_file(tmp_path, capsys):
    from plant.hydro.fit import fit_hydro, read_hydro_table

    example = Path(__file__).resolve().parents[1] / "examples" / "data" / "hydro_cfd_table.csv"
    params_file = tmp_path / "fitted.toml"
    assert main(["fit-hydro", str(example), "--write-params", str(params_file), "--out", str(tmp_path / "o"),
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    fitted = load_params(params_file)
    assert data["munk"] == "subtract" and data["files"]["params"] == str(params_file)
    assert fitted.hydrodynamics.KM == pytest.approx(data["coefficients"]["KM"], rel=1e-15)
    assert fitted.hydrodynamics.Kq == load_params("htauv").hydrodynamics.Kq  # not in a steady table
    assert "munk 'subtract'" in params_file.read_text() and tomllib.loads(params_file.read_text())["body"]
    kept = fit_hydro(read_hydro_table(example), params=load_params("htauv"), munk="keep")
    assert kept.coefficients["KM"] > data["coefficients"]["KM"] + 60.0


# --- check 7: the FMU ----------------------------------------------------------------------------------------

NEW_TUNABLE = ("environment.rho", "environment.density_gradient", "environment.temperature_gradient",
               "environment.current_x", "environment.current_x_gradient", "environment.current_z",
               "body.compressibility", "body.thermal_expansion", "hydrodynamics.KD90", "hydrodynamics.KM90")
NEW_FIXED = ("hydrodynamics.stall_angle", "hydrodynamics.stall_width", "hydrodynamics.fit_alpha_max",
             "hydrodynamics.damping_speed", "hydrodynamics.reference_area", "piston.water_x", "piston.water_z")


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_fmu_exposes_the_new_parameters_and_starts_at_rest(built_fmu, htauv_model, fmi_version):
    from fmpy import read_model_description

    md = read_model_description(built_fmu(htauv_model, fmi_version, "cs"))
    by_name = {v.name: v for v in md.modelVariables}
    for name in NEW_TUNABLE:
        assert by_name[name].causality == "parameter" and by_name[name].variability == "tunable", name
        assert is_tunable(name)
    for name in NEW_FIXED:
        assert by_name[name].variability == "fixed", name
    assert "elevator.drag_form" not in by_name and "hydrodynamics.form" not in by_name  # structural
    assert is_tunable("environment.density_table[1].density") and not is_tunable("environment.density_table[1].depth")
    x0, u0 = default_start(htauv_model)
    np.testing.assert_array_equal(x0, htauv_model.rest_state())  # by construction: the start values are copies
    assert float(by_name["v1"].start) == 0.0 and float(by_name["d_p"].start) == 0.0 and not u0.any()


@pytest.mark.parametrize("fmi_version", (2, 3))
def test_fmu_from_rest_with_a_current_change_is_casadis_rk4_bit_for_bit(built_fmu, htauv_model, fmi_version):
    m = htauv_model
    u_dive = np.array([0.1, m.params.piston.max_speed, 2.0])  # and a little thrust
    with FmuPlant(built_fmu(m, fmi_version, "cs")) as fmu:
        ref = CasadiPlant(m, method="rk4", rk4_step=0.05)
        a, b = fmu.reset(None, 0.5), ref.reset(m.rest_state(), 0.5)
        names = list(m.state_names + m.output_names)
        # bit for bit by construction: the FMU's C is CasADi's code generation of the very expression graph
        # CasADi's virtual machine evaluates here, in the same order (-std=c99: no FMA contraction), same libm
        np.testing.assert_array_equal(a.take(names), b.take(names))
        p = m.p0.copy()
        for k in range(120):
            if k == 60:  # a tunable parameter during the run: a current sets in
                p[m.parameter_index("environment.current_x")] = 0.3
                fmu.set(["environment.current_x"], [0.3])
                ref.params = p
            a, b = fmu.advance(u_dive), ref.advance(u_dive)
            np.testing.assert_array_equal(a.take(names), b.take(names), err_msg=f"step {k}")  # as above
    assert a["V"] > 0.1 and b["x"] > 0.3 * 30.0  # it glides, and the current carried it


def test_model_assumptions_example_makes_the_readme_figures(tmp_path):
    """Check 8: the figures of the README's "Model and its assumptions" come from this script."""
    import subprocess

    script = Path(__file__).resolve().parents[1] / "examples" / "model_assumptions.py"
    proc = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, timeout=300,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    for name in ("hydro_all_angles.png", "from_rest.png", "water_column.png", "munk_fit.png", "pitch_damping.png"):
        assert (tmp_path / name).stat().st_size > 10_000, name
    assert "static slope" in proc.stdout and "from rest vs default" in proc.stdout
    readme = (script.parents[1] / "README.md").read_text(encoding="utf-8")
    section = readme.partition("## Model and its assumptions")[2].partition("\n## ")[0]
    for name in ("hydro_all_angles.png", "from_rest.png", "water_column.png", "munk_fit.png", "pitch_damping.png"):
        assert f"docs/figures/{name}" in section and (script.parents[1] / "docs" / "figures" / name).is_file()
