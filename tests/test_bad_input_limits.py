"""What the command-line corpus (``tests/test_bad_input.py``) cannot show alone: the checks made before the
first run are sound (every value a campaign that passes them can draw is valid), the limits hold in
the Python API, a plan of hover legs alone flies everywhere, a campaign whose every run fails exits 1,
and what CasADi prints is held back."""

from __future__ import annotations

import math
import sys
import warnings

import numpy as np
import pytest
from bad_input_campaign_cases import CAMPAIGN_FILES

from controller.campaign import campaign_from_dict, case_values, load_campaign, replay_run, run_campaign
from controller.campaign.distributions import U_EDGE, Range, parse_distribution
from controller.campaign.limits import MAX_RUNS
from controller.campaign.store import read_rows
from htauv_cli.main import main
from plant import GliderModel, load_params
from plant.errors import HtauvError, ParameterError, TrimError
from plant.library_output import LibraryOutput, library_output
from plant.params import replace_params, with_values
from plant.trim import hover, steady_glide, steady_level
from plant.water import check_water_column

KEY_FILES = sorted(name for name in CAMPAIGN_FILES if name.startswith("ck_"))
"""The corpus's campaign files with one key of a wrong type or value (``tests/bad_input_campaign_cases.py``)."""


@pytest.mark.parametrize("name", KEY_FILES)
def test_every_campaign_key_with_a_bad_value_is_refused_by_the_api(name, tmp_path):
    path = tmp_path / name
    path.write_text(str(CAMPAIGN_FILES[name]), encoding="utf-8")
    with pytest.raises(HtauvError) as info:
        load_campaign(path)
    assert isinstance(info.value, ValueError) and name in str(info.value)


BASE = {"runs": 4, "sampling": "random", "mission": {"cycles": 1, "shallow_depth": 2.0, "deep_depth": 6.0},
        "controllers": {"MPC": {"kind": "mpc"}}}
"""A campaign's keys besides its quantities."""

DRAWS = 400
"""Runs drawn to check that a campaign that passes the checks draws only valid parameter sets."""


@pytest.mark.parametrize("table, valid", [
    ({"distribution": "normal", "std": 30.0}, Range()),
    ({"distribution": "lognormal", "median": 6.0, "sigma": 2.0}, Range(0.0, low_open=True)),
    ({"distribution": "lognormal", "median": -6.0, "sigma": 2.0}, Range()),
    ({"distribution": "uniform", "low": -1.0, "high": 3.0}, Range()),
    ({"distribution": "normal", "mean": 0.5, "std": 2.0, "truncate": True}, Range(0.0, 1.0, low_open=True)),
])
def test_the_extremes_bound_every_draw_and_no_draw_is_infinite(table, valid):
    dist = parse_distribution(table, "q", 1.0, valid)
    low, high = dist.extremes()
    u = np.r_[0.0, U_EDGE, np.random.default_rng(3).random(2000), 1.0 - U_EDGE]
    values = dist.ppf(u)
    assert np.all(np.isfinite(values)) and np.all(values >= low) and np.all(values <= high)
    assert values[0] == low == values[1] and values[-1] == high  # u = 0 draws as U_EDGE
    assert all(valid.contains(float(v)) for v in (low, high))


def _spec(uncertain: dict, **extra) -> object:
    return campaign_from_dict({**BASE, **extra, "uncertain": uncertain}, "limits.toml")


@pytest.mark.parametrize("uncertain", [
    # each near the other's range, never across it: every pair of draws is ordered
    {"hydrodynamics": {"fit_speed_min": {"distribution": "uniform", "low": 0.1, "high": 1.0},
                       "fit_speed_max": {"distribution": "uniform", "low": 1.1, "high": 2.0}}},
    {"hydrodynamics": {"stall_angle": {"distribution": "uniform", "low": 0.21, "high": 0.5},
                       "stall_width": {"distribution": "uniform", "low": 0.05, "high": 1.0}}},
    {"piston": {"stroke_min": {"distribution": "uniform", "low": -0.06, "high": -0.01},
                "stroke_max": {"distribution": "uniform", "low": 0.01, "high": 0.08}},
     "environment": {"density_gradient": {"distribution": "uniform", "low": -10.0, "high": 10.0}}},
])
def test_a_campaign_that_passes_the_checks_draws_only_valid_parameter_sets(uncertain):
    spec = _spec(uncertain)
    for run_id in range(DRAWS):
        values = case_values(spec, run_id)
        changes: dict = {}
        for name, value in values.items():
            section, _, key = name.partition(".")
            changes.setdefault(section, {})[key] = value
        replace_params(spec.params, **changes)  # raises if a drawn set were invalid


@pytest.mark.parametrize("uncertain, match", [
    ({"hydrodynamics": {"fit_speed_min": {"distribution": "uniform", "low": 0.1, "high": 1.2},
                        "fit_speed_max": {"distribution": "uniform", "low": 1.1, "high": 2.0}}},
     r"fit_speed_min' = 1\.2, .*fit_speed_max' = 1\.1 \(together"),
    ({"hydrodynamics": {"stall_angle": {"distribution": "uniform", "low": 0.21, "high": 1.2},
                        "stall_width": {"distribution": "uniform", "low": 0.05, "high": 0.5}}},
     r"stall_angle' = 1\.2, .*stall_width' = 0\.5 \(together.*must be at most pi/2"),
    ({"environment": {"rho": {"distribution": "uniform", "low": 100.0, "high": 1025.0},
                      "density_gradient": -10.0}}, r"rho' uniform \[100, 1025\] distribution, which reaches 100"),
])
def test_values_valid_alone_but_not_together_are_refused_naming_them(uncertain, match):
    with pytest.raises(ParameterError, match=match):
        _spec(uncertain, mission={"cycles": 1, "shallow_depth": 2.0, "deep_depth": 20.0})


def test_a_rule_of_three_parameters_is_checked_at_every_corner():
    """The hull's volume at depth, 1 - kappa p(z) + beta T' z, ties three parameters: at 5000 m every pair
    of their extremes (the third at its median) leaves a quarter of the volume, the corner of all three
    none (1 - 0.503 - 0.5)."""
    uncertain = {"body": {"compressibility": {"distribution": "uniform", "low": 0.0, "high": 1e-8},
                          "thermal_expansion": {"distribution": "uniform", "low": -1e-4, "high": 0.0}},
                 "environment": {"temperature_gradient": {"distribution": "uniform", "low": 0.0, "high": 1.0}}}
    _spec(uncertain, mission={"cycles": 1, "shallow_depth": 2.0, "deep_depth": 4000.0})  # 1 - 0.402 - 0.4 > 0
    with pytest.raises(ParameterError, match=r"compressibility' = 1e-08, .*thermal_expansion' = -0\.0001, "
                                             r".*temperature_gradient' = 1 \(together.*no volume left"):
        _spec(uncertain, mission={"cycles": 1, "shallow_depth": 2.0, "deep_depth": 5000.0})


def test_with_values_checks_as_replace_params_does():
    p = load_params("htauv")
    assert with_values(p, {"hydrodynamics.KM": -100.0}) == replace_params(p, hydrodynamics={"KM": -100.0})
    stratified = replace_params(p, environment={"density_table": [[20.0, 1026.0], [50.0, 1027.0]]})
    changed = with_values(stratified, {"environment.density_table[2].density": 1030.0})
    assert changed.environment.density_table == ((20.0, 1026.0), (50.0, 1030.0))
    for values, match in [({"piston.stroke_max": -0.01}, "must contain d_p = 0"),
                          ({"environment.density_table[2].depth": 10.0}, "must increase"),
                          ({"environment.density_table[3].depth": 10.0}, "unknown parameter"),
                          ({"hydrodynamics.KM": math.inf}, "'hydrodynamics.KM'"),
                          ({"hydrodynamics.form": 1.0}, "unknown parameter")]:
        with pytest.raises(ParameterError, match=match):
            with_values(stratified, values)


def test_the_water_column_is_checked_down_to_the_depth_reached():
    P = {s.name: s.value for s in GliderModel(load_params("htauv")).parameter_specs}
    check_water_column({**P, "environment.density_gradient": -10.0}, 0, 100.0, "a test")  # 25 kg/m^3 at 100 m
    with pytest.raises(ParameterError, match=r"not physical at 10[23]\.\d+ m: .*density_gradient' = -10 kg/m\^4"):
        check_water_column({**P, "environment.density_gradient": -10.0}, 0, 110.0, "a test")
    with pytest.raises(ParameterError, match=r"no volume left at .*'body.compressibility' = 1e-07"):
        check_water_column({**P, "body.compressibility": 1e-7}, 0, 11000.0, "a test")


def test_trims_refuse_a_depth_without_water_and_name_absurd_parameters():
    steep = GliderModel(replace_params(load_params("htauv"), environment={"density_gradient": -10.0}))
    for trim in (lambda: steady_glide(steep, glide_angle=0.44, piston=0.05, depth=200.0),
                 lambda: hover(steep, 200.0), lambda: steady_level(steep, 200.0, 1.0)):
        with pytest.raises(ParameterError, match="'environment.density_gradient' = -10"):
            trim()
    assert hover(steep, 0.0).residual < 1e-9  # at the surface the water is as in the base set
    huge = GliderModel(replace_params(load_params("htauv"), body={"displaced_mass": 1e300}))
    with pytest.raises(ParameterError, match=r"'body.displaced_mass' = 1e\+300 kg is of a magnitude"):
        hover(huge, 10.0)
    with pytest.raises(TrimError, match="no steady glide at a glide angle of 5.00 deg"):  # no absurd value: as ever
        steady_glide(GliderModel(load_params("htauv")), glide_angle=math.radians(5.0), piston=0.05)


def test_what_a_library_prints_is_held_and_warned_once():
    out, err = sys.stdout, sys.stderr
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(RuntimeError), library_output():
            print("CVODES: the corrector convergence test failed")
            print("mxstep steps taken", file=sys.stderr)
            raise RuntimeError("the integration failed")
        with library_output():
            pass
    assert sys.stdout is out and sys.stderr is err
    assert [w.category for w in caught] == [LibraryOutput]
    assert str(caught[0].message) == "CVODES: the corrector convergence test failed | mxstep steps taken"


@pytest.mark.parametrize("call, match", [
    (lambda spec, out: run_campaign(spec, out, runs=MAX_RUNS + 1), r"--runs 10000001 exceeds the most runs"),
    (lambda spec, out: run_campaign(spec, out, workers=10 ** 9), r"--workers must be at most"),
    (lambda spec, out: replay_run(spec, 10 ** 20, out), r"--replay must be below 10000000"),
    (lambda spec, out: case_values(spec, MAX_RUNS), r"A run id must be below 10000000"),
])
def test_counts_are_refused_before_anything_is_allocated(tmp_path, call, match):
    spec = campaign_from_dict(BASE, "counts.toml")
    with pytest.raises(HtauvError, match=match):
        call(spec, tmp_path / "out")
    assert not (tmp_path / "out").exists()


HOVERS = """name = "hovers"
[start]
depth = 10.0
[[legs]]
kind = "hover"
depth = 10.0
duration = 20.0
"""


@pytest.fixture(scope="module")
def hover_campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hovers")
    (folder / "hovers.toml").write_text(HOVERS, encoding="utf-8")
    (folder / "campaign.toml").write_text('runs = 1\n[mission]\nkind = "plan"\nplan = "hovers.toml"\n'
                                          '[controllers.MPC]\nkind = "mpc"\n', encoding="utf-8")
    return folder


def test_a_plan_of_hover_legs_alone_flies_in_a_campaign_and_its_replay(hover_campaign, tmp_path, capsys):
    assert main(["campaign", str(hover_campaign / "campaign.toml"), "--executor", "serial",
                 "--out", str(tmp_path / "campaign")]) == 0
    assert read_rows(tmp_path / "campaign")["status"].to_pylist() == ["completed"]
    capsys.readouterr()
    assert main(["campaign", str(hover_campaign / "campaign.toml"), "--replay", "0",
                 "--out", str(tmp_path / "replay")]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "run 0, MPC: completed; no pitch set point" in captured.out
    assert (tmp_path / "replay" / "mission.png").is_file()


def test_a_plan_of_hover_legs_alone_flies_against_the_fmu(hover_campaign, built_fmu, htauv_model, tmp_path, capsys):
    fmu = built_fmu(htauv_model, 2, "cs")
    assert main(["cosim", "--fmu", str(fmu), "--plan", str(hover_campaign / "hovers.toml"),
                 "--out", str(tmp_path / "cosim")]) == 0
    assert "Traceback" not in capsys.readouterr().err


def test_a_campaign_whose_every_run_fails_exits_1_with_one_line(tmp_path, capsys):
    """A pitch-moment slope of -1e25 kg/rad: of magnitudes a float carries, but no plant survives a step."""
    path = tmp_path / "failing.toml"
    path.write_text('runs = 1\n[mission]\ncycles = 1\nshallow_depth = 2.0\ndeep_depth = 6.0\n'
                    '[controllers.MPC]\nkind = "mpc"\n[uncertain.hydrodynamics]\nKM = -1e25\n', encoding="utf-8")
    assert main(["campaign", str(path), "--executor", "serial", "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "htauv campaign: error: every run failed (1 of 1)" in err
