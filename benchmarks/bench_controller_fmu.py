"""Per-step time of the MPC as C (the controller FMU) beside the Python controller's, and the wall time of
the 3600 s loop with no Python (ecos) beside the Python loop's.

In one run, on the core's settings with the one-step computational delay, each against the CasADi plant on
the plant FMU's RK4 step, with measurement noise:

* the survey plan (``--plan``) and a 3600 s sawtooth, flown by the Python controller (``backend =
  "python"``, every step timed around ``step``) and by the controller FMU through FMPy given the Python
  run's modes and set points step by step (:class:`fmu.controller.FmuController` with its ``schedule``,
  every ``doStep`` timed around the FMI call), both with noise and 2 % dropouts: median, 95th percentile
  and largest step, the QP solve alone as each reports it, the largest iteration count beside the baked
  ``max_iter``, how often the fallback ran, and the largest command difference (check 1);
* the 3600 s sawtooth as plant FMU + controller FMU in ``ecos simulate`` (the SSP of ``htauv fmu ssp``,
  no noise), beside the same loop in Python (the plant FMU through FMPy, the Python controller), wall time.

    python benchmarks/bench_controller_fmu.py [--params htauv] [--plan examples/missions/survey.toml] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from controller.missions.closed_loop import run_mission
from controller.missions.plan import load_plan
from controller.missions.plan_flight import PlanMission
from controller.mpc.controller import MpcController
from controller.settings import load_settings
from fmu.controller.build import build_controller_fmu
from fmu.controller.fmu_controller import FmuController
from fmu.controller.schedule import record_schedule
from fmu.cosim import FmuPlant
from fmu.export import DEFAULT_STEP_SIZE, build_fmu
from fmu.ssp import Component, fmu_variables, loop_connections, write_ssp
from fmu.ssp_run import run_ecos
from plant import GliderModel, load_params

ROOT = Path(__file__).resolve().parents[1]
DURATION = 3600.0
"""Length of the long sawtooth (s)."""

DROPOUT = 0.02
"""Probability of a sensor dropout per signal and step."""


def settings_for(duration: float | None = None):
    path = str(resources.files("controller.mpc.export").joinpath("core.toml"))
    mission = {"cycles": 100, "max_duration": duration} if duration is not None else {}
    return load_settings(path, mpc={"computational_delay": "one_step"}, mission=mission)


class Timed:
    """Wraps a callable, recording the wall time of every call (s)."""

    def __init__(self, fn: Any) -> None:
        self.fn = fn
        self.times: list[float] = []

    def __call__(self, *args: Any) -> Any:
        t0 = time.perf_counter()
        out = self.fn(*args)
        self.times.append(time.perf_counter() - t0)
        return out


def stats(times: list[float] | np.ndarray) -> dict[str, float]:
    v = np.asarray(times, dtype=float) * 1e3
    return {"median_ms": float(np.median(v)), "p95_ms": float(np.percentile(v, 95)), "max_ms": float(v.max())}


def fly(name: str, model: GliderModel, settings, mission_of, fmu_path: Path) -> list[dict[str, Any]]:
    """The mission under the Python controller and under the controller FMU given the Python run's modes and
    set points step by step (:func:`fmu.controller.schedule.record_schedule`): per-step statistics, and the
    largest command difference as a fraction of each input's range."""
    rows = []
    py = MpcController(model, settings, mission_of())
    timed = Timed(py.step)
    py.step = timed  # type: ignore[method-assign,assignment]
    schedule, run = record_schedule(py, rk4_step=DEFAULT_STEP_SIZE, seed=1, dropout=DROPOUT, t_end=DURATION)
    python_u = run.u
    rows.append({"mission": name, "controller": "Python", "steps": len(run.t), **stats(timed.times),
                 "qp_median_ms": float(np.median(run.log["solve_time"]) * 1e3),
                 "qp_max_ms": float(run.log["solve_time"].max() * 1e3),
                 "max_iterations": int(run.log["iterations"].max()), "fallbacks": int((run.log["fallback"] > 0).sum())})
    with FmuController(fmu_path, model, settings, mission_of(), schedule=schedule) as fc:
        timed = Timed(fc._fmu.doStep)
        fc._fmu.doStep = timed  # the FMI call alone
        run = run_mission(fc, rk4_step=DEFAULT_STEP_SIZE, seed=1, dropout=DROPOUT, t_end=DURATION)
        n = min(len(run.u), len(python_u))
        lo, hi = model.input_bounds
        parity = float((np.abs(run.u[:n] - python_u[:n]) / np.where(hi > lo, hi - lo, 1.0)).max())
        rows.append({"mission": name, "controller": "C (FMU)", "steps": len(run.t), **stats(timed.times),
                     "parity": parity,
                     "qp_median_ms": float(np.median(run.log["solve_time"]) * 1e3),
                     "qp_max_ms": float(run.log["solve_time"].max() * 1e3),
                     "max_iterations": int(run.log["iterations"].max()),
                     "fallbacks": int((run.log["fallback"] > 0).sum())})
    return rows


def loops(model: GliderModel, settings, plant_fmu: Path, fmu_path: Path, folder: Path) -> dict[str, float]:
    """The 3600 s sawtooth with no Python (ecos) and in Python (plant FMU, Python controller): wall times."""
    ctrl = MpcController(model, settings)
    links = loop_connections(fmu_variables(plant_fmu), fmu_variables(fmu_path), required=ctrl.measured)
    x0 = dict(zip(model.state_names, map(float, ctrl.mission.initial_state())))
    ssp = write_ssp(folder / "loop.ssp", [Component("plant", plant_fmu, x0), Component("controller", fmu_path)],
                    links, step_size=ctrl.sample_time, stop_time=DURATION)
    _, ecos_wall = run_ecos(ssp, step_size=ctrl.sample_time, stop_time=DURATION)
    t0 = time.perf_counter()
    with FmuPlant(plant_fmu) as plant:
        run_mission(ctrl, plant=plant, noise=False, t_end=DURATION, stop_when_done=False)
    return {"ecos_wall_s": ecos_wall, "python_wall_s": time.perf_counter() - t0}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="htauv", help="parameter set: a preset or a TOML file (default htauv)")
    parser.add_argument("--plan", default=str(ROOT / "examples" / "missions" / "survey.toml"))
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    model = GliderModel(load_params(args.params))
    long = settings_for(DURATION)
    plan_settings = settings_for()
    plan = load_plan(args.plan)
    with tempfile.TemporaryDirectory(prefix="htauv_bench_") as tmp:
        folder = Path(tmp)
        plant_fmu = build_fmu(model, folder / "plant.fmu", interface="cs")
        saw_fmu = build_controller_fmu(model, folder / "mpc.fmu", settings=long)
        plan_fmu = build_controller_fmu(model, folder / "mpc_plan.fmu", settings=plan_settings,
                                        mission=PlanMission(model, plan, plan_settings))
        rows = fly("survey", model, plan_settings, lambda: PlanMission(model, plan, plan_settings), plan_fmu)
        rows += fly(f"sawtooth {DURATION:g} s", model, long, lambda: None, saw_fmu)
        walls = loops(model, long, plant_fmu, saw_fmu, folder)
    max_iter = int(long.mpc.osqp.max_iter)
    print("| mission | controller | steps | step median (ms) | p95 (ms) | max (ms) | QP median (ms) | QP max (ms) "
          f"| most iterations (max_iter {max_iter}) | fallbacks | largest C - Python (of range) |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        parity = f"{r['parity']:.1e}" if "parity" in r else ""
        print(f"| {r['mission']} | {r['controller']} | {r['steps']} | {r['median_ms']:.3f} | {r['p95_ms']:.3f} | "
              f"{r['max_ms']:.3f} | {r['qp_median_ms']:.3f} | {r['qp_max_ms']:.3f} | {r['max_iterations']} | "
              f"{r['fallbacks']} | {parity} |")
    print(f"\n{DURATION:g} s sawtooth loop, wall time: ecos (plant FMU + controller FMU, no Python) "
          f"{walls['ecos_wall_s']:.2f} s; Python (plant FMU via FMPy + Python controller) "
          f"{walls['python_wall_s']:.2f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"steps": rows, "loops": walls, "max_iter": max_iter}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
