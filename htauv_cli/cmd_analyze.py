"""``htauv analyze``: linear analysis of one steady glide, with a stability map over many.

Example::

    htauv analyze --params htauv --glide-angle 25 --out out/analysis

trims the vehicle (htauv: the glide angle with the piston at 0.8 of its
stroke unless ``--speed`` fixes the speed; Slocum: at 0.3 m/s unless
``--speed`` is given), linearises it, and writes ``analysis.md``,
``analysis.json``, ``bode.png``, ``poles.png`` and ``stability_map.png`` into
``--out``.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

import numpy as np

from htauv_cli.common import (
    add_out_flag,
    add_params_flag,
    finite_float,
    load_model,
    output_folder,
    positive_float,
    positive_int,
    progress_bar,
)
from plant.errors import ParameterError
from plant.model import GliderModel
from plant.trim import TrimPoint, steady_glide

DEFAULT_PISTON_FRACTION = 0.8
"""htauv: piston set point (fraction of the stroke) when no speed is given; interior, so the
Jacobian is smooth (the end stop makes it kinked at the stroke end)."""

DEFAULT_SLOCUM_SPEED = 0.3
"""Slocum: speed (m/s) when none is given."""

DEFAULT_MAP_ANGLES = (15.0, 45.0)
"""Glide-angle range of the stability map (deg)."""

DEFAULT_MAP_SIZE = (13, 15)
"""Grid points of the stability map: glide angles x speeds."""

MAX_MAP_POINTS = 10_000
"""Most glides of a stability map (each is a trim and a linearisation; 10 000 take about a minute)."""

MAP_SPEED_SPAN = (0.5, 1.5)
"""Default speed range of the map, as fractions of the analysed glide's speed."""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "analyze", help="linearise a steady glide: modes, controllability, Bode, margins, stability map",
        description="Trim the vehicle at a steady glide, linearise it and write a Markdown report, a JSON "
                    "file and PNG figures (Bode, pole map, stability map). Angles are in degrees on the "
                    "command line; every file uses SI units.")
    add_params_flag(p)
    p.add_argument("--glide-angle", type=positive_float, required=True, metavar="DEG",
                   help="glide-angle magnitude in degrees (sign follows --climb)")
    p.add_argument("--speed", type=positive_float, default=None, metavar="M_S",
                   help="glide speed in m/s (default: htauv piston at 0.8 of its stroke; slocum 0.3 m/s)")
    p.add_argument("--climb", action="store_true", help="analyse a climb instead of a dive")
    p.add_argument("--measured", default="theta,q,z,V", metavar="NAMES",
                   help="comma-separated measured outputs for the observability test (default: theta,q,z,V)")
    p.add_argument("--map-angles", type=finite_float, nargs=2, default=DEFAULT_MAP_ANGLES, metavar=("LO", "HI"),
                   help="glide-angle range of the stability map in degrees (default: 15 45)")
    p.add_argument("--map-speeds", type=positive_float, nargs=2, default=None, metavar=("LO", "HI"),
                   help="speed range of the stability map in m/s (default: 0.5..1.5 x the analysed speed)")
    p.add_argument("--map-size", type=positive_int, nargs=2, default=DEFAULT_MAP_SIZE, metavar=("NA", "NV"),
                   help="grid points of the stability map: glide angles, speeds (default: 13 15)")
    p.add_argument("--no-map", action="store_true", help="skip the stability map")
    add_out_flag(p, "out/analysis")
    p.set_defaults(func=run)


def default_trim(model: GliderModel, glide_angle: float, speed: float | None, climb: bool) -> TrimPoint:
    """The analysed glide: glide angle (rad) with the speed if given, else a default set point."""
    if speed is not None:
        return steady_glide(model, glide_angle=glide_angle, speed=speed, climb=climb)
    if model.kind == "htauv":
        lo, hi = model.actuator_state_bounds["d_p"]
        piston = DEFAULT_PISTON_FRACTION * (lo if climb else hi)
        return steady_glide(model, glide_angle=glide_angle, piston=piston, climb=climb)
    return steady_glide(model, glide_angle=glide_angle, speed=DEFAULT_SLOCUM_SPEED, climb=climb)


def _part_progress(progress: Callable[[float], None], done: int, parts: int) -> Callable[[float], None]:
    """``progress`` of a job in ``parts`` equal parts, for the part after the first ``done``."""
    return lambda fraction: progress((done + fraction) / parts)


def run(args: argparse.Namespace) -> int:
    # python-control and scipy.signal are imported here, not at start-up of every htauv command.
    from controller.analysis import analyze_glide, stability_map, zero_deflection_glides
    from controller.report import write_report

    model = load_model(args)
    if not 0.0 < args.glide_angle < 90.0:
        raise ParameterError(f"The '--glide-angle' flag must be in (0, 90) deg. Got {args.glide_angle!r} instead.")
    measured = tuple(n.strip() for n in args.measured.split(",") if n.strip())
    unknown = [n for n in measured if n not in model.output_names]
    if not measured or unknown:
        raise ParameterError(f"The '--measured' flag must name outputs among {', '.join(model.output_names)}. "
                             f"Got {args.measured!r} instead.")
    lo_deg, hi_deg = args.map_angles
    if not 0.0 < lo_deg <= hi_deg < 90.0:
        raise ParameterError(f"The '--map-angles' flag must satisfy 0 < LO <= HI < 90 deg. "
                             f"Got {lo_deg!r} {hi_deg!r} instead.")
    if not args.no_map and args.map_size[0] * args.map_size[1] > MAX_MAP_POINTS:
        raise ParameterError(f"The '--map-size' flag asks for {args.map_size[0]} x {args.map_size[1]} = "
                             f"{args.map_size[0] * args.map_size[1]} glides; at most {MAX_MAP_POINTS} are allowed")
    names = ["analysis.md", "analysis.json", "bode.png", "poles.png"] + ([] if args.no_map else ["stability_map.png"])
    out = output_folder(args, names)
    trim = default_trim(model, math.radians(args.glide_angle), args.speed, args.climb)
    analysis = analyze_glide(model, trim, measured=measured)
    maps, families = [], []
    if not args.no_map:
        if args.map_speeds is None:
            v_lo, v_hi = (f * trim["V"] for f in MAP_SPEED_SPAN)
        else:
            v_lo, v_hi = args.map_speeds
        if v_lo > v_hi:
            raise ParameterError(f"The '--map-speeds' flag must satisfy LO <= HI. Got {v_lo!r} {v_hi!r} instead.")
        angles = np.radians(np.linspace(lo_deg, hi_deg, args.map_size[0]))
        speeds = np.linspace(v_lo, v_hi, args.map_size[1])
        progress = progress_bar("stability map")
        parts = 4
        for k, climb in enumerate((False, True)):
            maps.append(stability_map(model, angles, speeds, climb=climb,
                                      progress=_part_progress(progress, 2 * k, parts)))
            families.append(zero_deflection_glides(model, climb=climb,
                                                   progress=_part_progress(progress, 2 * k + 1, parts)))
    with out:
        written = write_report(analysis, out.folder, maps=maps, families=families)
    paths = {key: out.final(path.name) for key, path in written.items()}
    margins = analysis.margins["lqr"]
    print(f"{'climb' if trim.climb else 'dive'} at {math.degrees(abs(trim['zeta'])):.2f} deg, "
          f"{trim['V']:.3f} m/s: LQR loop at {margins.input}: phase margin {margins.phase_margin_deg:.1f} deg, "
          f"|S|max {margins.sensitivity_peak:.3f}")
    for path in paths.values():
        print(path)
    sys.stdout.flush()
    return 0
