"""``htauv analyze``, the report files and the example script (issue 3, check 6)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from controller.analysis.report import REPORT_FILES
from htauv_cli.main import main

ROOT = Path(__file__).resolve().parents[1]
SMALL_MAP = ["--map-size", "3", "3"]


def test_analyze_writes_every_report_file(tmp_path, capsys):
    out = tmp_path / "report"
    rc = main(["analyze", "--params", "htauv", "--glide-angle", "25", "--out", str(out), *SMALL_MAP])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    for name in REPORT_FILES:
        assert (out / name).stat().st_size > 0, name
    for name in ("bode.png", "poles.png", "stability_map.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert captured.err == ""  # off a terminal the sweep's progress bar stays quiet
    assert "phase margin" in captured.out

    data = json.loads((out / "analysis.json").read_text(), parse_constant=pytest.fail)  # strict JSON
    md = (out / "analysis.md").read_text()
    lqr = data["margins"]["lqr"]
    assert lqr["input"] == "delta_cmd" and lqr["phase_margin_deg"] >= 60.0
    assert f"{lqr['phase_margin_deg']:.1f}" in md
    # the thrust lag (-2 1/s) sits between the elevator servo and the pitch oscillation
    assert [m["name"] for m in data["modes"]][:3] == ["elevator servo", "thruster lag",
                                                      "short-period-like pitch oscillation"]
    assert "| short-period-like pitch oscillation |" in md and "## Controllability and observability" in md
    assert set(data["transfer_functions"]) == {"delta_cmd->theta", "piston_speed_cmd->theta",
                                               "piston_speed_cmd->z_dot"}
    assert [m["climb"] for m in data["stability_maps"]] == [False, True]
    assert len(data["stability_maps"][0]["damping"]) == 3
    assert data["trim"]["d_p"] == pytest.approx(0.048)  # default piston set point, 0.8 of the stroke
    assert data["observability"]["signals"] == ["theta", "q", "z", "V"]


def test_analyze_climb_with_speed_and_chosen_measurements(tmp_path, capsys):
    rc = main(["analyze", "--glide-angle", "25", "--speed", "0.72", "--climb", "--measured", "theta,q",
               "--no-map", "--out", str(tmp_path)])
    assert rc == 0, capsys.readouterr().err
    data = json.loads((tmp_path / "analysis.json").read_text())
    assert data["trim"]["climb"] is True and data["trim"]["zeta"] > 0
    assert data["trim"]["V"] == pytest.approx(0.72)
    assert data["observability"]["signals"] == ["theta", "q"]
    assert not (tmp_path / "stability_map.png").exists()


def test_analyze_slocum_uses_the_sliding_mass(tmp_path, capsys):
    rc = main(["analyze", "--params", "slocum", "--glide-angle", "25", "--no-map", "--out", str(tmp_path)])
    assert rc == 0, capsys.readouterr().err
    data = json.loads((tmp_path / "analysis.json").read_text())
    assert data["margins"]["lqr"]["input"] == "slider_speed_cmd"
    assert data["trim"]["V"] == pytest.approx(0.3)
    assert "slider_speed_cmd->theta" in data["transfer_functions"]


@pytest.mark.parametrize("argv, message", [
    (["--params", "nosuch", "--glide-angle", "25"], "unknown parameter set 'nosuch'"),
    (["--glide-angle", "5"], "no steady glide at a glide angle of 5.00 deg"),
    (["--glide-angle", "25", "--speed", "0.3"], "no steady dive with glide angle 25 deg, speed 0.3 m/s"),
    (["--glide-angle", "95"], "'--glide-angle' flag must be in (0, 90) deg. Got 95.0 instead"),
    (["--glide-angle", "25", "--measured", "pitch"], "'--measured' flag must name outputs among x, z"),
    (["--glide-angle", "25", "--map-angles", "40", "20"], "'--map-angles' flag must satisfy 0 < LO <= HI < 90"),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, capsys, argv, message):
    rc = main(["analyze", *argv, "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("htauv analyze: error: ")
    assert message in err


@pytest.mark.parametrize("argv, message", [
    (["--glide-angle", "-3"], "expected a positive number, got '-3'"),
    (["--glide-angle", "25", "--speed", "fast"], "expected a number, got 'fast'"),
    ([], "one of the arguments --glide-angle --level --hover is required"),
])
def test_malformed_flags_exit_2_with_one_line(capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        main(["analyze", *argv])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert err.count("\n") == 1 and message in err


def test_installed_command_reports_a_missing_trim_in_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "htauv_cli.main", "analyze", "--glide-angle", "5",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120, cwd=ROOT, check=False)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "no steady glide" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_example_runs(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "analyze_glide.py"), str(tmp_path)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "short-period-like pitch oscillation" in proc.stdout
    assert "lqr, elevator R / 10" in proc.stdout
    for name in REPORT_FILES:
        assert (tmp_path / name).stat().st_size > 0, name


def test_progress_bar_draws_on_a_terminal_only(monkeypatch):
    import io

    from htauv_cli.common import progress_bar

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    for stream, shown in ((Terminal(), True), (io.StringIO(), False)):
        monkeypatch.setattr("sys.stderr", stream)
        progress = progress_bar("stability map")
        for fraction in (0.0, 0.5, 1.0):
            progress(fraction)
        assert ("stability map" in stream.getvalue()) is shown


LEVEL_FILES = ("analysis.md", "analysis.json", "bode.png", "poles.png")
"""What analyze writes at level flight and hover (the stability map covers glides)."""


def test_analyze_hover_writes_its_files_and_names_the_lost_modes(tmp_path, capsys):
    out = tmp_path / "hover"
    rc = main(["analyze", "--hover", "--depth", "30", "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert sorted(p.name for p in out.iterdir()) == sorted(LEVEL_FILES)
    for name in ("bode.png", "poles.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    lines = captured.out.splitlines()
    assert lines[0] == ("hover at 30 m: LQR loops at delta_cmd: no loop through the vehicle; piston_speed_cmd: "
                        "phase margin 67.8 deg, |S|max 1.000; thrust_cmd: phase margin 96.6 deg, |S|max 1.000")
    assert lines[1].startswith("the elevator (delta_cmd) has no authority here (V = 0 m/s); modes lost from it: "
                               "thruster lag, pitch pendulum (undamped at rest), along-track position")
    assert lines[2] == "From all inputs together every mode is reachable."
    data = json.loads((out / "analysis.json").read_text(), parse_constant=pytest.fail)  # strict JSON
    assert data["trim_kind"] == "hover" and data["authority"]["delta_cmd"] is False
    assert data["absent_loops"]["lqr"]["input"] == "delta_cmd" and "lqr" not in data["margins"]
    assert "delta_cmd->theta" in data["absent_transfer_functions"]
    assert "delta_cmd->theta" not in data["transfer_functions"]
    lost = [m["name"] for m in data["controllability"][0]["lost_modes"]]
    assert data["controllability"][0]["signals"] == ["delta_cmd"] and "surge drift (no drag at rest)" in lost
    assert "## Actuator authority" in (out / "analysis.md").read_text()


def test_analyze_level_flight(tmp_path, capsys):
    out = tmp_path / "level"
    rc = main(["analyze", "--level", "--speed", "1.0", "--depth", "30", "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert sorted(p.name for p in out.iterdir()) == sorted(LEVEL_FILES)
    assert captured.out.startswith("level flight at 1.000 m/s, 30 m, pitch 0.00 deg, thrust 6.056 N: LQR loops at "
                                   "delta_cmd: phase margin")
    data = json.loads((out / "analysis.json").read_text(), parse_constant=pytest.fail)
    assert data["trim_kind"] == "level" and data["inputs_in_use"] == ["delta_cmd", "piston_speed_cmd", "thrust_cmd"]
    assert set(data["margins"]) == {"lqr", "lqr at piston_speed_cmd", "lqr at thrust_cmd"}
    assert "thrust_cmd->V" in data["transfer_functions"] and data["absent_loops"] == {}
    assert data["trim"]["thrust"] == pytest.approx(6.056, rel=1e-12)  # KD0 V^2 of the preset (6.056 kg/m, 1 m/s)
