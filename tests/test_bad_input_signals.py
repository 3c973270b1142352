"""Signals at random moments of the commands that fly (``mpc``, ``mission``, ``cosim --plan``, ``campaign``):
SIGINT exits 130 and SIGTERM 143 with one line on stderr and no traceback, wherever they land (the
toolkit's imports, a trim, the integrator, the QP, a worker pool or cluster starting); the output folder
is unchanged, except that a campaign keeps its finished rows, never an interrupted run. After 20 signals
(seeded moments, both signals, to the process or its whole group as a terminal's Ctrl-C and ``timeout``
do, Ctrl-C twice) on a processes and a Dask campaign, ``--resume`` completes the dataset of an
uninterrupted campaign, and no process of a campaign outlives it.

Each command runs as a subprocess in its own session; every wait is bounded and the session is killed in
a ``finally`` block.
"""

from __future__ import annotations

import contextlib
import os
import random
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pyarrow as pa
import pytest
from campaign_support import CAMPAIGN_SHORT, canonical, write_campaign

from controller.campaign import load_campaign, read_rows, run_campaign
from controller.campaign.store import RUNS_DIR, row_schema
from controller.campaign.task import run_task

ROOT = Path(__file__).resolve().parents[1]

SEED = 20
"""Seed of the signals' moments."""
STARTUP_TIMEOUT = 60.0
"""s: longest wait for a command to handle the stop signals."""
EXIT_TIMEOUT = 60.0
"""s: longest wait for a command to exit after the signal."""
OUTLIVE_TIMEOUT = 5.0
"""s: how long a process of the command's session may take to end after the command exited (the
multiprocessing resource tracker ends when it sees the command's end)."""
TWICE_GAP = 0.3
"""s between the two signals of Ctrl-C pressed twice."""
FINAL_TIMEOUT = 240.0
"""s: longest wait for the last, uninterrupted resume of a campaign."""

SHORT_CAMPAIGN = "seed = 3\n" + CAMPAIGN_SHORT
"""Four runs of a 2-5 m cycle under the piston-only baseline: a campaign of a few seconds."""

PLAN = """name = "signals"
[start]
depth = 2.0
[envelope]
top = 0.0
bottom = 50.0
[[legs]]
kind = "glide"
cycles = 10
shallow_depth = 2.0
deep_depth = 40.0
glide_angle = 0.4363
[[legs]]
kind = "surface"
"""
"""A plan of ten glide cycles and a surfacing (about 2.5 h of mission): far longer than the moments of the
signals, on any machine."""

LINE = re.compile(r"htauv( [a-z]+)?: (interrupted|terminated \(SIGTERM\)); [^\n]+\n")
"""The one line of an interrupted command (``htauv:`` alone while the toolkit is still being imported)."""

SIGTERM_BIT = 1 << (signal.SIGTERM - 1)


def _env() -> dict[str, str]:
    return dict(os.environ, MPLBACKEND="Agg",
                PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))


def _handles_sigterm(pid: int) -> bool:
    """Whether the process has a SIGTERM handler (Linux's /proc; elsewhere: assumed after a second)."""
    status = Path(f"/proc/{pid}/status")
    if not status.parent.exists():
        return True
    with contextlib.suppress(OSError):
        for line in status.read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) & SIGTERM_BIT)
    return False


def _session(sid: int) -> list[int]:
    """The processes of session ``sid`` that still run (zombies are not)."""
    try:
        import psutil
    except ImportError:  # pragma: no cover - /proc: "pid (name) state ppid pgrp session ..."
        pids = []
        for stat in Path("/proc").glob("[0-9]*/stat"):
            with contextlib.suppress(OSError):
                fields = stat.read_text().rpartition(")")[2].split()
                if int(fields[3]) == sid and fields[0] != "Z":
                    pids.append(int(stat.parent.name))
        return pids
    alive = []
    for proc in psutil.process_iter():
        with contextlib.suppress(psutil.Error, OSError):
            if os.getsid(proc.pid) == sid and proc.status() != psutil.STATUS_ZOMBIE:
                alive.append(proc.pid)
    return alive


def _outliving(sid: int) -> list[int]:
    deadline = time.monotonic() + OUTLIVE_TIMEOUT
    while (alive := _session(sid)) and time.monotonic() < deadline:
        time.sleep(0.05)
    return alive


def _row_files(out: Path) -> int:
    runs = out / RUNS_DIR
    return sum(1 for p in runs.glob("run-*.parquet")) if runs.is_dir() else 0


def interrupt(args: list[str], signum: int, delay: float, cwd: Path, *, group: bool = False,
              twice: bool = False, after_row: Path | None = None) -> tuple[int | None, str, list[int]]:
    """Start ``htauv ARGS``, send ``signum`` ``delay`` s after it handles the stop signals (with
    ``after_row``: after it wrote a row file into that campaign folder) to it, or to its process group
    with ``group``, and a second time after :data:`TWICE_GAP` with ``twice``; its exit status (None if it
    had ended before the signal), stderr, and the processes of its session still running."""
    rows = _row_files(after_row) if after_row is not None else 0
    proc = subprocess.Popen([sys.executable, "-m", "htauv_cli.main", *args], cwd=cwd, env=_env(),
                            start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while not _handles_sigterm(proc.pid) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        assert proc.poll() is None and time.monotonic() < deadline, f"htauv {args[0]} never started: {proc.args}"
        deadline = time.monotonic() + FINAL_TIMEOUT
        while (after_row is not None and _row_files(after_row) <= rows and proc.poll() is None
               and time.monotonic() < deadline):
            time.sleep(0.01)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=delay)
        sent = proc.poll() is None
        if sent:
            (os.killpg if group else os.kill)(proc.pid, signum)
            if twice:
                time.sleep(TWICE_GAP)
                with contextlib.suppress(ProcessLookupError):
                    (os.killpg if group else os.kill)(proc.pid, signum)
        _, err = proc.communicate(timeout=EXIT_TIMEOUT)
        return (proc.returncode if sent else None), err, _outliving(proc.pid)
    finally:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def assert_one_line(status: int | None, err: str, signum: int, args: list[str]) -> None:
    assert status is not None, f"htauv {' '.join(args)} ended before the signal: make the case longer"
    assert status == 128 + signum, err
    assert LINE.fullmatch(err), err
    assert "Traceback" not in err


def _listing(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, built_fmu, htauv_model) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("signal_inputs")
    (folder / "plan.toml").write_text(PLAN, encoding="utf-8")
    return {"folder": folder, "plan": folder / "plan.toml", "fmu": built_fmu(htauv_model, 2, "cs"),
            "campaign": write_campaign(folder, SHORT_CAMPAIGN, "short.toml")}


@pytest.fixture(scope="module")
def reference(inputs, tmp_path_factory) -> list[dict]:
    """The short campaign's rows, flown uninterrupted in this process."""
    return canonical(run_campaign(inputs["campaign"], tmp_path_factory.mktemp("reference") / "c",
                                  executor="serial").rows)


COMMANDS = {
    "mpc": ["mpc", "--cycles", "10"],
    "mission": ["mission", "{plan}"],
    "cosim": ["cosim", "--fmu", "{fmu}", "--plan", "{plan}"],
}
"""The commands that fly one mission per controller, each longer than the moments of its signals."""

MOMENTS_PER_COMMAND = 3
LATEST_MOMENT = 4.0
"""s after the command handles the signals: the moments are uniform in (0, this)."""
AFTER_ROW_MOMENT = 0.4
"""s: a campaign's signal after one of its rows is written comes uniform in (0, this) later (the other
runs in flight, finishing)."""


OSQP_SIGNAL_AFTER = 0.3
"""s into a solve that never converges when SIGINT arrives."""
OSQP_STOP_TIME = 5.0
"""s: the interrupted solve returns within this."""


def test_a_ctrl_c_that_osqp_takes_during_a_solve_stops_the_command(settings):
    """OSQP takes SIGINT itself while it solves (Python's handler does not run) and returns the status
    "interrupted"; the backend raises the interruption instead of reporting a failed solve."""
    import numpy as np

    from controller.mpc.backends.base import QpProblem
    from controller.mpc.backends.osqp_solver import OsqpBackend
    from controller.settings import replace_settings
    from plant import interrupts

    n = 40
    rng = np.random.default_rng(SEED)
    M = rng.standard_normal((n, n))
    P, A = M @ M.T + np.eye(n), rng.standard_normal((2 * n, n))
    problem = QpProblem(P=P, q=rng.standard_normal(n), A=A, l=-np.ones(2 * n), u=np.ones(2 * n),
                        P_entries=tuple(reversed(np.nonzero(np.triu(np.ones((n, n), dtype=bool)).T))),
                        A_entries=tuple(reversed(np.nonzero(np.ones((2 * n, n), dtype=bool).T))),
                        bound_rows=np.array([], dtype=int), bound_scale=np.array([]))
    # no termination check: ten million iterations, far longer than the signal's moment
    endless = replace_settings(settings, mpc={"osqp": {"check_termination": 0, "max_iter": 10_000_000,
                                                       "time_limit": 1e3}})
    backend = OsqpBackend(problem, endless.mpc)
    timer = threading.Timer(OSQP_SIGNAL_AFTER, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    with interrupts.stop_signals(), pytest.raises(interrupts.Interrupted, match="SIGINT"):
        timer.start()
        try:
            backend.solve()
        finally:
            timer.cancel()
    assert time.monotonic() - start < OSQP_STOP_TIME


MISSION_SIGNAL_AFTER = 0.5
"""s into a closed loop (most of it in CVODES) when SIGINT or SIGTERM arrives."""


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_in_the_integrator_stops_the_closed_loop_silently(signum, model, settings, capfd):
    """CasADi's integrator looks for Ctrl-C in its callback and fails the step ("rhs failed"); held until
    the step returns, the signal stops the run as an interruption, not as a plant failure, and nothing
    is printed."""
    from controller.kinds import make_controller
    from controller.missions.closed_loop import run_mission
    from plant import interrupts

    controller = make_controller("no_elevator", model, settings)
    timer = threading.Timer(MISSION_SIGNAL_AFTER, os.kill, (os.getpid(), signum))
    with interrupts.stop_signals(), pytest.raises(interrupts.Interrupted) as stopped:
        timer.start()
        try:
            run_mission(controller, seed=1)
        finally:
            timer.cancel()
    assert stopped.value.signum == signum and stopped.value.exit_status == 128 + signum
    out, err = capfd.readouterr()
    assert out == err == ""


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_signal_stops_a_flight_wherever_it_lands_and_leaves_nothing(command, inputs, tmp_path):
    rng = random.Random(f"{SEED}-{command}")
    args = [a.format(**{k: str(v) for k, v in inputs.items()}) for a in COMMANDS[command]]
    before = sorted(p.name for p in tmp_path.iterdir())
    for k in range(MOMENTS_PER_COMMAND):
        signum = (signal.SIGINT, signal.SIGTERM)[k % 2]
        full = [*args, "--out", str(tmp_path / "out")]
        status, err, alive = interrupt(full, signum, rng.uniform(0.0, LATEST_MOMENT), tmp_path,
                                       group=k == 2)
        assert_one_line(status, err, signum, full)
        assert sorted(p.name for p in tmp_path.iterdir()) == before  # no --out, no .out.*.partial
        assert not alive


def _check_rows(out: Path, expected: Callable[[int, str], dict]) -> int:
    """The rows an interrupted campaign kept are whole and those its runs give uninterrupted
    (``expected(run_id, controller)``); how many."""
    runs = out / RUNS_DIR
    if not runs.is_dir() or not any(p.suffix == ".parquet" and not p.name.startswith(".") for p in runs.iterdir()):
        return 0
    assert not [p for p in runs.iterdir() if p.name.endswith(".partial")]
    kept = canonical(read_rows(out))
    assert all(expected(r["run_id"], r["controller"]) == r for r in kept)
    return len(kept)


def _rows_of(reference: list[dict]) -> Callable[[int, str], dict]:
    rows = {(r["run_id"], r["controller"]): r for r in reference}
    return lambda run_id, controller: rows[(run_id, controller)]


SERIAL_RUNS = 100
"""Runs of the serial campaign (``--runs``): far more than it flies before its signal."""


def test_a_signal_to_a_serial_campaign_keeps_only_finished_rows(inputs, tmp_path):
    spec = load_campaign(inputs["campaign"])

    def alone(run_id: int, controller: str) -> dict:
        return canonical(pa.Table.from_pylist([run_task(spec, run_id, controller).row], schema=row_schema(spec)))[0]

    rng = random.Random(f"{SEED}-serial")
    out = tmp_path / "c"
    args = ["campaign", str(inputs["campaign"]), "--out", str(out), "--executor", "serial", "--runs",
            str(SERIAL_RUNS), "--resume"]
    # anywhere in the first seconds, then while the runs after the first row fly
    for signum, after_row in ((signal.SIGINT, False), (signal.SIGTERM, True)):
        delay = rng.uniform(0.0, AFTER_ROW_MOMENT if after_row else LATEST_MOMENT)
        status, err, alive = interrupt(args, signum, delay, tmp_path, after_row=out if after_row else None)
        assert_one_line(status, err, signum, args)
        assert not alive
        kept = _check_rows(out, alone)
        assert not (out / "summary.md").exists()
    assert kept >= 1


ATTEMPTS = {"processes": 10, "dask": 10}
"""Interrupted attempts per executor: 20 moments in all."""
EARLY_MOMENT = 2.5
"""s: the moments are uniform in (0, this) after the command handles the signals (the imports, the trims,
the pool or the cluster starting, the first runs), but those of the attempts :data:`AFTER_ROW`, which
come after the attempt's first row (:data:`AFTER_ROW_MOMENT`)."""
AFTER_ROW = (2, 6)
TWICE = 2
"""The attempt of the processes campaign that gets Ctrl-C twice."""


@pytest.mark.parametrize("executor", sorted(ATTEMPTS))
def test_signals_at_random_moments_then_resume_give_the_uninterrupted_dataset(executor, inputs, reference,
                                                                              tmp_path):
    """Check 2: SIGINT and SIGTERM at random moments, each attempt resuming the last, then --resume."""
    rng = random.Random(f"{SEED}-{executor}")
    out = tmp_path / "c"
    base = ["campaign", str(inputs["campaign"]), "--out", str(out), "--executor", executor, "--workers", "2"]
    for k in range(ATTEMPTS[executor]):
        signum = (signal.SIGINT, signal.SIGTERM)[k % 2]
        late = k in AFTER_ROW
        delay = rng.uniform(0.0, AFTER_ROW_MOMENT if late else EARLY_MOMENT)
        args = base + (["--resume"] if k else [])
        status, err, alive = interrupt(args, signum, delay, tmp_path, group=k % 4 == 1, after_row=out if late else None,
                                       twice=k == TWICE and executor == "processes")
        assert not alive, f"attempt {k} ({signal.Signals(signum).name} at {delay:.2f} s) left {alive}"
        if status is None:  # the campaign ended before the signal: it is complete
            assert _check_rows(out, _rows_of(reference)) == len(reference), f"attempt {k} ended early: {err}"
            continue
        assert_one_line(status, err, signum, args)
        _check_rows(out, _rows_of(reference))
    status, err, alive = interrupt(base + ["--resume"], signal.SIGINT, FINAL_TIMEOUT, tmp_path)
    assert status is None and not alive, err  # the last attempt ran to its end, uninterrupted
    assert canonical(read_rows(out)) == reference
    assert (out / "summary.md").exists()
