"""``htauv fmu build`` and the FMU example, run as a user would."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from htauv_cli.main import main
from plant import GliderModel, load_params

ROOT = Path(__file__).resolve().parents[1]


def test_fmu_build_writes_a_valid_fmu(tmp_path, capsys):
    out = tmp_path / "plant.fmu"
    assert main(["fmu", "build", "--params", "htauv", "--fmi", "3", "--interface", "cs", "--out", str(out),
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    model = GliderModel(load_params("htauv"))
    assert summary["fmu"] == str(out) and summary["state"] == model.nx and summary["input"] == model.nu
    # outputs: the model's outputs, of which the states among them are one variable each
    assert summary["output"] == model.ny and summary["parameter"] == model.n_params
    assert validate_fmu(str(out)) == []
    md = read_model_description(out)
    assert md.fmiVersion == "3.0" and md.coSimulation is not None and md.modelExchange is None


def test_fmu_build_prints_a_summary(tmp_path, capsys):
    assert main(["fmu", "build", "--params", "slocum", "--out", str(tmp_path / "s.fmu")]) == 0
    text = capsys.readouterr().out
    assert "FMI 2.0 Co-Simulation and Model Exchange of 'slocum'" in text and "fixed RK4 step 0.05 s" in text


@pytest.mark.parametrize("argv,message", [
    (["--out", "x.zip"], "must end in '.fmu'"),
    (["--out", "x.fmu", "--cc", "no-such-compiler"], "no C compiler found"),
    (["--out", "x.fmu", "--params", "no_such_preset_file.toml"], "no_such_preset_file"),
])
def test_fmu_build_errors_are_one_line_exit_2(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(["fmu", "build", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_fmu_build_without_a_compiler_on_path(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    assert main(["fmu", "build", "--out", str(tmp_path / "x.fmu")]) == 2
    assert "no C compiler found" in capsys.readouterr().err


def test_bad_flags_exit_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["fmu", "build", "--fmi", "4", "--out", "x.fmu"])
    assert info.value.code == 2
    assert "invalid choice: 4" in capsys.readouterr().err


def test_build_fmu_example_runs(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "build_fmu.py"), str(tmp_path)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "0 validation problems" in proc.stdout
    lines = [line for line in proc.stdout.splitlines() if "depth" in line]
    assert len(lines) == 2
    # both interfaces end at the same depth to the printed precision
    assert lines[0].split("depth")[1] == lines[1].split("depth")[1]
    assert (tmp_path / "htauv.fmu").is_file()


def test_cosim_example_runs(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "cosim_mpc.py"), str(tmp_path)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    rel = [float(line.rsplit("(", 1)[1].split()[0]) for line in proc.stdout.splitlines() if "of its range" in line]
    assert len(rel) == 4 and max(rel) <= 1e-4  # the FMU and the CasADi plant on the same RK4 step agree
    assert (tmp_path / "cosim_fmu.csv").stat().st_size > 0
