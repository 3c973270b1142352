"""Least-squares fit of the hydrodynamic coefficients (plant.hydro.fit), its CSV reader and CLI.

Acceptance check 6: the fit recovers known coefficients from a synthetic noisy table within 2 %.
"""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from htauv_cli.main import main
from plant.errors import DataError, ParameterError
from plant.hydro import lift_drag_moment
from plant.hydro.fit import FITTED, HydroTable, fit_hydro, plot_fit, read_hydro_table
from plant.params import load_params, params_from_dict, params_to_dict

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE_TABLE = ROOT / "examples" / "data" / "hydro_cfd_table.csv"

RECOVERY_TOL = 0.02
"""Acceptance check 6: relative error of every recovered coefficient."""
EXACT_TOL = 1e-10
"""Relative error of a fit to a noise-free table (round-off only)."""

# Known coefficients of the recovery test: the htauv preset's values, with non-zero KL0 and KM0 so that
# a relative error means something for every coefficient.
KNOWN = {"KL0": 3.0, "KL": 300.0, "KD0": 6.0, "KD": 100.0, "KM0": 2.0, "KM": -120.0, "Kq": 0.0,
         "KL_delta": 15.0, "KD_delta": 3.0, "KM_delta": -25.0}

# The seed's CFD grid (section 3), crossed with the elevator angles of its figs 10-12.
SPEEDS = np.arange(0.25, 1.5 + 1e-9, 0.25)
ALPHAS = np.radians(np.arange(-12.0, 12.0 + 1e-9, 2.0))
DELTAS = np.radians([-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0])


def grid(speeds=SPEEDS, alphas=ALPHAS, deltas=DELTAS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return tuple(a.ravel() for a in np.meshgrid(speeds, alphas, deltas, indexing="ij"))


def synthetic_table(relative: float = 0.0, floor: float = 0.0, seed: int = 0, k=KNOWN,
                    V=None, alpha=None, delta=None) -> HydroTable:
    """Table from the model with noise of standard deviation ``relative * |F| + floor * V^2``."""
    if V is None:
        V, alpha, delta = grid()
    rng = np.random.default_rng(seed)
    forces = [F + (relative * np.abs(F) + floor * V ** 2) * rng.standard_normal(F.shape)
              for F in lift_drag_moment(V, alpha, delta, k)]
    return HydroTable.from_arrays(V, alpha, delta, *forces)


def relative_errors(fit, k=KNOWN) -> dict[str, float]:
    return {name: abs(fit.coefficients[name] - k[name]) / abs(k[name]) for name in FITTED}


# --- the fit ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("weighting", ["force", "coefficient"])
def test_recovers_known_coefficients_from_noisy_table(weighting):
    """Acceptance check 6: noise 0.25 % of each force plus 0.001 V^2 N (N m), seeded.

    At this noise level the largest error over 300 seeds was 1.9 % ('force', in KL_delta: the
    elevator's lift is small beside the hull's) and 1.1 % ('coefficient'), so the check does not
    depend on a lucky seed."""
    fit = fit_hydro(synthetic_table(relative=0.0025, floor=0.001, seed=6), weighting=weighting, munk="keep")
    errors = relative_errors(fit)
    assert max(errors.values()) < RECOVERY_TOL, errors
    assert fit.n_rows == 546
    assert all(fit.r2[f] > 0.999 for f in "LDM")


def test_noise_free_table_is_fitted_exactly():
    fit = fit_hydro(synthetic_table(), munk="keep")
    assert max(relative_errors(fit).values()) < EXACT_TOL
    assert all(fit.r2[f] == pytest.approx(1.0, abs=1e-12) for f in "LDM")
    assert all(fit.rms[f] < 1e-10 for f in "LDM")


@pytest.mark.parametrize("weighting, noise", [("force", "absolute"), ("coefficient", "relative")])
def test_standard_errors_match_the_scatter_of_the_estimates(weighting, noise):
    """Over many seeds, (estimate - truth) / standard error has unit spread when the noise is what
    the weighting assumes (constant in N, or proportional to V^2)."""
    V, alpha, delta = grid()
    sigma = 0.05 * (V ** 2 if noise == "relative" else np.ones_like(V))  # N (N m)
    z = []
    for seed in range(100):
        rng = np.random.default_rng(seed)
        forces = [F + sigma * rng.standard_normal(F.shape) for F in lift_drag_moment(V, alpha, delta, KNOWN)]
        fit = fit_hydro(HydroTable.from_arrays(V, alpha, delta, *forces), weighting=weighting, munk="keep")
        z.append([(fit.coefficients[n] - KNOWN[n]) / fit.std_errors[n] for n in FITTED])
    spread = np.std(np.array(z), axis=0)
    assert np.all((spread > 0.75) & (spread < 1.3)), dict(zip(FITTED, spread.round(2)))


def test_predict_uses_the_fitted_coefficients():
    fit = fit_hydro(synthetic_table(), munk="keep")
    L, D, M = fit.predict(1.0, np.radians([0.0, 4.0]), 0.1)
    L_ref, D_ref, M_ref = lift_drag_moment(1.0, np.radians([0.0, 4.0]), 0.1, KNOWN)
    np.testing.assert_allclose(np.stack([L, D, M]), np.stack([L_ref, D_ref, M_ref]), rtol=1e-9)


def test_to_toml_is_a_parameter_fragment_without_kq():
    fit = fit_hydro(synthetic_table(relative=0.005, seed=1), munk="keep")
    text = fit.to_toml()
    doc = tomllib.loads(text)
    assert set(doc) == {"hydrodynamics", "elevator"}
    # the coefficients, and (since the fit records them) the table's range and the elevator drag form
    assert set(doc["hydrodynamics"]) == {"KL0", "KL", "KD0", "KD", "KM0", "KM", "fit_alpha_max", "fit_speed_min",
                                         "fit_speed_max"}
    assert set(doc["elevator"]) == {"KL_delta", "KD_delta", "KM_delta", "drag_form"}
    assert doc["elevator"]["drag_form"] == "abs"
    assert doc["hydrodynamics"]["fit_alpha_max"] == pytest.approx(ALPHAS.max(), rel=1e-5)
    for section in doc.values():
        for name, value in section.items():
            if name in fit.coefficients:
                assert isinstance(value, float)
                assert value == pytest.approx(fit.coefficients[name], rel=1e-5)
    assert "Kq" in text and "standard error" in text
    # merged into a full parameter set, it validates; Kq and the servo data stay as they were
    data = params_to_dict(load_params("htauv"))
    for section, values in doc.items():
        data[section].update(values)
    merged = params_from_dict(data)
    assert merged.elevator.KM_delta == doc["elevator"]["KM_delta"]
    applied = fit.apply_to(load_params("htauv"))
    assert applied.hydrodynamics.KL == fit.coefficients["KL"]
    assert applied.hydrodynamics.Kq == load_params("htauv").hydrodynamics.Kq


def test_apply_to_a_kind_without_elevator_is_refused():
    fit = fit_hydro(synthetic_table(), munk="keep")
    with pytest.raises(ParameterError, match=r"'slocum' \(kind 'slocum'\) has no parameter KL_delta, KD_delta, "
                                             r"KM_delta; the fitted coefficients need a kind 'htauv'"):
        fit.apply_to(load_params("slocum"))


def test_as_dict_is_json_ready():
    fit = fit_hydro(synthetic_table(relative=0.005, seed=2), munk="keep")
    data = json.loads(json.dumps(fit.as_dict(), allow_nan=False))
    assert set(data["coefficients"]) == set(FITTED) == set(data["std_errors"]) == set(data["units"])
    assert data["units"]["KD"] == "kg/m/rad^2" and data["n_rows"] == 546
    assert set(data["r2"]) == set(data["rms"]) == {"L", "D", "M"}


def test_plot_fit_writes_png(tmp_path):
    table = synthetic_table(relative=0.005, seed=3)
    fig = plot_fit(fit_hydro(table, munk="keep"), table, tmp_path / "fit.png")
    assert len(fig.axes) == 3
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- the CSV reader ----------------------------------------------------------------------------------

def test_csv_round_trip(tmp_path):
    table = synthetic_table(relative=0.005, seed=4)
    path = table.to_csv(tmp_path / "t.csv", comment="synthetic\nsecond line")
    back = read_hydro_table(path)
    for name in ("V", "alpha", "delta", "L", "D", "M"):
        np.testing.assert_array_equal(getattr(back, name), getattr(table, name))  # repr round-trips a float
    assert back.lines[0] == 4  # two comment lines and the header come first
    assert fit_hydro(back, munk="keep").coefficients == pytest.approx(fit_hydro(table, munk="keep").coefficients,
                                                                   rel=1e-12)


def test_header_forms_and_extra_columns(tmp_path):
    V, alpha, delta = grid(SPEEDS[:2], ALPHAS[::3], DELTAS[::2])
    L, D, M = lift_drag_moment(V, alpha, delta, KNOWN)
    lines = ["\ufeff# exported by a solver", "", "case, m (N*m),ALPHA (rad), Delta,d [N], l,v [m/s]"]
    lines += [f"run{i}," + ",".join(repr(float(x)) for x in (m, a, e, dd, ll, v))
              for i, (v, a, e, ll, dd, m) in enumerate(zip(V, alpha, delta, L, D, M))]
    path = tmp_path / "t.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    fit = fit_hydro(read_hydro_table(path), munk="keep")
    assert max(relative_errors(fit).values()) < EXACT_TOL


def write_rows(path: Path, header: str, rows) -> Path:
    lines = [header] + [",".join(repr(float(x)) for x in row) for row in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_table_in_degrees_fits_as_the_table_in_rad(tmp_path):
    """A header unit other than SI is converted: the same grid in deg (and km/h, kN, kN*m) fits to
    the coefficients of the table in rad."""
    V, alpha, delta = grid(SPEEDS[:3], ALPHAS[::2], DELTAS[::2])
    L, D, M = lift_drag_moment(V, alpha, delta, KNOWN)
    in_rad = write_rows(tmp_path / "rad.csv", "V,alpha [rad],delta,L,D,M", zip(V, alpha, delta, L, D, M))
    in_deg = write_rows(tmp_path / "deg.csv", "V [km/h],alpha [deg],delta (deg),L [kN],D [N],M [kN*m]",
                        zip(V * 3.6, np.degrees(alpha), np.degrees(delta), L / 1e3, D, M / 1e3))
    rad, deg = read_hydro_table(in_rad), read_hydro_table(in_deg)
    np.testing.assert_allclose(deg.alpha, rad.alpha, rtol=1e-15, atol=1e-17)
    np.testing.assert_allclose(deg.V, rad.V, rtol=1e-15)
    assert fit_hydro(deg, munk="keep").coefficients == pytest.approx(fit_hydro(rad, munk="keep").coefficients,
                                                                  rel=1e-9)


HEADER = "V,alpha,delta,L,D,M"
ROW = "1.0,0.1,0.0,30.0,7.0,-12.0"


@pytest.mark.parametrize("text, message", [
    ("", r"empty file; expected a header V, alpha, delta, L, D, M"),
    ("# only a comment\n\n", r"empty file"),
    (HEADER + "\n", r"header but no data rows"),
    (ROW + "\n" + ROW + "\n", r"line 1: no header; the first line that is not a comment must name the columns"),
    ("V,alpha,delta,L,D\n1,0,0,1,1\n", r"line 1: header lacks column\(s\) M; expected V, alpha"),
    ("speed,alpha,L,D,M\n1,0,1,1,1\n", r"header lacks column\(s\) V, delta"),
    ("V,alpha,delta,L,D,M,alpha\n" + ROW + ",0\n", r"column 'alpha' appears twice"),
    ("V,alpha [furlong],delta,L,D,M\n" + ROW + "\n",
     r"line 1: column 'alpha \[furlong\]' has unit 'furlong'; it cannot be converted to the SI unit 'rad'"),
    ("V (km/s),alpha,delta,L,D,M\n" + ROW + "\n", r"unit 'km/s'.*'V \[m/s\]'"),
    (HEADER + "\n" + ROW + "\n1.0,0.1,0.0,abc,7.0,-12.0\n", r"line 3, column 'L': expected a number, got 'abc'"),
    (HEADER + "\n1.0,0.1,0.0,30.0,nan,-12.0\n", r"line 2, column 'D': value 'nan' is not finite"),
    (HEADER + "\n1.0,0.1,0.0,30.0,7.0,-inf\n", r"line 2, column 'M': value '-inf' is not finite"),
    (HEADER + "\n1.0,,0.0,30.0,7.0,-12.0\n", r"line 2, column 'alpha': empty cell"),
    (HEADER + "\n" + ROW + "\n1.0,0.1,0.0\n", r"line 3: 3 cells, expected 6 \(as the header\)"),
    (HEADER + "\n" + ROW + "\n" + ROW + "\n0.0,0.1,0.0,30.0,7.0,-12.0\n",
     r"line 4, column 'V': speed must be > 0 m/s, got 0.0"),
    (HEADER + "\n-0.5,0.1,0.0,30.0,7.0,-12.0\n", r"line 2, column 'V': speed must be > 0 m/s, got -0.5"),
    (HEADER + "\n1.0,12,0.0,30.0,7.0,-12.0\n", (r"line 2, column 'alpha': \|alpha\| = 12.0 exceeds pi/2 rad; "
                                                r"the table must be in rad, not degrees")),
    (HEADER + "\n1.0,0.1,-10,30.0,7.0,-12.0\n", r"line 2, column 'delta': \|delta\| = 10.0 exceeds pi/2 rad"),
])
def test_malformed_csv_raises_data_error(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(DataError, match=message):
        read_hydro_table(path)


def test_missing_file_raises_data_error(tmp_path):
    with pytest.raises(DataError, match=r"nope\.csv: no such file"):
        read_hydro_table(tmp_path / "nope.csv")


def test_unreadable_file_raises_data_error(tmp_path):
    path = tmp_path / "latin1.csv"
    path.write_bytes(b"V,alpha,delta,L,D,M\n1,0.1,0,30,7,-12 \xe9\n")
    with pytest.raises(DataError, match=r"cannot read table"):
        read_hydro_table(path)


def test_from_arrays_checks_its_input():
    V, alpha, delta = grid()
    L, D, M = lift_drag_moment(V, alpha, delta, KNOWN)
    with pytest.raises(DataError, match=r"column 'M' has 545 values, expected 546"):
        HydroTable.from_arrays(V, alpha, delta, L, D, M[:-1])
    with pytest.raises(DataError, match=r"column 'L' must be 1-D"):
        HydroTable.from_arrays(V, alpha, delta, L.reshape(-1, 2), D, M)
    bad = L.copy()
    bad[10] = np.inf
    with pytest.raises(DataError, match=r"row 11, column 'L': value inf is not finite"):
        HydroTable.from_arrays(V, alpha, delta, bad, D, M)
    with pytest.raises(DataError, match=r"row 1, column 'V': speed must be > 0"):
        HydroTable.from_arrays(-V, alpha, delta, L, D, M)


# --- identifiability ----------------------------------------------------------------------------------

@pytest.mark.parametrize("alphas, deltas, message", [
    (ALPHAS, [0.0], r"cannot identify KL_delta, KD_delta, KM_delta: the table has no elevator deflection"),
    (ALPHAS, [0.1], r"cannot identify KL0, KL_delta, KD0, KD_delta, KM0, KM_delta: delta takes the single value"),
    (ALPHAS, [-0.1, 0.1], r"cannot identify KD0, KD_delta: \|delta\| takes the single value"),
    ([0.0], DELTAS, r"cannot identify KL, KD, KM: the table has no angle of attack"),
    ([-0.1, 0.1], DELTAS, r"cannot identify KD0, KD: alpha\^2 takes the single value"),
])
def test_unidentifiable_coefficients_are_named(alphas, deltas, message):
    V, alpha, delta = grid(SPEEDS, np.asarray(alphas), np.asarray(deltas))
    table = synthetic_table(relative=0.005, V=V, alpha=alpha, delta=delta)
    with pytest.raises(DataError, match=message):
        fit_hydro(table, munk="keep")


def test_too_few_rows():
    V, alpha, delta = np.array([0.5, 1.0, 1.5]), np.array([0.0, 0.1, -0.1]), np.array([0.0, 0.1, 0.2])
    with pytest.raises(DataError, match=r"3 data row\(s\); at least 4 are needed to fit 3 coefficients"):
        fit_hydro(synthetic_table(V=V, alpha=alpha, delta=delta), munk="keep")


def test_bad_weighting_is_a_parameter_error():
    with pytest.raises(ParameterError, match=r"'weighting' parameter must be one of force, coefficient. "
                                             r"Got 'wls' instead"):
        fit_hydro(synthetic_table(), weighting="wls", munk="keep")


# --- the example table, its generator, the example script and the CLI --------------------------------

def test_example_table_matches_the_preset():
    """The shipped table is the htauv preset (its moments with the Munk moment, as CFD sees them) plus 1 %
    noise: the fit, the Munk moment subtracted, gives the preset back within the noise (5 % relative; the
    preset's zero KL0 and KM0 within 0.1)."""
    params = load_params("htauv")
    preset = dataclasses.asdict(params.hydrodynamics) | dataclasses.asdict(params.elevator)
    fit = fit_hydro(read_hydro_table(EXAMPLE_TABLE), weighting="coefficient", params=params)
    for name in FITTED:
        assert fit.coefficients[name] == pytest.approx(preset[name], rel=0.05, abs=0.1), (
            f"{name}: the example table is stale; run python examples/data/make_hydro_table.py")


def test_table_generator_runs(tmp_path):
    out = tmp_path / "table.csv"
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "data" / "make_hydro_table.py"), str(out)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    assert text.startswith("# SYNTHETIC table, not CFD")
    assert len(read_hydro_table(out)) == 546


def test_example_script_runs(example_run):
    proc, out = example_run("examples/fit_hydro.py", "{out}")  # the README quotes this run's output
    assert proc.returncode == 0, proc.stderr
    assert "KL_delta" in proc.stdout and "R^2 of M" in proc.stdout
    assert tomllib.loads((out / "hydro_fit.toml").read_text())["elevator"]
    assert (out / "hydro_fit.png").stat().st_size > 0


def test_cli_json_and_files(tmp_path, capsys):
    assert main(["fit-hydro", str(EXAMPLE_TABLE), "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["coefficients"]) == set(FITTED) and data["n_rows"] == 546
    assert data["coefficients"]["KL"] == pytest.approx(load_params("htauv").hydrodynamics.KL, rel=0.05)
    assert tomllib.loads((tmp_path / "hydro_fit.toml").read_text())["hydrodynamics"]["KL"] > 0
    assert (tmp_path / "hydro_fit.png").stat().st_size > 0
    assert data["files"]["toml"] == str(tmp_path / "hydro_fit.toml")


def test_cli_text_table(tmp_path, capsys):
    assert main(["fit-hydro", str(EXAMPLE_TABLE), "--out", str(tmp_path), "--weighting", "coefficient"]) == 0
    out = capsys.readouterr().out
    assert "KM_delta" in out and "std error" in out and "R^2" in out and "weighting 'coefficient'" in out


@pytest.mark.parametrize("content, message", [
    (None, r"no such file"),
    ("V,alpha,delta,L,D\n1,0,0,1,1\n", r"header lacks column\(s\) M"),
])
def test_cli_bad_table_exits_2_with_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "t.csv"
    if content is not None:
        path.write_text(content)
    assert main(["fit-hydro", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("htauv fit-hydro: error: ")
    assert re.search(message, err)


def test_cli_bad_file_in_a_subprocess_has_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "htauv_cli.main", "fit-hydro", str(tmp_path / "missing.csv")],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [f"htauv fit-hydro: error: {tmp_path / 'missing.csv'}: no such file"]
    assert "Traceback" not in proc.stderr and proc.stdout == ""
