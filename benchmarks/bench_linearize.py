"""Time per exact linearisation over a 200-point sweep of steady glides.

Trims 200 HTAUV glides (dive and climb, glide angles 15..45 deg, piston set
points from 0.6 to 0.95 of the stroke, elevator solved; the trims are not timed), then
linearises each one with :func:`plant.linearize.linearize_trim`. The first
call builds the CasADi Jacobian function (once per model); every later call
only evaluates it. Also times the least-damped-eigenvalue step of the
stability map, for comparison. Prints a table with median, mean, min, 95th
percentile and max per point (target: < 1 ms per linearisation after the first).

    python benchmarks/bench_linearize.py [--repeats N]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from controller.analysis import least_damped
from plant import GliderModel, TrimError, load_params
from plant.linearize import linearize_trim
from plant.trim import steady_glide

POINTS = 200
TARGET_S = 1e-3


def sweep(model: GliderModel) -> list:
    """200 steady glides, evenly picked from the feasible ones of 2 directions x 25 glide angles
    x 12 piston set points."""
    trims = []
    lo, hi = model.actuator_state_bounds["d_p"]
    for climb in (False, True):
        for angle in np.linspace(15.0, 45.0, 25):
            for frac in np.linspace(0.6, 0.95, 12):
                try:
                    trims.append(steady_glide(model, glide_angle=math.radians(angle),
                                              piston=frac * (lo if climb else hi), climb=climb))
                except TrimError:
                    continue
    if len(trims) < POINTS:
        raise SystemExit(f"only {len(trims)} feasible glides in the sweep, expected {POINTS}")
    step = len(trims) / POINTS
    return [trims[int(k * step)] for k in range(POINTS)]


def timed(fn, items) -> np.ndarray:
    out = np.empty(len(items))
    for k, item in enumerate(items):
        t0 = time.perf_counter()
        fn(item)
        out[k] = time.perf_counter() - t0
    return out


def row(label: str, t: np.ndarray) -> str:
    ms = 1e3 * t
    return (f"{label:<34} {np.median(ms):9.3f} {ms.mean():9.3f} {ms.min():9.3f} "
            f"{np.percentile(ms, 95):9.3f} {ms.max():9.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="passes over the sweep (default: 3)")
    args = parser.parse_args()

    model = GliderModel(load_params("htauv"))
    t0 = time.perf_counter()
    trims = sweep(model)
    t_trim = time.perf_counter() - t0

    t0 = time.perf_counter()
    linearize_trim(model, trims[0])  # builds the Jacobian function
    t_first = time.perf_counter() - t0

    lin_times = np.concatenate([timed(lambda tr: linearize_trim(model, tr), trims[1:] if r == 0 else trims)
                                for r in range(args.repeats)])
    lins = [linearize_trim(model, tr) for tr in trims]
    eig_times = np.concatenate([timed(least_damped, lins) for _ in range(args.repeats)])

    print(f"{POINTS} steady glides (dive and climb, 15..45 deg), trimmed in {t_trim:.2f} s (not timed below)")
    print(f"first linearisation (builds the CasADi Jacobian function): {1e3 * t_first:.2f} ms")
    print()
    print(f"{'per point [ms]':<34} {'median':>9} {'mean':>9} {'min':>9} {'p95':>9} {'max':>9}")
    print(row(f"linearize_trim (n={lin_times.size})", lin_times))
    print(row(f"least_damped eigenvalue (n={eig_times.size})", eig_times))
    verdict = "meets" if np.median(lin_times) < TARGET_S else "MISSES"
    print()
    print(f"median linearisation {1e3 * np.median(lin_times):.3f} ms: {verdict} the {1e3 * TARGET_S:.0f} ms target")


if __name__ == "__main__":
    main()
