"""Calibration from flight logs: synthetic yo logs of a known truth (the presets with perturbed coefficients)
are fitted back within two standard errors; the log reader, the segment rule and the CLI; bad logs and names
refused in one message naming the column or the name; the example script."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from htauv_cli.main import main
from plant import DataError, GliderModel, ParameterError, load_params, water
from plant.calibration import (
    LogNoise,
    SegmentRule,
    calibrate,
    find_segments,
    predict,
    read_log,
    synthetic_log,
    yo_holds,
)
from plant.params import parameter_specs, with_values

WITHIN_STD_ERRORS = 2.0
"""Every fitted value lies within this many of its standard errors of the truth (acceptance check 3)."""
NOISE_FREE_RTOL = 1e-5
"""Relative error of a fit to a noise-free log: the trims converge to ~1e-12 and the simulation to its
tolerance 1e-8; what is left is the settling the rule's 120 s leave (observed ~3e-7)."""
HOLD_TIME = 480.0
"""Seconds of each hold of the test logs (120 s settle, 360 s fitted)."""

# (levels of the buoyancy state, pitch actuator of each dive, fitted names, truth's change of each)
CASES = {
    "htauv": ([0.02, 0.03, 0.04, 0.05], [0.0, 0.05, -0.05, 0.1],
              {"hydrodynamics.KD0": 1.15, "hydrodynamics.KL": 0.9, "body.displaced_mass": 1.0004}),
    "slocum": ([0.08, 0.12, 0.16, 0.2], [0.01, 0.015, 0.02, 0.012],
               {"hydrodynamics.KD0": 1.15, "hydrodynamics.KD": 0.9, "body.displaced_mass": 1.0004}),
}


def _values(params, names) -> dict[str, float]:
    return {s.name: s.value for s in parameter_specs(params) if s.name in names}


def _truth(kind: str):
    params = load_params(kind)
    changes = CASES[kind][2]
    start = _values(params, changes)
    return params, with_values(params, {n: start[n] * f for n, f in changes.items()})


NOISY = LogNoise()
"""The noise of the test logs: the defaults (5 cm depth, 0.2 deg pitch, 1 cm/s speed, 3 mm/s water velocity)."""


def _log(kind: str, folder: Path, seed: int, noise: LogNoise = NOISY) -> Path:
    """The synthetic log of ``kind``'s truth, written once per module (and noise)."""
    path = folder / f"{kind}_{seed}_{'noisy' if noise == NOISY else 'clean'}.csv"
    if not path.exists():
        _, truth = _truth(kind)
        levels, pitch, _ = CASES[kind]
        holds = yo_holds(GliderModel(truth), levels, pitch)
        synthetic_log(truth, holds, path, hold_time=HOLD_TIME, seed=seed, noise=noise)
    return path


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("calibration_logs")


@pytest.mark.parametrize("kind", sorted(CASES))
@pytest.mark.parametrize("seed", [0, 1])
def test_synthetic_log_fits_back_within_two_standard_errors(kind, seed, logs):
    params, truth = _truth(kind)
    names = list(CASES[kind][2])
    cal = calibrate(read_log(_log(kind, logs, seed), GliderModel(params)), params, names)
    expected = _values(truth, names)
    off = {n: (cal.values[n] - expected[n]) / cal.std_errors[n] for n in names}
    assert all(abs(v) <= WITHIN_STD_ERRORS for v in off.values()), off
    assert len(cal.segments) == 2 * len(CASES[kind][0]) and not cal.excluded
    for q in cal.quantities:
        assert cal.rms_after[q] < cal.rms_before[q]
    np.testing.assert_allclose(np.diag(cal.correlation), 1.0, rtol=1e-12)
    assert np.all(np.abs(cal.correlation) <= 1.0 + 1e-12)


def test_noise_free_log_gives_the_truth(logs):
    params, truth = _truth("htauv")
    names = list(CASES["htauv"][2])
    path = _log("htauv", logs, 7, LogNoise(0.0, 0.0, 0.0, 0.0))
    cal = calibrate(read_log(path, GliderModel(params)), params, names)
    expected = _values(truth, names)
    for n in names:
        assert cal.values[n] == pytest.approx(expected[n], rel=NOISE_FREE_RTOL), n
    # the fitted set is the starting one with the fitted values, and trims each segment as fitted
    assert _values(cal.fitted, names) == cal.values
    model = GliderModel(cal.fitted)
    for segment, after in zip(cal.segments, cal.after):
        assert predict(model, segment)["rate"] == pytest.approx(after[0], rel=1e-9)


def test_segments_are_the_holds_after_settling(logs):
    params = load_params("htauv")
    model = GliderModel(params)
    log = read_log(_log("htauv", logs, 0), model)
    segments = find_segments(log, model)
    assert [s.climb for s in segments] == [False, True] * 4
    levels = CASES["htauv"][0]
    np.testing.assert_allclose(sorted(abs(s.buoyancy) for s in segments), sorted(levels * 2), atol=2e-3)
    for s in segments:
        assert s.end - s.start == pytest.approx(HOLD_TIME - SegmentRule().settle, abs=1.0)
    # a settle longer than a hold leaves nothing, and says the rule
    with pytest.raises(DataError, match=r"no steady segments .* the first 500 s of each hold dropped"):
        calibrate(log, params, ["hydrodynamics.KD0"], rule=SegmentRule(settle=500.0))


def _with_columns(source: Path, target: Path, columns: dict[str, np.ndarray]) -> Path:
    """``source`` with more columns (``{"name [unit]": values}``), its comment lines dropped."""
    lines = [line for line in source.read_text().splitlines() if not line.startswith("#")]
    out = [lines[0] + "".join(f",{name}" for name in columns)]
    out += [line + "".join(f",{float(values[k])!r}" for values in columns.values())
            for k, line in enumerate(lines[1:])]
    target.write_text("\n".join(out) + "\n", encoding="utf-8")
    return target


def test_propelled_stretches_are_no_segments(logs, tmp_path):
    model = GliderModel(load_params("htauv"))
    source = _log("htauv", logs, 0)
    t = read_log(source, model).t
    thrust = np.where(t < HOLD_TIME, 5.0, 0.0)  # the first hold under thrust
    log = read_log(_with_columns(source, tmp_path / "thrust.csv", {"thrust [N]": thrust}), model)
    segments = find_segments(log, model)
    assert len(segments) == 2 * len(CASES["htauv"][0]) - 1 and segments[0].start > HOLD_TIME


def _write(path: Path, header: str, rows: list[str]) -> Path:
    path.write_text(header + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return path


def test_pressure_and_degrees_read_as_depth_and_radians(tmp_path):
    model = GliderModel(load_params("htauv"))
    z = np.linspace(5.0, 150.0, 12)
    P = dict(zip(model.parameter_names, model.p0))
    dbar = np.asarray(water.pressure(z, P), dtype=float) / 1e4
    rows = [f"{k},{float(p)!r},-10.0,0.03" for k, p in enumerate(dbar)]
    log = read_log(_write(tmp_path / "p.csv", "t [s],p [dbar],theta [deg],d_p [m],salinity [psu]",
                          [r + ",35" for r in rows]), model)
    np.testing.assert_allclose(log.z, z, atol=1e-6)
    np.testing.assert_allclose(log.theta, math.radians(-10.0), rtol=1e-15)
    assert log.depth_from == "p"


BAD_LOGS = {
    "short": ("t,z,theta,d_p", ["0,10,0,0.03", "1,10.1,0,0.03"], r"too short: expected at least 10 .* got 2"),
    "nan": ("t,z,theta,d_p", [f"{k},{10 + k},{'nan' if k == 5 else 0},0.03" for k in range(12)],
            r"line 7, column 'theta': value 'nan' is not finite"),
    "unit": ("t,z [deg],theta,d_p", [f"{k},{10 + k},0,0.03" for k in range(12)],
             r"column 'z \[deg\]' has unit 'deg'; it cannot be converted to the SI unit 'm'"),
    "missing": ("t,z,theta", [f"{k},{10 + k},0" for k in range(12)], r"header lacks column\(s\) d_p"),
    "time": ("t,z,theta,d_p", [f"{k if k != 6 else 4},{10 + k},0,0.03" for k in range(12)],
             r"column 't' must be strictly increasing; line 8 has t = 4.0 after t = 5.0"),
    "both": ("t,z,p [dbar],theta,d_p", [f"{k},{10 + k},{10 + k},0,0.03" for k in range(12)],
             r"expected one of them, got both"),
    "neither": ("t,theta,d_p", [f"{k},0,0.03" for k in range(12)], r"'z \[m\]' or .* 'p \[Pa\]'.* got neither"),
}


@pytest.mark.parametrize("name", sorted(BAD_LOGS))
def test_bad_logs_are_refused_naming_the_column(name, tmp_path):
    header, rows, message = BAD_LOGS[name]
    with pytest.raises(DataError, match=message):
        read_log(_write(tmp_path / f"{name}.csv", header, rows), GliderModel(load_params("htauv")))


def test_a_log_without_steady_segments_says_the_rule(tmp_path):
    params = load_params("htauv")
    log = read_log(_write(tmp_path / "flat.csv", "t,z,theta,d_p", [f"{k},20,0,0.03" for k in range(400)]),
                   GliderModel(params))
    with pytest.raises(DataError, match=r"no steady segments in 400 rows \(399 s\): expected dives or climbs "
                                        r"with .*\|depth rate\| >= 0.02 m/s"):
        calibrate(log, params, ["hydrodynamics.KD0"])


@pytest.mark.parametrize("names, message", [
    (["hydrodynamics.KX"], (r"'hydrodynamics.KX': section 'hydrodynamics' of the 'htauv' set has the "
                            r"parameters KL0, KL, KD0")),
    (["hull.volume"], (r"'hull.volume': expected 'section.key' with a section of the 'htauv' set among "
                       r"environment, body, hydrodynamics")),
    (["hydrodynamics.KD0", "hydrodynamics.KD0"], r"must differ. Got hydrodynamics.KD0 more than once"),
    ([], r"one or more names"),
])
def test_bad_names_are_refused_with_the_valid_ones(names, message, logs):
    params = load_params("htauv")
    with pytest.raises(ParameterError, match=message):
        calibrate(read_log(_log("htauv", logs, 0), GliderModel(params)), params, names)


def test_a_parameter_the_glides_do_not_depend_on_cannot_be_identified(logs):
    params = load_params("htauv")
    log = read_log(_log("htauv", logs, 0), GliderModel(params))
    with pytest.raises(DataError, match=r"cannot identify energy.hotel_load .* do not depend on it"):
        calibrate(log, params, ["hydrodynamics.KD0", "energy.hotel_load"])


def test_cli_writes_the_fitted_parameter_file_segments_summary_and_figure(logs, tmp_path, capsys):
    out = tmp_path / "cal"
    source = _log("htauv", logs, 0)
    rho = np.full(read_log(source, GliderModel(load_params("htauv"))).t.size, 1026.0)
    log = _with_columns(source, tmp_path / "with_rho.csv", {"rho [kg/m^3]": rho})
    names = ",".join(CASES["htauv"][2])
    assert main(["calibrate", str(log), "--params", "htauv", "--fit", names, "--json", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir()) == ["calibrated.toml", "calibration.json", "calibration.png",
                                                     "segments.csv"]
    fitted = load_params(str(out / "calibrated.toml"))
    value = summary["parameters"]["hydrodynamics.KD0"]["value"]
    assert fitted.hydrodynamics.KD0 == value
    assert json.loads((out / "calibration.json").read_text())["parameters"]["hydrodynamics.KD0"]["value"] == value
    assert summary["segments"] == 8 and summary["rms_after"]["rate"] < summary["rms_before"]["rate"]
    assert summary["log_columns"] == ["t", "z", "theta", "d_p", "u_water", "rho", "delta"]
    header = next(line for line in (out / "segments.csv").read_text().splitlines() if not line.startswith("#"))
    assert header.startswith("start [s],end [s],samples [-],depth [m],d_p [m],elevator [rad]")
    assert header.endswith("rho_logged [kg/m^3],rho_model [kg/m^3]")


def test_example_runs(tmp_path):
    script = Path(__file__).resolve().parents[1] / "examples" / "calibrate_glider.py"
    proc = subprocess.run([sys.executable, str(script), str(tmp_path), "--cycles", "1", "--hold", str(HOLD_TIME)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "against the truth:" in proc.stdout
    assert (tmp_path / "calibrate_htauv.png").stat().st_size > 10_000
    assert load_params(str(tmp_path / "calibrated_htauv.toml")).kind == "htauv"


def test_dynamic_fit_recovers_the_damping_from_the_transitions(tmp_path, capsys):
    """The steady fit gives the moment slope from the pitch of the steady glides, the dynamic one the pitch
    damping from the swings between them: both within two standard errors of the truth."""
    params = load_params("htauv")
    start = _values(params, ["hydrodynamics.KM", "hydrodynamics.Kq"])
    truth = with_values(params, {"hydrodynamics.KM": 1.2 * start["hydrodynamics.KM"],
                                 "hydrodynamics.Kq": 0.8 * start["hydrodynamics.Kq"]})
    holds = yo_holds(GliderModel(truth), [0.03, 0.05], [0.05, -0.05])
    log = synthetic_log(truth, holds, tmp_path / "dynamic.csv", hold_time=HOLD_TIME, seed=0)
    out = tmp_path / "cal"
    assert main(["calibrate", str(log), "--fit", "hydrodynamics.KM", "--dynamic", "hydrodynamics.Kq", "--json",
                 "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    expected = _values(truth, ["hydrodynamics.KM", "hydrodynamics.Kq"])
    fitted = {**summary["parameters"], **summary["dynamic"]["parameters"]}
    for name, fit in fitted.items():
        assert abs(fit["value"] - expected[name]) <= WITHIN_STD_ERRORS * fit["std_error"], (name, fit)
    assert summary["dynamic"]["rms_after"]["pitch"] < summary["dynamic"]["rms_before"]["pitch"]
    assert summary["dynamic"]["windows"] == len(holds) - 1
    written = load_params(str(out / "calibrated.toml"))
    assert written.hydrodynamics.Kq == fitted["hydrodynamics.Kq"]["value"]
    assert written.hydrodynamics.KM == fitted["hydrodynamics.KM"]["value"]
    assert (out / "calibration_dynamic.png").stat().st_size > 10_000


def test_dynamic_fit_needs_every_actuator_logged(logs):
    from plant.calibration import fit_dynamic

    params = load_params("slocum")
    log = read_log(_log("slocum", logs, 0), GliderModel(params))
    with pytest.raises(ParameterError, match=r"the 'slocum' vehicle's r_p1 is not logged"):
        fit_dynamic(log, params, ["hydrodynamics.Kq"])
