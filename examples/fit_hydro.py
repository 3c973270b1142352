"""Fit the hydrodynamic coefficients (seed eqs 56-58) to a steady-flow table.

    python examples/fit_hydro.py [OUT_DIR] [--table TABLE.csv]

Reads the table (default: the synthetic example table next to this script),
fits lift, drag and moment by least squares, prints the coefficients with their
standard errors and R^2, and writes ``hydro_fit.toml`` (a parameter-file
fragment) and ``hydro_fit.png`` (fitted model vs table) to OUT_DIR (default ``out/``).
"""

import argparse
from pathlib import Path

from plant.hydro.fit import COEFFICIENT_UNITS, fit_hydro, plot_fit, read_hydro_table

DEFAULT_TABLE = Path(__file__).parent / "data" / "hydro_cfd_table.csv"

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("out", nargs="?", default="out", help="output directory (default: out)")
parser.add_argument("--table", default=str(DEFAULT_TABLE), help="CSV table (SI units)")
args = parser.parse_args()

table = read_hydro_table(args.table)
fit = fit_hydro(table)

print(f"{len(table)} rows from {args.table}")
print(f"{'coefficient':<12} {'value':>12} {'std error':>10}  unit")
for name, value in fit.coefficients.items():
    print(f"{name:<12} {value:12.4f} {fit.std_errors[name]:10.4f}  {COEFFICIENT_UNITS[name]}")
for force in ("L", "D", "M"):
    print(f"R^2 of {force}: {fit.r2[force]:.5f}")

out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)
(out / "hydro_fit.toml").write_text(fit.to_toml(), encoding="utf-8")
plot_fit(fit, table, out / "hydro_fit.png")
print(f"wrote {out / 'hydro_fit.toml'} and {out / 'hydro_fit.png'}")
