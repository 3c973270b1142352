"""The plant's CLI: trim, simulate, demo; JSON output; bad flags exit 2 with one line."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from htauv_cli.main import main


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "htauv_cli.main", *args], capture_output=True, text=True,
                          timeout=300, check=False)


def test_trim_json_slocum(capsys):
    assert main(["trim", "--params", "slocum", "--glide-angle", "25", "--speed", "0.3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert math.degrees(data["alpha"]) == pytest.approx(2.023, rel=5e-3)
    assert data["m_0"] == pytest.approx(0.0473, rel=5e-3)
    assert data["residual"] <= 1e-9 and data["climb"] is False
    assert {"theta", "v1", "v3", "q", "r_p1", "m_b", "V", "zeta"} <= set(data)


def test_trim_climb_table(capsys):
    assert main(["trim", "--glide-angle", "25", "--piston", "-0.05", "--climb"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("steady climb of 'htauv'") and "delta" in out and "deg" in out


def test_simulate_writes_files(tmp_path, capsys):
    assert main(["simulate", "--glide-angle", "25", "--piston", "0.05", "--duration", "20",
                 "--elevator-cmd", "20", "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["t"] == 20.0 and data["surfaced"] is False
    assert (tmp_path / "simulation.csv").stat().st_size > 0 and (tmp_path / "simulation.png").exists()


def test_simulate_with_input_table(tmp_path, capsys):
    table = tmp_path / "u.csv"
    table.write_text("t,delta_cmd,piston_speed_cmd\n0,0.2,0.002\n10,0.1,0\n")
    assert main(["simulate", "--depth", "5", "--duration", "20", "--inputs", str(table), "--out",
                 str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["delta_cmd"] == 0.1 and data["d_p"] == pytest.approx(0.02, rel=1e-6)


def test_demo_prints_table(tmp_path):
    proc = run_cli("demo", "--duration", "100", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert "dive" in proc.stdout and "climb" in proc.stdout
    assert (tmp_path / "elevator_effect.png").exists() and (tmp_path / "elevator_effect.csv").exists()


@pytest.mark.parametrize("args, message", [
    (["trim", "--glide-angle", "abc"], "argument --glide-angle: expected a number, got 'abc'"),
    (["trim", "--glide-angle", "-5"], "argument --glide-angle: expected a positive number"),
    (["trim", "--params", "nosuch", "--glide-angle", "25"], "unknown parameter set 'nosuch'"),
    (["trim", "--glide-angle", "5"], "shallowest the hydrodynamics allow"),
    (["trim", "--glide-angle", "30"], "piston stroke limit"),
    (["trim", "--params", "slocum", "--glide-angle", "25"], "exactly 2 fixed quantities"),
    (["trim", "--bogus"], "unrecognized arguments: --bogus"),
    (["simulate", "--duration", "0"], "argument --duration: expected a positive number"),
    (["simulate", "--inputs", "/nonexistent.csv", "--duration", "5"], "no such input table"),
    (["simulate", "--params", "slocum", "--elevator-cmd", "5", "--duration", "5"],
     "need a vehicle with an elevator and a piston"),
    (["demo", "--params", "slocum"], "needs an elevator and a piston"),
    (["nosuchcommand"], "invalid choice: 'nosuchcommand'"),
])
def test_bad_flags_exit_2_with_one_line(args, message, tmp_path):
    proc = run_cli(*args, *(["--out", str(tmp_path)] if args[0] in ("simulate", "demo") else []))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert message in lines[0] and "Traceback" not in proc.stderr


def test_trim_level_and_hover(capsys):
    assert main(["trim", "--level", "--speed", "1.0", "--depth", "30", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["kind"] == "level" and data["residual"] <= 1e-9 and data["z"] == 30.0
    assert data["thrust"] == pytest.approx(6.056, rel=1e-12) and data["P_propulsion"] > 0  # the preset's KD0 V^2
    assert main(["trim", "--level", "--speed", "1.0", "--depth", "30", "--pitch", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("level flight of 'htauv' at 30 m and 1 m/s (residual ")
    assert "  theta                         1 deg    pitch angle" in out
    assert main(["trim", "--hover", "--depth", "30"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("hover of 'htauv' at 30 m (residual ") and "-0 " not in out
    assert main(["trim", "--params", "slocum", "--hover", "--depth", "10", "--json"]) == 0  # no thrusters needed
    assert json.loads(capsys.readouterr().out)["kind"] == "hover"


def test_simulate_starts_in_level_flight_and_takes_a_thrust_command(tmp_path, capsys):
    """More thrust than the level trim's: the vehicle speeds up; a hover stays put."""
    assert main(["simulate", "--level", "--speed", "1.0", "--depth", "30", "--thrust-cmd", "9", "--duration", "60",
                 "--json", "--out", str(tmp_path / "a")]) == 0
    fast = json.loads(capsys.readouterr().out)
    assert fast["V"] > 1.15 and fast["thrust"] == pytest.approx(9.0) and fast["E_propulsion"] > 0.0
    assert main(["simulate", "--hover", "--depth", "30", "--duration", "60", "--json",
                 "--out", str(tmp_path / "b")]) == 0
    still = json.loads(capsys.readouterr().out)
    assert still["z"] == pytest.approx(30.0, abs=1e-9) and still["V"] == 0.0 and still["E_hotel"] > 0.0
