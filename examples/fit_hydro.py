"""Fit the hydrodynamic coefficients (seed eqs 56-58) to a steady-flow table.

    python examples/fit_hydro.py [OUT_DIR] [--table TABLE.csv] [--params NAME|FILE]

Reads the table (default: the synthetic example table next to this script),
subtracts the Munk moment of the parameter set's added masses from its moments
(a steady CFD moment contains it; the model adds it itself), fits lift, drag
and moment by least squares, prints the coefficients with their standard errors
and R^2, and writes ``hydro_fit.toml`` (a parameter-file fragment),
``hydro_fit_params.toml`` (the complete parameter set with the fitted values) and
``hydro_fit.png`` (fitted model vs table) to OUT_DIR (default ``out/``).
"""

import argparse
from pathlib import Path

from plant.hydro.fit import fit_hydro, plot_fit, read_hydro_table
from plant.params import load_params, save_params

DEFAULT_TABLE = Path(__file__).parent / "data" / "hydro_cfd_table.csv"

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("out", nargs="?", default="out", help="output directory (default: out)")
parser.add_argument("--table", default=str(DEFAULT_TABLE), help="CSV table (SI units)")
parser.add_argument("--params", default="htauv", help="parameter set whose added masses give the Munk moment")
args = parser.parse_args()

params = load_params(args.params)
table = read_hydro_table(args.table)
fit = fit_hydro(table, params=params)

print(f"{len(table)} rows from {args.table}")
print(f"{'coefficient':<12} {'value':>12} {'std error':>10}  unit")
for name, value in fit.coefficients.items():
    print(f"{name:<12} {value:12.4f} {fit.std_errors[name]:10.4f}  {fit.units[name]}")
for force in ("L", "D", "M"):
    print(f"R^2 of {force}: {fit.r2[force]:.5f}")

out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)
(out / "hydro_fit.toml").write_text(fit.to_toml(), encoding="utf-8")
save_params(fit.apply_to(params), out / "hydro_fit_params.toml", header=f"'{params.name}' fitted to {args.table}")
plot_fit(fit, table, out / "hydro_fit.png")
print(f"wrote {out / 'hydro_fit.toml'}, {out / 'hydro_fit_params.toml'} and {out / 'hydro_fit.png'}")
