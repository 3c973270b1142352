"""Benchmark of the MPC's C core against the Python controller: parity and time per step.

Two recorded closed loops of the Python controller with the core's settings
(``controller/mpc/export/core.toml``), measurement noise and 2 % dropouts, are replayed through a fresh
Python controller and a fresh C one:

- the 3600 s sawtooth (as many 5-50 m cycles as fit), the phase logic in the mission (``[mpc] backend``);
- the survey plan (``examples/missions/survey.toml``), every leg as the core's mode and set points, the
  phase rule the core's own (``htauv_mpc_step``) against its Python twin (``CommandedMission``).

Printed per run: the largest command difference as a fraction of each input's range (parity asks for at
most 1e-9), steps whose phase, QP status or iteration count differ, the fallbacks used, the iterations
(median, largest) against ``max_iter``, and the wall time of a whole step and of the QP alone (median, p95,
max) on each side; and the cost of two C instances stepped in turn (their solver workspaces swapped).
Run: ``python benchmarks/bench_mpc_core.py``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from controller.missions.closed_loop import run_mission
from controller.missions.plan import load_plan
from controller.missions.plan_flight import PlanMission
from controller.mpc.controller import MpcController
from controller.mpc.export.build import core_settings_file
from controller.mpc.export.commanded import CommandedMission, leg_commands
from controller.settings import load_settings, replace_settings
from plant import GliderModel, load_params

SURVEY = Path(__file__).resolve().parents[1] / "examples" / "missions" / "survey.toml"


def _replay(ctrl, t, y, commands=None, legs=None):
    times = np.empty(len(t))
    u = np.empty((len(t), ctrl.model.nu))
    for k, (tk, yk) in enumerate(zip(t, y)):
        if commands is not None:
            ctrl.mission.command(*commands[int(legs[k])])
        start = time.perf_counter()
        u[k] = ctrl.step(tk, yk)
        times[k] = time.perf_counter() - start
    return u, times, ctrl.log()


def _ms(v: np.ndarray) -> str:
    return " / ".join(f"{1e3 * x:.3f}" for x in np.percentile(v, [50, 95, 100]))


def compare(name: str, model, make, t, y, commands=None, legs=None) -> None:
    """Replay ``(t, y)`` through the controllers ``make(backend)`` and print the table rows."""
    results = {b: _replay(make(b), t, y, commands, legs) for b in ("python", "c")}
    (up, tp, lp), (uc, tc, lc) = results["python"], results["c"]
    ranges = np.array([a.high - a.low for a in model.actuators])
    diff = np.max(np.abs(up - uc) / ranges, axis=0)
    differ = {k: int(np.count_nonzero(lp[k] != lc[k])) for k in ("phase", "status", "iterations", "fallback")}
    fallbacks = {int(v): int(n) for v, n in zip(*np.unique(lc["fallback"], return_counts=True))}
    print(f"\n{name}: {len(t)} steps")
    print("  largest command difference / range: " + ", ".join(f"{n} {d:.1e}" for n, d in
                                                                zip(model.input_names, diff)))
    print(f"  steps that differ: {differ}")
    print(f"  fallbacks (0 QP, 1 shifted plan, 2 LQR): {fallbacks}")
    print(f"  iterations: median {np.median(lc['iterations']):.0f}, largest {lc['iterations'].max():.0f}")
    print("  ms (median / p95 / max)     whole step                QP update and solve")
    print(f"  Python                      {_ms(tp):25s} {_ms(lp['solve_time'])}")
    print(f"  C                           {_ms(tc):25s} {_ms(lc['solve_time'])}")


def swap_cost(model, settings, t, y, repeats: int = 3) -> None:
    """The C step's time with one instance and with two stepped in turn (each phase's solver workspace
    swapped between them at every step): the least of ``repeats`` replays, per step."""
    def run(n: int) -> float:
        best = np.inf
        for _ in range(repeats):
            ctrls = [MpcController(model, settings) for _ in range(n)]
            start = time.perf_counter()
            for tk, yk in zip(t, y):
                for c in ctrls:
                    c.step(tk, yk)
            best = min(best, (time.perf_counter() - start) / (n * len(t)))
        return best

    one, two = run(1), run(2)
    size = MpcController(model, settings)._core
    nbytes = size.core._lib.htauv_mpc_size() if size is not None else 0
    print(f"\nC instances: {1e6 * one:.1f} us a step alone, {1e6 * two:.1f} us each when two alternate "
          f"(the swap: {1e6 * (two - one):.1f} us); sizeof(htauv_mpc) = {nbytes / 1024:.0f} KiB")


def main() -> None:
    model = GliderModel(load_params("htauv"))
    core = load_settings(core_settings_file())
    print(f"core settings: max_iter {core.mpc.osqp.max_iter}, polishing {core.mpc.osqp.polishing}")
    long = replace_settings(core, mission={"cycles": 100, "max_duration": 3600.0})
    record = run_mission(MpcController(model, long), noise=True, dropout=0.02, seed=1)
    measured = MpcController(model, long).measured
    y = np.column_stack([record.log[f"{n}_meas"] for n in measured])
    compare("3600 s sawtooth", model,
            lambda b: MpcController(model, replace_settings(long, mpc={"backend": b})), record.log["t"], y)
    swap_cost(model, replace_settings(long, mpc={"backend": "c"}), record.log["t"][:1200], y[:1200])

    plan = load_plan(SURVEY)
    base = MpcController(model, core, PlanMission(model, plan, core))
    record = run_mission(base, noise=True, dropout=0.02, seed=1, x0=base.mission.rest_state())
    y = np.column_stack([record.log[f"{n}_meas"] for n in measured])
    commands = leg_commands(base.mission.phases, [leg.values for leg in plan.legs])

    def commanded(backend: str) -> MpcController:
        s = replace_settings(core, mpc={"backend": backend})
        return MpcController(model, s, CommandedMission(PlanMission(model, plan, s), s.mission.turn_lead_time))

    compare("survey plan (mode and set points per leg)", model, commanded, record.log["t"], y, commands,
            record.log["leg"])


if __name__ == "__main__":
    main()
