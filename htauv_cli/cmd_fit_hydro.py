"""``htauv fit-hydro``: least-squares fit of the hydrodynamic coefficients to a steady-flow table."""

from __future__ import annotations

import argparse

from htauv_cli.common import add_out_flag, output_folder, print_json
from plant.hydro import COEFFICIENTS, FORCES
from plant.hydro.fit import (
    COEFFICIENT_UNITS,
    FITTED,
    FORCE_UNITS,
    WEIGHTINGS,
    HydroFit,
    fit_hydro,
    plot_fit,
    read_hydro_table,
)

TOML_NAME = "hydro_fit.toml"
PNG_NAME = "hydro_fit.png"


def format_fit(fit: HydroFit) -> str:
    """The coefficients with standard errors and units, then R^2 and RMS per force, as text."""
    lines = [f"{'coefficient':<10} {'value':>12} {'std error':>11}  unit"]
    for name, value in fit.coefficients.items():
        lines.append(f"{name:<10} {value:12.5g} {fit.std_errors[name]:11.3g}  {COEFFICIENT_UNITS[name]}")
    lines.append("")
    lines.append(f"{'force':<10} {'R^2':>12} {'RMS resid.':>11}  unit")
    for force in FORCES:
        lines.append(f"{force:<10} {fit.r2[force]:12.6f} {fit.rms[force]:11.3g}  {FORCE_UNITS[force]}")
    lines.append("Kq (pitch damping) is not fitted: a steady table has no pitch rate.")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    out = output_folder(args, [TOML_NAME, PNG_NAME])
    table = read_hydro_table(args.table)
    fit = fit_hydro(table, weighting=args.weighting)
    with out:
        out.path(TOML_NAME).write_text(fit.to_toml(), encoding="utf-8")
        plot_fit(fit, table, out.path(PNG_NAME))
    toml_path, png_path = out.final(TOML_NAME), out.final(PNG_NAME)
    if args.json:
        print_json(fit.as_dict() | {"files": {"toml": str(toml_path), "png": str(png_path)}})
    else:
        print(f"Fit of seed eqs 56-58 to {fit.n_rows} rows of {args.table} (weighting '{fit.weighting}'):")
        print(format_fit(fit))
        print(f"wrote {toml_path} and {png_path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("fit-hydro", help="fit the hydrodynamic coefficients to a CSV table",
                            description=f"Fit {' '.join(c for c in COEFFICIENTS if c in FITTED)} (seed eqs 56-58) "
                                        "by least squares to a steady-flow CSV table with a header naming "
                                        "V, alpha, delta, L, D, M in SI units (m/s, rad, rad, N, N, N m) or in "
                                        "units the header names, converted to SI ('alpha [deg]', 'V [km/h]'). "
                                        "Prints the coefficients with standard errors and writes "
                                        f"{TOML_NAME} (a parameter-file fragment) and {PNG_NAME}.")
    parser.add_argument("table", metavar="TABLE.csv",
                        help="the CSV table (SI units unless a header names its unit)")
    parser.add_argument("--weighting", choices=WEIGHTINGS, default="force",
                        help="least-squares residuals: 'force' fits L, D, M as they are (default); "
                             "'coefficient' divides each row by V^2 first, for errors proportional "
                             "to the force")
    parser.add_argument("--json", action="store_true",
                        help="print the coefficients, standard errors, R^2 and RMS as JSON (SI units)")
    add_out_flag(parser)
    parser.set_defaults(func=run)
