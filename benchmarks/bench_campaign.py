"""Missions per minute of a campaign: serial, a pool of local processes, a Dask LocalCluster, side by side.

Flies the same runs of a campaign file (default ``examples/campaigns/robustness.toml``: MPC and PID
over one 5-30 m cycle, CVODES plant) on each executor into a temporary folder, and prints per executor
the missions per minute and the scaling efficiency (rate / (serial rate x workers)) end to end (worker
start-up included) and after start-up (from each worker's first finished mission on, the rate a long
campaign sees), and the mean wall time of one mission inside its worker. It also checks that the three
datasets are identical.

The machine's own ceiling is measured first: the same pure-Python loop in 1 and in N processes at
once. Where the cores share their execution units (hyperthreads, a busy host), N processes do not give
N times the work, and no executor can beat that; the table gives the campaign's efficiency against
it too.

    python benchmarks/bench_campaign.py [--campaign FILE] [--runs N] [--workers N]
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import math
import multiprocessing
import statistics
import tempfile
import time
from pathlib import Path

from controller.campaign import load_campaign, read_rows, run_campaign

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CAMPAIGN = ROOT / "examples" / "campaigns" / "robustness.toml"
LOOP = 15_000_000
"""Iterations of the machine-ceiling loop (about 1-2 s on one core)."""


def _busy(n: int) -> float:
    start = time.perf_counter()
    total = 0
    for i in range(n):
        total += i
    return time.perf_counter() - start


def machine_ceiling(workers: int) -> float:
    """Efficiency of ``workers`` processes at once: one loop's time alone over its time among them (1.0: the
    machine does ``workers`` times the work of one process)."""
    ctx = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        list(pool.map(_busy, [1000] * workers))  # start the workers first
        solo = pool.submit(_busy, LOOP).result()
        together = max(pool.map(_busy, [LOOP] * workers))
    return solo / together


def _canonical(table) -> list:
    """The rows without their wall time, NaN as None, sorted by run and controller."""
    rows = [{k: None if isinstance(v, float) and math.isnan(v) else v for k, v in r.items()}
            for r in table.drop_columns(["wall_time"]).to_pylist()]
    return sorted(rows, key=lambda r: (r["run_id"], r["controller"]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaign", default=str(DEFAULT_CAMPAIGN), help="campaign file")
    parser.add_argument("--runs", type=int, default=12, help="runs of the campaign's plan (each flown by every "
                                                             "controller; default 12)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    args = parser.parse_args()
    spec = load_campaign(args.campaign)
    missions = args.runs * len(spec.controllers)
    integrator = spec.integrator if spec.rk4_step is None else f"rk4 of {spec.rk4_step:g} s"
    print(f"campaign '{spec.name}': {args.runs} runs x {len(spec.controllers)} controllers = {missions} missions, "
          f"plant integrator {integrator}")
    ceiling = machine_ceiling(args.workers)
    print(f"machine ceiling: {args.workers} processes at once do {ceiling * args.workers:.2f}x the work of one "
          f"({ceiling:.0%} efficiency)")
    results = {}
    datasets = {}
    with tempfile.TemporaryDirectory() as tmp:
        for executor in ("serial", "processes", "dask"):
            workers = None if executor == "serial" else args.workers
            out = Path(tmp) / executor
            done: list[float] = []
            start = time.perf_counter()
            run_campaign(spec, out, executor=executor, workers=workers, runs=args.runs,
                         on_row=lambda row, done=done: done.append(time.perf_counter()))
            wall = time.perf_counter() - start
            rows = read_rows(out)
            mission_times = [t for t in rows["wall_time"].to_pylist() if not math.isnan(t)]
            n = workers or 1
            steady = (len(done) - n) / (done[-1] - done[n - 1]) * 60.0 if len(done) > n + 1 else math.nan
            results[executor] = (wall, n, steady, statistics.mean(mission_times))
            datasets[executor] = _canonical(rows)
    serial_rate = missions / results["serial"][0] * 60.0
    serial_steady = results["serial"][2]
    print()
    print("| executor | workers | wall time [s] | missions per minute | efficiency | after start-up: missions per "
          "minute | efficiency | against the machine ceiling | mean mission in its worker [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    names = {"serial": "serial", "processes": "local processes", "dask": "Dask LocalCluster"}
    for executor, (wall, workers, steady, mission) in results.items():
        rate = missions / wall * 60.0
        eff = rate / (serial_rate * workers)
        eff_steady = steady / (serial_steady * workers)
        ceiling_eff = "-" if workers == 1 else f"{eff_steady / ceiling:.0%}"
        print(f"| {names[executor]} | {workers} | {wall:.1f} | {rate:.1f} | {eff:.0%} | {steady:.1f} | "
              f"{eff_steady:.0%} | {ceiling_eff} | {mission:.2f} |")
    same = datasets["serial"] == datasets["processes"] == datasets["dask"]
    print(f"\nidentical datasets on the three executors: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
