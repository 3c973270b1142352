"""``htauv analyze``: linear analysis of one steady glide (with a stability map over many), of a
propelled level flight or of a hover.

Examples::

    htauv analyze --params htauv --glide-angle 25 --out out/analysis
    htauv analyze --level --speed 1.0 --depth 30 --out out/level
    htauv analyze --hover --depth 30 --out out/hover

A glide trims the vehicle (htauv: the glide angle with the piston at 0.8 of
its stroke unless ``--speed`` fixes the speed; Slocum: at 0.3 m/s unless
``--speed`` is given), linearises it, and writes ``analysis.md``,
``analysis.json``, ``bode.png``, ``poles.png`` and ``stability_map.png`` into
``--out``. Level flight (``--level --speed --depth [--pitch]``) and hover
(``--hover --depth``) write the same files but the stability map, which covers
glides; at a hover the report says which inputs have no authority (the elevator
at rest) and which modes are lost from them.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from htauv_cli.cmd_trim import check_level_flags, level_trim_from_args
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

if TYPE_CHECKING:
    from controller.analysis import GlideAnalysis

DEFAULT_PISTON_FRACTION = 0.8
"""A vehicle with a piston (the htauv): piston set point (fraction of the stroke) when no speed is given;
interior, so the Jacobian is smooth (the end stop makes it kinked at the stroke end)."""

DEFAULT_SLOCUM_SPEED = 0.3
"""A vehicle without a piston (the Slocum): speed (m/s) when none is given."""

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
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--glide-angle", type=positive_float, metavar="DEG",
                      help="analyse a steady glide: glide-angle magnitude in degrees (sign follows --climb)")
    what.add_argument("--level", action="store_true",
                      help="analyse propelled level flight at --speed and --depth (vehicles with thrusters)")
    what.add_argument("--hover", action="store_true", help="analyse a hover (at rest, neutral) at --depth")
    p.add_argument("--speed", type=positive_float, default=None, metavar="M_S",
                   help="glide speed in m/s (default: htauv piston at 0.8 of its stroke; slocum 0.3 m/s); "
                        "with --level the level flight's speed")
    p.add_argument("--depth", type=finite_float, default=None, metavar="M",
                   help="depth in m of the level flight or hover (needed there); of a glide, default 0")
    p.add_argument("--pitch", type=finite_float, default=None, metavar="DEG",
                   help="with --level: pitch in degrees, positive nose-up (default: the pitch of least thrust)")
    p.add_argument("--climb", action="store_true", help="analyse a climb instead of a dive")
    p.add_argument("--measured", default="theta,q,z,V", metavar="NAMES",
                   help="comma-separated measured outputs for the observability test (default: theta,q,z,V)")
    p.add_argument("--map-angles", type=finite_float, nargs=2, default=None, metavar=("LO", "HI"),
                   help="glide-angle range of the stability map in degrees (default: 15 45)")
    p.add_argument("--map-speeds", type=positive_float, nargs=2, default=None, metavar=("LO", "HI"),
                   help="speed range of the stability map in m/s (default: 0.5..1.5 x the analysed speed)")
    p.add_argument("--map-size", type=positive_int, nargs=2, default=None, metavar=("NA", "NV"),
                   help="grid points of the stability map: glide angles, speeds (default: 13 15)")
    p.add_argument("--no-map", action="store_true",
                   help="skip the stability map (level flight and hover have none: it covers glides)")
    add_out_flag(p, "out/analysis")
    p.set_defaults(func=run)


GLIDE_ONLY_FLAGS = ("glide_angle", "climb", "map_angles", "map_speeds", "map_size")
"""Flags of ``htauv analyze`` that apply to a steady glide only (their ``args`` names)."""


def default_trim(model: GliderModel, glide_angle: float, speed: float | None, climb: bool,
                 depth: float = 0.0) -> TrimPoint:
    """The analysed glide: glide angle (rad) with the speed if given, else a default set point, at ``depth`` (m)."""
    if speed is not None:
        return steady_glide(model, glide_angle=glide_angle, speed=speed, climb=climb, depth=depth)
    if model.has_piston:
        lo, hi = model.actuator_state_bounds["d_p"]
        piston = DEFAULT_PISTON_FRACTION * (lo if climb else hi)
        return steady_glide(model, glide_angle=glide_angle, piston=piston, climb=climb, depth=depth)
    return steady_glide(model, glide_angle=glide_angle, speed=DEFAULT_SLOCUM_SPEED, climb=climb, depth=depth)


def summary(analysis: GlideAnalysis) -> list[str]:
    """What ``htauv analyze`` prints about the analysis: the trim and the LQR loops in one line, and at a
    trim where an input has no authority one line on it and on the modes lost."""
    from controller.analysis import input_label

    trim = analysis.trim
    if trim.kind == "glide":
        where = (f"{'climb' if trim.climb else 'dive'} at {math.degrees(abs(trim['zeta'])):.2f} deg, "
                 f"{trim['V']:.3f} m/s")
    elif trim.kind == "level":
        pitch = round(math.degrees(trim["theta"]), 2) + 0.0  # + 0.0: no "-0.00" of round-off
        where = (f"level flight at {trim['V']:.3f} m/s, {trim['z']:g} m, pitch {pitch:.2f} deg, "
                 f"thrust {trim['thrust']:.3f} N")
    else:
        where = f"hover at {trim['z']:g} m"
    loops = []
    for label, m in analysis.margins.items():
        if label.startswith("lqr"):
            phase = (f"phase margin {m.phase_margin_deg:.1f} deg" if math.isfinite(m.phase_margin_deg)
                     else "no gain crossover (loop gain below 1)")
            loops.append((m.input, f"{phase}, |S|max {m.sensitivity_peak:.3f}"))
    for label, (u, _) in analysis.absent_loops.items():
        if label.startswith("lqr"):
            loops.append((u, "no loop through the vehicle" if not analysis.authority[u] else "no LQR"))
    loops.sort(key=lambda item: analysis.lin.input_names.index(item[0]))
    if trim.kind == "glide" and len(loops) == 1:
        lines = [f"{where}: LQR loop at {loops[0][0]}: {loops[0][1]}"]
    else:
        lines = [f"{where}: LQR loops at " + "; ".join(f"{u}: {text}" for u, text in loops)]
    for u, moves in analysis.authority.items():
        if not moves:
            lines.append(f"the {input_label(u)} has no authority here (V = {trim['V']:g} m/s); modes lost from it: "
                         f"{analysis.controllability_of([u]).lost_text()}")
    notes = analysis.authority_notes()
    if notes:
        lines.append(notes[-1])
    if analysis.lqr_failure:
        lines.append(f"no LQR: {analysis.lqr_failure}")
    return lines


def _part_progress(progress: Callable[[float], None], done: int, parts: int) -> Callable[[float], None]:
    """``progress`` of a job in ``parts`` equal parts, for the part after the first ``done``."""
    return lambda fraction: progress((done + fraction) / parts)


def _check_glide_flags(model: GliderModel, args: argparse.Namespace) -> tuple[float, float]:
    """Check the glide flags; the map's glide-angle range (deg)."""
    if not 0.0 < args.glide_angle < 90.0:
        raise ParameterError(f"The '--glide-angle' flag must be in (0, 90) deg. Got {args.glide_angle!r} instead.")
    if args.pitch is not None:
        raise ParameterError(f"The '--pitch' flag applies with --level (a glide is fixed by --glide-angle and "
                             f"--speed). Got --pitch {args.pitch!r} with --glide-angle.")
    lo_deg, hi_deg = DEFAULT_MAP_ANGLES if args.map_angles is None else args.map_angles
    if not 0.0 < lo_deg <= hi_deg < 90.0:
        raise ParameterError(f"The '--map-angles' flag must satisfy 0 < LO <= HI < 90 deg. "
                             f"Got {lo_deg!r} {hi_deg!r} instead.")
    size = DEFAULT_MAP_SIZE if args.map_size is None else args.map_size
    if not args.no_map and size[0] * size[1] > MAX_MAP_POINTS:
        raise ParameterError(f"The '--map-size' flag asks for {size[0]} x {size[1]} = "
                             f"{size[0] * size[1]} glides; at most {MAX_MAP_POINTS} are allowed")
    return lo_deg, hi_deg


def run(args: argparse.Namespace) -> int:
    # python-control and scipy.signal are imported here, not at start-up of every htauv command.
    from controller.analysis import analyze_glide, stability_map, zero_deflection_glides
    from controller.analysis.report import write_report

    model = load_model(args)
    glide = not (args.level or args.hover)
    if glide:
        lo_deg, hi_deg = _check_glide_flags(model, args)
    else:
        check_level_flags(model, args, GLIDE_ONLY_FLAGS)
    measured = tuple(n.strip() for n in args.measured.split(",") if n.strip())
    unknown = [n for n in measured if n not in model.output_names]
    if not measured or unknown:
        raise ParameterError(f"The '--measured' flag must name outputs among {', '.join(model.output_names)}. "
                             f"Got {args.measured!r} instead.")
    with_map = glide and not args.no_map
    names = ["analysis.md", "analysis.json", "bode.png", "poles.png"] + (["stability_map.png"] if with_map else [])
    out = output_folder(args, names)
    if glide:
        trim = default_trim(model, math.radians(args.glide_angle), args.speed, args.climb,
                            0.0 if args.depth is None else args.depth)
    else:
        trim = level_trim_from_args(model, args)
    analysis = analyze_glide(model, trim, measured=measured)
    maps, families = [], []
    if with_map:
        if args.map_speeds is None:
            v_lo, v_hi = (f * trim["V"] for f in MAP_SPEED_SPAN)
        else:
            v_lo, v_hi = args.map_speeds
        if v_lo > v_hi:
            raise ParameterError(f"The '--map-speeds' flag must satisfy LO <= HI. Got {v_lo!r} {v_hi!r} instead.")
        size = DEFAULT_MAP_SIZE if args.map_size is None else args.map_size
        angles = np.radians(np.linspace(lo_deg, hi_deg, size[0]))
        speeds = np.linspace(v_lo, v_hi, size[1])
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
    for line in summary(analysis):
        print(line)
    for path in paths.values():
        print(path)
    sys.stdout.flush()
    return 0
