"""Calibrate a glider's flight model from its steady dives and climbs, on a synthetic log of known truth.

    python examples/calibrate_glider.py [OUT_DIR] [--kind htauv|slocum] [--cycles N] [--hold S] [--seed N]

Makes the "true" vehicle (the preset with its zero-angle drag 15 % up, its lift slope -- the Slocum: its
induced drag -- 10 % down and 0.04 % more displacement), flies it through a yo of steady dives and climbs
at four buoyancy settings (``--cycles`` times; 3 cycles of 600 s holds are a 4 h log at 1 Hz) with sensor noise
and a vertical water velocity per hold, writes the log, then calibrates the preset against it as an operator
would: the steady segments, the fit with standard errors and correlations, the fitted parameter file and the
figure of measured against modelled speeds. Writes ``log_<kind>.csv``, ``calibrated_<kind>.toml`` and
``calibrate_<kind>.png`` to OUT_DIR (default ``out/``).
"""

import argparse
from pathlib import Path

from plant import GliderModel, load_params
from plant.calibration import calibrate, plot_calibration, read_log, synthetic_log, yo_holds
from plant.params import parameter_specs, save_params, with_values

# the fitted parameters and the truth's change of each: a factor on the preset's value
TRUTH = {
    "htauv": {"hydrodynamics.KD0": 1.15, "hydrodynamics.KL": 0.9, "body.displaced_mass": 1.0004},
    "slocum": {"hydrodynamics.KD0": 1.15, "hydrodynamics.KD": 0.9, "body.displaced_mass": 1.0004},
}
# the yo: buoyancy-state offsets from neutral (m of piston, kg of ballast) and the pitch actuator of each dive
# (elevator rad, sliding mass m)
YO = {
    "htauv": ([0.02, 0.03, 0.04, 0.05], [0.0, 0.05, -0.05, 0.1]),
    "slocum": ([0.08, 0.12, 0.16, 0.2], [0.01, 0.015, 0.02, 0.012]),
}

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("out", nargs="?", default="out", help="output directory (default: out)")
parser.add_argument("--kind", choices=sorted(TRUTH), default="htauv", help="the vehicle (default: htauv)")
parser.add_argument("--cycles", type=int, default=3, help="passes through the four settings (default: 3)")
parser.add_argument("--hold", type=float, default=600.0, help="seconds of each hold (default: 600)")
parser.add_argument("--seed", type=int, default=0, help="seed of the noise (default: 0)")
args = parser.parse_args()
out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)

params = load_params(args.kind)
start = {s.name: s.value for s in parameter_specs(params)}
truth = with_values(params, {name: start[name] * factor for name, factor in TRUTH[args.kind].items()})
levels, pitch = YO[args.kind]
holds = yo_holds(GliderModel(truth), levels, pitch) * args.cycles
log_path = synthetic_log(truth, holds, out / f"log_{args.kind}.csv", hold_time=args.hold, seed=args.seed)

log = read_log(log_path, GliderModel(params))
print(f"{log_path}: {len(log)} rows, {log.duration / 3600:.2f} h")
cal = calibrate(log, params, list(TRUTH[args.kind]))
print(cal.format_table())
true_values = {s.name: s.value for s in parameter_specs(truth)}
print("\nagainst the truth:")
for name in cal.names:
    off = (cal.values[name] - true_values[name]) / cal.std_errors[name]
    print(f"  {name:<22} truth {true_values[name]:10.6g}  fitted {cal.values[name]:10.6g}  ({off:+.2f} std errors)")

save_params(cal.fitted, out / f"calibrated_{args.kind}.toml", header=f"'{params.name}' calibrated on {log_path}")
plot_calibration(cal, out / f"calibrate_{args.kind}.png")
print(f"wrote {out / f'calibrated_{args.kind}.toml'} and {out / f'calibrate_{args.kind}.png'}")
