"""Campaigns: the same rows on every executor (check 1), nothing lost on a kill and --resume completes
the same dataset, a run that raises is a row (check 2), a replay reproduces its run (check 3), the
report's rank correlations are scipy's and its figures are written (check 5)."""

from __future__ import annotations

import contextlib
import csv
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from campaign_support import CAMPAIGN_SHORT, CONTROLLERS, RUNS, canonical, write_campaign
from scipy import stats

from controller.campaign import load_campaign, read_rows, replay_run, run_campaign
from controller.campaign.report import FIGURES, REPORT_METRICS
from controller.campaign.store import RUNS_DIR, TIMESERIES_DIR
from controller.kinds import CONTROLLER_KINDS
from htauv_cli.main import main

ROOT = Path(__file__).resolve().parents[1]

KILL_AFTER = RUNS * len(CONTROLLERS) // 2
"""Rows on disk when the client is killed (half the campaign)."""
KILL_TIMEOUT = 240.0
"""s: longest wait for those rows."""
MIN_FIGURE_BYTES = 10_000
"""A written figure is at least this large (an empty PNG is ~2 kB)."""

RK4_MATCH = 1e-3
"""Relative agreement of a run's metrics on RK4 (0.1 s step) and on CVODES."""

COMPILED_MATCH = 1e-12
"""Relative agreement of a run's metrics on the compiled RK4 step and on the same step uncompiled
(the same arithmetic; only the evaluation order of CasADi's virtual machine and the C compiler's may differ)."""

@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory) -> Path:
    return write_campaign(tmp_path_factory.mktemp("campaign"))


@pytest.fixture(scope="module")
def serial(campaign_file, tmp_path_factory):
    """The campaign flown serially in this process: ``(folder, result)``, the reference dataset."""
    out = tmp_path_factory.mktemp("serial") / "c"
    return out, run_campaign(campaign_file, out, executor="serial")


def test_every_run_is_a_row_and_a_run_that_raises_is_recorded(serial):
    out, result = serial
    rows = result.rows
    assert rows.num_rows == RUNS * len(CONTROLLERS) == result.flown
    assert sorted(set(rows["controller"].to_pylist())) == sorted(CONTROLLERS)
    errors = [r for r in rows.to_pylist() if r["status"] == "error"]
    assert errors and result.failed >= len(errors)
    for r in errors:
        assert r["piston.stroke_max"] < 0.055 and "mission.piston_dive" in r["error"]
        assert math.isnan(r["pitch_rms"])
    flown = [r for r in rows.to_pylist() if r["status"] != "error"]
    assert all(r["piston.stroke_max"] >= 0.055 for r in flown)
    assert all(r["completed"] == (r["status"] == "completed") for r in rows.to_pylist())
    assert all(r["dropouts"] > 0 and np.isfinite(r["pitch_rms"]) for r in flown)
    # the file names the columns' units; the time series of run 0 are kept
    schema = pq.read_schema(next((out / RUNS_DIR).glob("*.parquet")))
    assert schema.field("hydrodynamics.KM").metadata[b"unit"] == b"kg/rad"
    assert schema.field("pumping_energy").metadata[b"unit"] == b"J"
    series = sorted((out / TIMESERIES_DIR).glob("*.parquet"))
    assert len(series) == len(CONTROLLERS)
    assert {"t", "theta", "delta_cmd"} <= set(pq.read_table(series[0]).column_names)


@pytest.mark.parametrize("executor", ["processes", "dask"])
def test_every_executor_gives_the_same_rows(executor, campaign_file, serial, tmp_path):
    """Check 1: 40 runs on 2 local processes and on a 2-worker distributed.LocalCluster; this process's
    environment is left as it was (a LocalCluster's nannies set OMP_NUM_THREADS=1 and others in it)."""
    environment = dict(os.environ)
    result = run_campaign(campaign_file, tmp_path / executor, executor=executor, workers=2)
    assert dict(os.environ) == environment
    assert result.flown == RUNS * len(CONTROLLERS)
    assert "2 worker processes" in result.executor or "2 local processes" in result.executor
    assert canonical(result.rows) == canonical(serial[1].rows)


def _row_files(out: Path) -> int:
    folder = out / RUNS_DIR
    return len(list(folder.glob("run-*.parquet"))) if folder.is_dir() else 0


def test_a_killed_campaign_keeps_its_rows_and_resumes_to_the_same_dataset(campaign_file, serial, tmp_path, capsys):
    """Check 2: SIGKILL of the client and its workers half-way, then --resume."""
    out = tmp_path / "killed"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    proc = subprocess.Popen([sys.executable, "-m", "htauv_cli.main", "campaign", str(campaign_file), "--out", str(out),
                             "--executor", "processes", "--workers", "2"], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + KILL_TIMEOUT
        while _row_files(out) < KILL_AFTER and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        with contextlib.suppress(ProcessLookupError):  # the client and its worker processes (its own session)
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    kept = read_rows(out)
    total = RUNS * len(CONTROLLERS)
    assert KILL_AFTER <= kept.num_rows < total
    reference = {(r["run_id"], r["controller"]): r for r in canonical(serial[1].rows)}
    assert all(reference[(r["run_id"], r["controller"])] == r for r in canonical(kept))
    assert main(["campaign", str(campaign_file), "--out", str(out), "--resume", "--executor", "serial"]) == 0
    printed = capsys.readouterr().out
    assert f"{total - kept.num_rows} runs flown" in printed
    assert canonical(read_rows(out)) == canonical(serial[1].rows)
    assert not [p for p in out.rglob(".*") if p.is_file()]  # no temporary file left
    # a second --resume has nothing left to fly
    assert main(["campaign", str(campaign_file), "--out", str(out), "--resume", "--executor", "serial"]) == 0
    assert "0 runs flown" in capsys.readouterr().out


def test_a_campaign_refuses_a_folder_with_rows_unless_resumed(campaign_file, serial, capsys):
    out, _ = serial
    assert main(["campaign", str(campaign_file), "--out", str(out)]) == 2
    assert "add --resume" in capsys.readouterr().err


def test_resume_refuses_the_rows_of_another_campaign(campaign_file, serial, tmp_path, capsys):
    other = write_campaign(tmp_path, campaign_file.read_text().replace("seed = 7", "seed = 8"))
    assert main(["campaign", str(other), "--out", str(serial[0]), "--resume"]) == 2
    assert "holds the rows of another campaign" in capsys.readouterr().err


def test_a_replay_reproduces_the_run_exactly(campaign_file, serial, tmp_path, capsys):
    """Check 3: every metric of the replayed run equals the campaign's row (wall time aside)."""
    result = serial[1]
    spec = load_campaign(campaign_file)
    run_id = 5
    replay = replay_run(spec, run_id, tmp_path / "api")
    expected = [r for r in canonical(result.rows) if r["run_id"] == run_id]
    assert canonical(replay.rows) == expected
    assert main(["campaign", str(campaign_file), "--replay", str(run_id), "--controller", "MPC",
                 "--out", str(tmp_path / "cli")]) == 0
    assert "run 5, MPC: completed" in capsys.readouterr().out
    assert canonical(pq.read_table(tmp_path / "cli" / "run.parquet")) == expected[:1]
    assert (tmp_path / "cli" / "mission.png").stat().st_size > MIN_FIGURE_BYTES
    header = (tmp_path / "cli" / "mission_mpc.csv").read_text().splitlines()[0]
    assert "theta [rad]" in header and "delta_cmd [rad]" in header


def test_the_report_gives_scipys_rank_correlations_and_its_figures(serial):
    """Check 5: sensitivity.csv against scipy.stats.spearmanr on the dataset; the figures and tables."""
    out = serial[0]
    rows = read_rows(out)
    names = rows["controller"].to_pylist()
    with open(out / "sensitivity.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    checked = 0
    for entry in table:
        sel = np.array([n == entry["controller"] for n in names])
        x = rows[entry["quantity"]].to_numpy()[sel]
        y = rows[entry["metric"]].to_numpy()[sel]
        ok = np.isfinite(x) & np.isfinite(y)
        if float(entry["rho"]) == float(entry["rho"]):  # not NaN
            ref = stats.spearmanr(x[ok], y[ok])
            assert float(entry["rho"]) == pytest.approx(ref.statistic, rel=1e-12, abs=1e-12)
            assert float(entry["p"]) == pytest.approx(ref.pvalue, rel=1e-9, abs=1e-12)
            checked += 1
    assert checked >= len(CONTROLLERS) * 3
    assert {e["metric"] for e in table} == set(REPORT_METRICS)
    for name in FIGURES:
        assert (out / name).stat().st_size > MIN_FIGURE_BYTES, name
    summary = (out / "summary.md").read_text()
    assert "## The 10 worst runs" in summary
    assert summary.count("--replay") == 10
    assert "| MPC | 20 |" in summary


def test_the_example_campaign_runs(tmp_path):
    """examples/robustness_campaign.py on its first 2 runs (MPC and PID, two worker processes)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "robustness_campaign.py"), str(tmp_path), "2"],
                          capture_output=True, text=True, timeout=300, check=False, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "MPC: 2/2 runs succeeded" in proc.stdout and "PID: 2/2 runs succeeded" in proc.stdout
    assert read_rows(tmp_path).num_rows == 4
    assert (tmp_path / "tornado.png").stat().st_size > MIN_FIGURE_BYTES


def test_ctrl_c_keeps_the_finished_rows_and_says_how_to_resume(tmp_path, capsys, monkeypatch):
    from controller.campaign import run as campaign_run

    text = CAMPAIGN_SHORT
    path = write_campaign(tmp_path, text, "short.toml")
    flown = []
    original = campaign_run.run_task

    def interrupted(*args):
        if len(flown) == 2:
            raise KeyboardInterrupt
        flown.append(args[1:])
        return original(*args)

    monkeypatch.setattr(campaign_run, "run_task", interrupted)
    out = tmp_path / "out"
    assert main(["campaign", str(path), "--out", str(out), "--executor", "serial"]) == 130
    err = capsys.readouterr().err
    assert "interrupted; the finished runs are kept" in err and "--resume" in err
    assert read_rows(out).num_rows == 2 and not (out / "summary.md").exists()
    monkeypatch.setattr(campaign_run, "run_task", original)
    assert main(["campaign", str(path), "--out", str(out), "--executor", "serial", "--resume"]) == 0
    assert read_rows(out).num_rows == 4 and (out / "summary.md").exists()


def test_the_plant_integrator_is_a_campaign_setting(tmp_path):
    """RK4 of a fixed step (the speed option) against the default CVODES: the same runs, close metrics."""
    cvodes = run_campaign(write_campaign(tmp_path, CAMPAIGN_SHORT, "cvodes.toml"), tmp_path / "a", executor="serial")
    rk4_file = write_campaign(tmp_path, CAMPAIGN_SHORT + '[plant]\nintegrator = "rk4"\nrk4_step = 0.1\n', "rk4.toml")
    rk4 = run_campaign(rk4_file, tmp_path / "b", executor="serial")
    assert "plant integrator rk4, step 0.1 s" in rk4.report.read_text()
    a, b = cvodes.rows.to_pylist(), rk4.rows.to_pylist()
    assert [r["status"] for r in a] == [r["status"] for r in b] == ["completed"] * 4
    for x, y in zip(a, b):
        assert x["pitch_rms"] == pytest.approx(y["pitch_rms"], rel=RK4_MATCH)
        assert x["depth_max"] == pytest.approx(y["depth_max"], rel=RK4_MATCH)


def test_a_compiled_plant_flies_the_runs_of_the_uncompiled_one(tmp_path):
    """The RK4 step in machine code (one compilation for every run's model) against the same step on
    CasADi's virtual machine: the same rows."""
    body = CAMPAIGN_SHORT + '[plant]\nintegrator = "rk4"\nrk4_step = 0.1\n'
    plain = run_campaign(write_campaign(tmp_path, body, "plain.toml"), tmp_path / "a", executor="serial")
    fast = run_campaign(write_campaign(tmp_path, body + "compiled = true\n", "fast.toml"), tmp_path / "b",
                        executor="serial")
    assert "plant integrator rk4, step 0.1 s, compiled" in fast.report.read_text()
    a, b = plain.rows.to_pylist(), fast.rows.to_pylist()
    assert [r["status"] for r in b] == ["completed"] * 4
    for x, y in zip(a, b):
        for metric in ("pitch_rms", "depth_max", "elevator_travel", "energy_total"):
            assert x[metric] == pytest.approx(y[metric], rel=COMPILED_MATCH, abs=0.0)


PLAN = """name = "short"
[start]
depth = 10.0
[[legs]]
kind = "inspect"
depth = 10.0
speed = 1.0
distance = 40.0
[[legs]]
kind = "hover"
depth = 10.0
duration = 20.0
"""

CAMPAIGN_PLAN = """runs = 3
[mission]
kind = "plan"
plan = "short.toml"
[controllers.MPC]
kind = "mpc"
[controllers.PID]
kind = "pid"
[uncertain.hydrodynamics]
KM = {distribution = "uniform", relative = 0.2}
[uncertain.energy]
hotel_load = {distribution = "uniform", low = 1.0, high = 5.0}
"""


def test_a_campaign_flies_a_mission_plan(tmp_path):
    """A campaign over a mission plan (level flight, then hover) with model error and an uncertain hotel
    load: every run completes, the energy metrics come from the plant's energy outputs, and a plan that
    needs the no-elevator baseline or cannot fly is refused naming the key."""
    (tmp_path / "short.toml").write_text(PLAN, encoding="utf-8")
    result = run_campaign(write_campaign(tmp_path, CAMPAIGN_PLAN, "plan.toml"), tmp_path / "out", executor="serial")
    rows = result.rows.to_pylist()
    assert [r["status"] for r in rows] == ["completed"] * 6 and {r["controller"] for r in rows} == {"MPC", "PID"}
    for r in rows:
        assert r["energy_total"] > r["energy_buoyancy"] >= 0.0
        assert r["energy_total"] > r["energy.hotel_load"] * r["duration"]  # thrust power besides the hotel load
        assert math.isfinite(r["pitch_rms"])  # over the level leg (the hover holds no pitch)
    bad = CAMPAIGN_PLAN.replace('kind = "pid"', 'kind = "no_elevator"')
    plans = [k.name for k in CONTROLLER_KINDS.values() if k.flies_plans]  # 'mpc', 'pid' and any registered
    assert plans[:2] == ["mpc", "pid"] and "no_elevator" not in plans
    with pytest.raises(Exception, match=re.escape(f"'campaign.controllers.PID.kind' key must be one of {plans}")):
        load_campaign(write_campaign(tmp_path, bad, "bad.toml"))
    (tmp_path / "fast.toml").write_text(PLAN.replace("speed = 1.0", "speed = 3.0"), encoding="utf-8")
    with pytest.raises(Exception, match=r"'campaign.mission.plan' with controller 'MPC': .*legs\[0\] \(inspect\): "
                                        r"'speed' cannot be flown"):
        load_campaign(write_campaign(tmp_path, CAMPAIGN_PLAN.replace("short.toml", "fast.toml"), "fast_c.toml"))
