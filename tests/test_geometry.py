"""Coefficients from geometry (plant.geometry, ``htauv params from-geometry``): REMUS 100 against its
published table, the twin-hull vehicle's parameter set flying, and bad geometry files refused."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from htauv_cli.main import main
from plant import GliderModel
from plant.errors import ParameterError
from plant.geometry import estimate, from_geometry, load_geometry
from plant.geometry.empirical import spheroid_k_factors
from plant.geometry.hull import MyringHull
from plant.params import load_params, replace_params, save_params
from plant.trim import TRIM_RESIDUAL_TOL, steady_glide

ROOT = Path(__file__).resolve().parents[1]
REMUS = ROOT / "examples" / "vehicles" / "remus100_geometry.toml"
HTAUV = ROOT / "examples" / "vehicles" / "htauv_geometry.toml"
PISTON_SET_POINT = 0.048
"""m: the piston displacement of the shared 25 deg trims (tests/conftest.py)."""
QUADRATURE_TOL = 1e-9
"""Relative agreement of two quadratures of one integral (scipy's quad meets 1.5e-8 by default)."""
LEVER_TOL = 0.10
"""The elevator lever arm within 10 % of the elevators' station (issue's acceptance check)."""
CROSS_FLOW_TOL = 0.10
"""The cross-flow centre within 0.1 L of the projected area's centroid."""

# Published REMUS 100 coefficients: Prestero (2001), MIT/WHOI thesis, the table of nonlinear
# coefficients of ch. 4 (body axes at the CB, rho = 1030 kg/m^3, the same values as his appendix's
# simulation code). Each estimate is held to the factor its method warrants:
# exact-method terms (strip theory, Lamb's factors, the friction line) tightly, empirical ones loosely.
PUBLISHED = {
    "X_udot": -0.93,   # Prestero: Blevins' spheroid formula; here Lamb's k1 (Fossen 2021, eq. 8.73)
    "Z_wdot": -35.5,   # Prestero: strip theory with the fin-on-body sections, the same method
    "M_qdot": -4.88,
    "Z_qdot": -1.93,
    "X_uu": -1.62,     # Prestero: Hoerner's form-factor method on the wetted area, as here
    "M_qq": -9.40,     # Prestero: cross-flow strip integral without the Allen-Perkins factor
    "Z_ww": -131.0,
}
FACTORS = {"X_udot": 1.05, "Z_wdot": 1.02, "M_qdot": 1.05, "Z_qdot": 1.10, "X_uu": 1.20, "M_qq": 1.25}
"""Largest ratio estimate/published (or its inverse) per coefficient."""
ETA_FACTOR = 1.25
"""Z_ww divided by the Allen-Perkins eta (which Prestero's table leaves out) against the table."""
BODY_FACTOR = 1.6
"""The body's share of Z_uw and M_uw (total minus the fin term) against Prestero's: slender body to
Hopkins' station here, Hoerner's body-lift coefficient and the full Munk moment there."""
FIN_FACTOR = 1.05
"""Half the estimated fin force (one stern plane's area, as Prestero's table counts) against the table."""
FIN_MOMENT_FACTOR = 1.10
"""The same for the fin moment: the table's M_uudelta / Z_uudelta is 0.638 m, its x_fin 0.683 m."""


@pytest.fixture(scope="module")
def remus():
    return estimate(load_geometry(REMUS))


@pytest.fixture(scope="module")
def htauv():
    return from_geometry(HTAUV)


def _within(estimated: float, published: float, factor: float) -> bool:
    ratio = estimated / published
    return 1.0 / factor <= ratio <= factor


@pytest.mark.parametrize("name", sorted(FACTORS))
def test_remus_exact_methods_match_the_published_table(remus, name):
    assert _within(remus[name], PUBLISHED[name], FACTORS[name]), (remus[name], PUBLISHED[name])


def test_remus_cross_flow_differs_by_the_allen_perkins_factor(remus):
    eta = remus.extras["eta"]
    assert 0.60 < eta < 0.68  # L/D = 7.0 on the Allen-Perkins curve
    assert _within(remus["Z_ww"] / eta, PUBLISHED["Z_ww"], ETA_FACTOR)


def test_remus_body_and_fin_lift_against_the_table(remus):
    # Prestero: Z_uw -28.6, M_uw +24.0 (body lift, fin lift, Munk moment); fins Z_uudelta -9.64, M_uudelta -6.15
    body_z = remus["Z_uw"] - remus["Z_uudelta"]
    body_m = remus["M_uw"] - remus["M_uudelta"]
    assert _within(body_z, -28.6 + 9.64, BODY_FACTOR)
    assert _within(body_m, 24.0 + 6.15, BODY_FACTOR)
    assert _within(remus["Z_uudelta"] / 2, -9.64, FIN_FACTOR)
    assert _within(remus["M_uudelta"] / 2, -6.15, FIN_MOMENT_FACTOR)
    assert remus.extras["elevator_x"] == pytest.approx(-0.6827, abs=2e-3)  # Prestero's x_fin


def test_lamb_factors_at_the_sphere_and_the_long_limits():
    k1, k2, kp = spheroid_k_factors(1.0001, 1.0)
    assert (k1, k2) == pytest.approx((0.5, 0.5), rel=1e-3)
    assert kp == pytest.approx(0.0, abs=1e-3)
    k1, k2, _ = spheroid_k_factors(100.0, 1.0)
    assert k1 < 1e-3 and k2 == pytest.approx(1.0, rel=1e-3)


def test_hull_strip_added_mass_is_the_displaced_mass(remus):
    g = remus.geometry
    hull = MyringHull(g.hulls)
    assert remus.extras["hull_volume"] == pytest.approx(hull.volume, rel=QUADRATURE_TOL)
    e = g.elevators
    r = hull.radius(e.x + e.chord / 2)
    a = r + e.span
    fins = g.flow.rho * math.pi * (a ** 2 - r ** 2 + r ** 4 / a ** 2) * e.chord  # Prestero eq. 3.9, the pair
    assert remus["Z_wdot"] == pytest.approx(-g.flow.rho * hull.volume - fins, rel=QUADRATURE_TOL)
    # a midbody alone: a cylinder
    cylinder = MyringHull(type(g.hulls)(1, 0.0, 1.0, 0.2, 1e-9, 2.0, 1e-9, 0.0, 0.0, 0.0))
    assert cylinder.volume == pytest.approx(math.pi * 0.01, rel=1e-6)


def test_htauv_geometry_gives_a_parameter_set_that_flies(htauv, tmp_path):
    path = save_params(htauv.params, tmp_path / "p.toml", header=htauv.header)
    params = load_params(str(path))
    assert params == htauv.params
    model = GliderModel(params)
    for climb in (False, True):
        trim = steady_glide(model, glide_angle=math.radians(25.0), climb=climb,
                            piston=-PISTON_SET_POINT if climb else PISTON_SET_POINT)
        assert trim.residual < TRIM_RESIDUAL_TOL
        assert abs(trim["delta"]) < params.elevator.max_angle


def test_htauv_levers_and_centres_follow_the_stations(htauv):
    c = htauv.checks
    assert c["elevator_lever"] == pytest.approx(c["elevator_station"], rel=LEVER_TOL)
    length = htauv.estimate.geometry.hulls.length
    assert abs(c["cross_flow_centre"] - c["projected_area_centroid"]) < CROSS_FLOW_TOL * length
    assert 20.0 < c["hover_pitch_damping"] < c["hover_pitch_damping_without_eta"] < 50.0


def test_htauv_munk_moment_is_left_to_the_model(htauv):
    p, d = htauv.params, htauv.estimate
    munk = p.body.added_mass_z - p.body.added_mass_x
    assert p.hydrodynamics.KM + munk == pytest.approx(d["M_uw"], rel=1e-12)
    assert p.hydrodynamics.KM + munk < 0.0  # statically stable, as designed
    assert "hydrodynamics.KM" in htauv.estimated and "elevator.max_angle" in htauv.kept
    assert "hydrodynamics.KM: M_uw - (m_f3 - m_f1)" in htauv.header


def test_htauv_separated_flow_keeps_the_hulls_slender_body_moment_only(htauv):
    # past the stall the stalled plates' Munk share is gone (their normal force acts at mid-chord, in KM90) and
    # the hulls keep their slender-body moment to Hopkins' station, as attached flow does: KMsep takes the rest
    p, extras = htauv.params, htauv.estimate.extras
    munk = p.body.added_mass_z - p.body.added_mass_x
    assert p.hydrodynamics.KMsep == pytest.approx(extras["hull_M_uw"] - munk, rel=1e-12)
    assert 0.0 < extras["hull_M_uw"] < extras["hull_munk"] < munk  # separation takes some of the hulls' share
    assert "hydrodynamics.KMsep: M_uw(hulls) - (m_f3 - m_f1)" in htauv.header


def _bad(tmp_path: Path, old: str, new: str) -> Path:
    path = tmp_path / "bad.toml"
    text = HTAUV.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, message", [
    ("chord = 0.5", "cord = 0.5", "unknown key 'wing.cord'"),
    ("chord = 0.5", "", "missing key 'wing.chord'"),
    ("chord = 0.5", "chord = -0.5", "The 'wing.chord' key must be in (0.0, 20.0] m. Got -0.5 instead."),
    ("diameter = 0.19", "diameter = nan", "The 'hulls.diameter' key must be in (0.0, 5.0] m. Got nan instead."),
    ("count = 2\nspacing", "count = 2.5\nspacing", "The 'hulls.count' key must be an integer"),
    ("tail_angle = 0.35", "tail_angle = 20.0", "(angles are in rad, not degrees)"),
    ("hinge = 1.44", "hinge = 2.0", "'elevators.hinge' must be in [1.42, 1.49] m"),
    ("[masses.batteries]", "[masses.battery]", "unknown key 'masses.battery'"),
    ("spacing = 0.6", "spacing = 0.1", "'hulls.spacing' must be at least 'hulls.diameter'"),
])
def test_bad_geometry_is_refused_naming_the_key(tmp_path, old, new, message):
    path = _bad(tmp_path, old, new)
    with pytest.raises(ParameterError, match="^" + str(path).replace(".", r"\.") + ": ") as info:
        load_geometry(path)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_cli_writes_a_loadable_file_and_json(tmp_path, capsys):
    out = tmp_path / "sub" / "params.toml"
    assert main(["params", "from-geometry", str(HTAUV), "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["derivatives"]) >= {"X_udot", "Z_wdot", "M_qdot", "X_uu", "Z_uw", "M_uw", "Z_uq", "M_uq",
                                        "Z_ww", "M_ww", "Z_qq", "M_qq", "Z_uudelta", "M_uudelta"}
    assert data["derivatives"]["M_qq"]["unit"] == "kg m^2/rad^2"
    assert load_params(str(out)).name == "htauv"  # the geometry file's name: the preset's
    assert data["params"]["hydrodynamics"]["KL"] == load_params(str(out)).hydrodynamics.KL
    assert main(["params", "from-geometry", str(REMUS), "--out", str(tmp_path / "r.toml")]) == 0
    text = capsys.readouterr().out
    assert "Z_uudelta" in text and "Taken from" not in text and "wrote" in text


@pytest.mark.parametrize("argv, message", [
    (["--base", "slocum"],
     "--base 'slocum' must be a parameter set of a vehicle with pistons and elevators. Got kind 'slocum'"),
    (["--base", "nosuch"], "unknown parameter set 'nosuch'"),
])
def test_cli_bad_base_is_one_line_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "p.toml"
    assert main(["params", "from-geometry", str(HTAUV), "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert not out.exists()


def test_cli_bad_geometry_is_one_line_exit_2(tmp_path, capsys):
    path = _bad(tmp_path, "chord = 0.5", "chord = -0.5")
    assert main(["params", "from-geometry", str(path), "--out", str(tmp_path / "p.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'wing.chord'" in err


def test_example_runs(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "from_geometry.py"), str(tmp_path)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "25 deg dive" in proc.stdout
    assert load_params(str(tmp_path / "htauv_from_geometry.toml")).kind == "htauv"


def test_the_htauv_preset_is_written_from_the_geometry_file(tmp_path):
    # by construction: the script that wrote the preset, run again, writes the same text
    out = tmp_path / "htauv.toml"
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "vehicles" / "htauv_preset.py"), str(out)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert out.read_text() == (ROOT / "plant" / "presets" / "htauv.toml").read_text()
    # its checks: the elevator's lever arm at its station, the cross-flow centre at the projected area's
    preset, est = load_params("htauv"), from_geometry(HTAUV)
    lever = -preset.elevator.KM_delta / preset.elevator.KL_delta
    assert lever == pytest.approx(est.checks["elevator_station"], rel=LEVER_TOL)
    centre = preset.hydrodynamics.KM90 / preset.hydrodynamics.KD90
    assert abs(centre - est.checks["projected_area_centroid"]) < CROSS_FLOW_TOL * est.estimate.geometry.hulls.length
    assert preset.hydrodynamics.Kqq == pytest.approx(est.estimate["M_qq"], rel=1e-3)  # 4 significant digits


HOVER_RELEASE_DEG = 5.0
"""Check 1: the hover pitch release (hover trim, theta + 5 deg, 300 s)."""


def test_hover_pitch_release_decays(htauv_model):
    from scipy.signal import find_peaks

    from plant.simulate import simulate
    from plant.trim import hover

    trim = hover(htauv_model, 30.0)
    x0 = trim.x.copy()
    x0[htauv_model.state_index("theta")] += math.radians(HOVER_RELEASE_DEG)
    t = np.linspace(0.0, 300.0, 3001)
    theta = np.degrees(simulate(htauv_model, x0, t, trim.u)["theta"] - trim["theta"])
    peaks, _ = find_peaks(np.abs(theta))
    swings = np.abs(theta[peaks])
    assert np.all(np.diff(swings) < 0.0)  # every swing smaller than the one before
    # the q|q| damping (Kqq = -30 N m s^2): equivalent damping ratio ~0.03 at 5 deg, falling with the swing
    log_decrement = np.log(swings[:-2] / swings[2:])
    zeta = log_decrement / np.sqrt(4 * math.pi ** 2 + log_decrement ** 2)
    assert 0.02 < zeta[0] < 0.04 and np.all(np.diff(zeta) < 0.0)
    assert np.max(np.abs(theta[t > 280.0])) < 0.2 * HOVER_RELEASE_DEG
    # without it the swing would stay: the linear pitch mode at rest has only the 'qV' floor's damping
    # (damping ratio 0.0013: 80 % of the swing left after 300 s)
    still = htauv_model.with_params(replace_params(htauv_model.params, hydrodynamics={"Kqq": 0.0}))
    undamped = np.degrees(simulate(still, x0, t, trim.u)["theta"] - trim["theta"])
    assert np.max(np.abs(undamped[t > 280.0])) > 0.7 * HOVER_RELEASE_DEG


def test_fit_hydro_takes_the_added_masses_from_the_geometry(tmp_path, capsys):
    table = ROOT / "examples" / "data" / "hydro_cfd_table.csv"
    out = tmp_path / "fitted.toml"
    assert main(["fit-hydro", str(table), "--params", "htauv", "--geometry", str(HTAUV), "--out",
                 str(tmp_path / "o"), "--write-params", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    body = estimate(load_geometry(HTAUV))
    fitted = load_params(str(out))
    assert fitted.body.added_mass_z == -body["Z_wdot"] and fitted.body.added_mass_x == -body["X_udot"]
    assert data["munk_mass"] == pytest.approx(-body["Z_wdot"] + body["X_udot"], rel=1e-12)
    assert "added masses and pitch inertia from the geometry" in out.read_text()
