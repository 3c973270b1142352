"""``htauv fit-hydro``: least-squares fit of the hydrodynamic coefficients to a steady-flow table."""

from __future__ import annotations

import argparse
from pathlib import Path

from htauv_cli.common import add_out_flag, add_params_flag, output_folder, print_json
from plant.errors import OutputError
from plant.files import check_writable_folder
from plant.geometry import estimate, load_geometry
from plant.geometry.mapping import estimated_values
from plant.hydro import COEFFICIENTS, FORCES
from plant.hydro.fit import (
    DRAG_FORMS,
    FITTED,
    FORCE_UNITS,
    MUNK_CHOICES,
    WEIGHTINGS,
    HydroFit,
    fit_hydro,
    plot_fit,
    read_hydro_table,
)
from plant.params import load_params, replace_params, save_params
from plant.params.sections import Params

TOML_NAME = "hydro_fit.toml"
PNG_NAME = "hydro_fit.png"


def format_fit(fit: HydroFit) -> str:
    """The coefficients with standard errors and units, then R^2 and RMS per force, as text."""
    units = fit.units
    lines = [f"{'coefficient':<10} {'value':>12} {'std error':>11}  unit"]
    for name, value in fit.coefficients.items():
        lines.append(f"{name:<10} {value:12.5g} {fit.std_errors[name]:11.3g}  {units[name]}")
    lines.append("")
    lines.append(f"{'force':<10} {'R^2':>12} {'RMS resid.':>11}  unit")
    for force in FORCES:
        lines.append(f"{force:<10} {fit.r2[force]:12.6f} {fit.rms[force]:11.3g}  {FORCE_UNITS[force]}")
    if fit.drag_r2:
        lines.append("elevator drag R^2 by form: " + ", ".join(f"{k} {v:.6f}" for k, v in fit.drag_r2.items())
                     + f" (fitted '{fit.drag_form}')")
    lines += fit.munk_note()
    lines.append("Kq (pitch damping) is not fitted: a steady table has no pitch rate.")
    return "\n".join(lines)


GEOMETRY_KEYS = ("added_mass_x", "added_mass_z", "pitch_inertia")
"""What ``--geometry`` takes from a geometry file: the added masses (so the Munk moment subtracted is the
geometry's) and the pitch inertia with its added part."""


def with_geometry_inertia(params: Params, geometry: str) -> Params:
    """``params`` with :data:`GEOMETRY_KEYS` of ``[body]`` estimated from the geometry file ``geometry``."""
    body = estimated_values(estimate(load_geometry(geometry)))["body"]
    return replace_params(params, body={key: body[key] for key in GEOMETRY_KEYS})


def _params_target(text: str | None) -> Path | None:
    """The ``--write-params`` file, checked before any work."""
    if text is None:
        return None
    path = Path(text)
    if path.is_dir():
        raise OutputError(f"--write-params '{path}': is a folder, not a file")
    check_writable_folder(path.parent, "--write-params")
    return path


def run(args: argparse.Namespace) -> int:
    out = output_folder(args, [TOML_NAME, PNG_NAME])
    params_file = _params_target(args.write_params)
    params = load_params(args.params)
    if args.geometry is not None:
        params = with_geometry_inertia(params, args.geometry)
    table = read_hydro_table(args.table)
    fit = fit_hydro(table, weighting=args.weighting, params=params, munk=args.munk, drag_form=args.drag_form)
    fitted = fit.apply_to(params)  # validated before anything is written
    with out:
        out.path(TOML_NAME).write_text(fit.to_toml(), encoding="utf-8")
        plot_fit(fit, table, out.path(PNG_NAME))
    if params_file is not None:
        header = (f"'{params.name}' with hydrodynamic coefficients fitted to {fit.source} by htauv fit-hydro\n"
                  f"(weighting '{fit.weighting}', munk '{fit.munk}', drag form '{fit.drag_form}')"
                  + (f"; added masses and pitch inertia from the geometry {args.geometry}." if args.geometry else "."))
        save_params(fitted, params_file, header=header)
    toml_path, png_path = out.final(TOML_NAME), out.final(PNG_NAME)
    if args.json:
        files = {"toml": str(toml_path), "png": str(png_path)}
        if params_file is not None:
            files["params"] = str(params_file)
        print_json(fit.as_dict() | {"files": files})
    else:
        print(f"Fit of seed eqs 56-58 to {fit.n_rows} rows of {args.table} (weighting '{fit.weighting}', "
              f"munk '{fit.munk}', parameter set '{params.name}'):")
        print(format_fit(fit))
        print(f"wrote {toml_path} and {png_path}" + (f", and the parameter file {params_file}"
                                                      if params_file is not None else ""))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("fit-hydro", help="fit the hydrodynamic coefficients to a CSV table",
                            description=f"Fit {' '.join(c for c in COEFFICIENTS if c in FITTED)} (seed eqs 56-58) "
                                        "by least squares to a steady-flow CSV table with a header naming "
                                        "V, alpha, delta, L, D, M in SI units (m/s, rad, rad, N, N, N m) or in "
                                        "units the header names, converted to SI ('alpha [deg]', 'V [km/h]'). "
                                        "By default the Munk moment of the parameter set's added masses is "
                                        "subtracted from the moments first (the model carries it itself). "
                                        "Prints the coefficients with standard errors and writes "
                                        f"{TOML_NAME} (a parameter-file fragment) and {PNG_NAME}.")
    parser.add_argument("table", metavar="TABLE.csv",
                        help="the CSV table (SI units unless a header names its unit)")
    add_params_flag(parser)
    parser.add_argument("--munk", choices=MUNK_CHOICES, default="subtract",
                        help="'subtract' (default): fit the moments minus the Munk moment (m_f3 - m_f1) v1 v3 of "
                             "--params, which a steady CFD moment contains; 'keep': fit them as they are "
                             "(tables that exclude it)")
    parser.add_argument("--geometry", metavar="GEOM.toml", default=None,
                        help="take the added masses and the pitch inertia of [body] from this geometry file "
                             "(htauv params from-geometry's estimates), so the Munk moment subtracted and the "
                             "parameter file written are the geometry's")
    parser.add_argument("--drag-form", choices=DRAG_FORMS, default=None,
                        help="elevator drag KD_delta*|delta| ('abs') or KD_delta*delta^2 ('square'); "
                             "default the parameter set's elevator.drag_form")
    parser.add_argument("--weighting", choices=WEIGHTINGS, default="force",
                        help="least-squares residuals: 'force' fits L, D, M as they are (default); "
                             "'coefficient' divides each row by V^2 first, for errors proportional "
                             "to the force")
    parser.add_argument("--write-params", metavar="FILE",
                        help="also write a complete parameter file: --params with the fitted coefficients, "
                             "the table's range and the drag form")
    parser.add_argument("--json", action="store_true",
                        help="print the coefficients, standard errors, R^2 and RMS as JSON (SI units)")
    add_out_flag(parser)
    parser.set_defaults(func=run)
