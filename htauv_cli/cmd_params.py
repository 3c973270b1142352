"""``htauv params from-geometry``: a parameter file and the body-axis derivatives from a vehicle's geometry."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from htauv_cli.common import print_json
from plant.errors import OutputError
from plant.files import check_writable_folder
from plant.geometry import FromGeometry, from_geometry
from plant.params import PRESETS, params_to_dict, save_params

CHECK_UNITS = {"elevator_lever": "m", "elevator_station": "m", "cross_flow_centre": "m",
               "projected_area_centroid": "m", "hover_pitch_damping": "N m s^2",
               "hover_pitch_damping_without_eta": "N m s^2"}


def format_derivatives(result: FromGeometry) -> str:
    """The derivatives table (value, unit, method), then the checks."""
    lines = [f"{'derivative':<10} {'value':>11}  {'unit':<12} method"]
    for d in result.estimate.derivatives.values():
        lines.append(f"{d.name:<10} {d.value:11.4g}  {d.unit:<12} {d.method}")
    lines.append("")
    lines += [f"{name:<32} {value:9.4g} {CHECK_UNITS[name]}" for name, value in result.checks.items()]
    lines.append("Z_qdot, Z_uq and Z_qq have no parameter in the model: "
                 "listed here only.")
    return "\n".join(lines)


def _target(text: str) -> Path:
    path = Path(text)
    if path.is_dir():
        raise OutputError(f"--out '{path}': is a folder, not a file")
    check_writable_folder(path.parent, "--out")
    return path


def as_dict(result: FromGeometry, out: Path) -> dict[str, Any]:
    """The derivatives, checks, parameter set and file as JSON-ready data (SI units)."""
    return {"geometry": result.estimate.geometry.source,
            "derivatives": {d.name: {"value": d.value, "unit": d.unit, "method": d.method}
                            for d in result.estimate.derivatives.values()},
            "checks": result.checks, "estimated": result.estimated, "from_base": result.kept,
            "params": params_to_dict(result.params), "file": str(out)}


def run_from_geometry(args: argparse.Namespace) -> int:
    out = _target(args.out)
    result = from_geometry(args.geometry, base=args.base)
    save_params(result.params, out, header=result.header, comments=result.comments)
    if args.json:
        print_json(as_dict(result, out))
    else:
        print(f"Coefficients of {args.geometry} (body axes, SI units; base set '{args.base}'):")
        print(format_derivatives(result))
        print(f"wrote {out} ({len(result.estimated)} values from the geometry, {len(result.kept)} from "
              f"'{args.base}')")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("params", help="parameter sets: estimate one from a vehicle's geometry",
                            description="Work with parameter sets.")
    actions = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))
    actions.required = True
    geo = actions.add_parser("from-geometry", help="estimate the coefficients from a geometry file",
                             description="Estimate the hydrodynamic coefficients of a vehicle from its "
                                         "geometry file (TOML, SI units: hulls with Myring profiles, wing "
                                         "plate, elevators, thrusters, masses) by semi-empirical methods, "
                                         "print the body-axis derivatives (X_udot, Z_wdot, ..., M_uudelta) "
                                         "with the method of each, and write a parameter file whose "
                                         "header names every value's method; keys the geometry cannot "
                                         "give come from --base.")
    geo.add_argument("geometry", metavar="GEOM.toml", help="the geometry file")
    geo.add_argument("--out", required=True, metavar="FILE", help="the parameter file to write")
    geo.add_argument("--base", default="htauv", metavar="NAME|FILE",
                     help=f"parameter set for the keys the geometry cannot give: a preset ({', '.join(PRESETS)}) "
                          "of kind htauv or a TOML file (default: htauv)")
    geo.add_argument("--json", action="store_true",
                     help="print the derivatives, checks and parameter set as JSON (SI units)")
    geo.set_defaults(func=run_from_geometry)
