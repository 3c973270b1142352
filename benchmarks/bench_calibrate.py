"""Wall time of the steady fit of a 4 h, 1 Hz flight log (target: under 30 s).

Simulates a 4.2 h yo of each preset's perturbed truth (24 holds of 600 s at four buoyancy settings, the noise
of :class:`plant.calibration.LogNoise`; not timed), then times reading the log and the fit of three parameters
(zero-angle drag, lift slope or induced drag, displacement) from the preset, and prints the rows, segments,
model evaluations, seconds and how far each fitted value lies from the truth in standard errors.

    python benchmarks/bench_calibrate.py [--seeds N] [--out DIR]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from plant import GliderModel, load_params
from plant.calibration import calibrate, plot_calibration, read_log, synthetic_log, yo_holds
from plant.params import parameter_specs, with_values

TARGET_S = 30.0
CYCLES = 3
HOLD_TIME = 600.0
FITS = {
    "htauv": ({"hydrodynamics.KD0": 1.15, "hydrodynamics.KL": 0.9, "body.displaced_mass": 1.0004},
              [0.02, 0.03, 0.04, 0.05], [0.0, 0.05, -0.05, 0.1]),
    "slocum": ({"hydrodynamics.KD0": 1.15, "hydrodynamics.KD": 0.9, "body.displaced_mass": 1.0004},
               [0.08, 0.12, 0.16, 0.2], [0.01, 0.015, 0.02, 0.012]),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=1, help="noise seeds per vehicle (default 1)")
    parser.add_argument("--out", default=None, help="also save each vehicle's figure there (calibrate_<kind>.png)")
    args = parser.parse_args()
    print(f"{'vehicle':<8} {'seed':>4} {'rows':>6} {'hours':>5} {'segments':>8} {'evals':>5} {'read s':>7} "
          f"{'fit s':>6}  fitted - truth [std errors]")
    worst = 0.0
    with tempfile.TemporaryDirectory() as folder:
        for kind, (changes, levels, pitch) in FITS.items():
            params = load_params(kind)
            start = {s.name: s.value for s in parameter_specs(params)}
            truth = with_values(params, {n: start[n] * f for n, f in changes.items()})
            true_values = {s.name: s.value for s in parameter_specs(truth)}
            holds = yo_holds(GliderModel(truth), levels, pitch) * CYCLES
            for seed in range(args.seeds):
                path = synthetic_log(truth, holds, Path(folder) / f"{kind}_{seed}.csv", hold_time=HOLD_TIME,
                                     seed=seed)
                t0 = time.perf_counter()
                log = read_log(path, GliderModel(params))
                t1 = time.perf_counter()
                cal = calibrate(log, params, list(changes))
                t2 = time.perf_counter()
                worst = max(worst, t2 - t0)
                off = ", ".join(f"{n.split('.')[1]} {(cal.values[n] - true_values[n]) / cal.std_errors[n]:+.2f}"
                                for n in cal.names)
                print(f"{kind:<8} {seed:>4} {len(log):>6} {log.duration / 3600:>5.2f} {len(cal.segments):>8} "
                      f"{cal.evaluations:>5} {t1 - t0:>7.2f} {t2 - t1:>6.2f}  {off}")
                if args.out is not None and seed == 0:
                    Path(args.out).mkdir(parents=True, exist_ok=True)
                    plot_calibration(cal, Path(args.out) / f"calibrate_{kind}.png")
    print(f"slowest read + fit {worst:.1f} s (target < {TARGET_S:g} s): {'ok' if worst < TARGET_S else 'SLOW'}")


if __name__ == "__main__":
    main()
