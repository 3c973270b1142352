"""Check 7: ``htauv mpc`` on a short mission, its error exits, and the example script."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

from htauv_cli.main import main

ROOT = Path(__file__).resolve().parents[1]
SHORT = ["--cycles", "1", "--depth", "2:12", "--glide-angle", "25"]


def test_cli_short_mission_writes_outputs(tmp_path, capsys):
    rc = main(["mpc", "--params", "htauv", *SHORT, "--out", str(tmp_path)])
    assert rc == 0
    out = capsys.readouterr().out
    assert "pitch RMS error, whole mission [deg]" in out and "| MPC | PID | no elevator |" in out
    for name in ("mission_mpc.csv", "mission_pid.csv", "mission_no_elevator.csv", "mission.png", "summary.md"):
        assert (tmp_path / name).is_file()
    with open(tmp_path / "mission_mpc.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert "delta_cmd [rad]" in header and "solve_time [s]" in header and "phase [-]" in header


@pytest.mark.parametrize("flags, message", [
    (["--horizon", "0"], "The 'mpc.horizon' setting must be in [1, 250]. Got 0 instead."),
    (["--depth", "50:5"], "The '--depth' range must be SHALLOW:DEEP with SHALLOW < DEEP. Got 50:5 m"),
    (["--glide-angle", "60"], "no steady dive with glide angle 60 deg"),
    (["--glide-angle", "5"], "no steady glide at a glide angle of 5.00 deg"),
    (["--glide-angle", "95"], "The '--glide-angle' flag must be in (0, 90) deg. Got 95.0 instead."),
])
def test_cli_bad_flags_exit_with_one_line(tmp_path, capsys, flags, message):
    rc = main(["mpc", "--no-baselines", "--out", str(tmp_path), *flags])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("htauv mpc: error: ")
    assert message in err


def test_cli_negative_weight_in_settings_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[mpc.weights]\ntheta = -1.0\n")
    rc = main(["mpc", "--settings", str(bad), "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert "The 'mpc.weights.theta' setting must be in [0.0, inf] 1/rad^2. Got -1.0 instead." in err


def test_cli_malformed_depth_is_an_argparse_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["mpc", "--depth", "fifty", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "expected SHALLOW:DEEP in metres" in capsys.readouterr().err


def test_example_script_runs(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "mpc_mission.py"), str(tmp_path)],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "| pitch RMS error, whole mission [deg] |" in proc.stdout
    assert (tmp_path / "mission.png").is_file()
