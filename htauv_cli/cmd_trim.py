"""``htauv trim``: solve a steady glide, a propelled level flight or a hover and print it (table or JSON).

Examples::

    htauv trim --glide-angle 25 --piston 0.05          # steady dive: two quantities fixed
    htauv trim --level --speed 1.0 --depth 30          # level flight, the pitch of least thrust
    htauv trim --level --speed 1.0 --depth 30 --pitch 2
    htauv trim --hover --depth 30                      # at rest and neutral
"""

from __future__ import annotations

import argparse
import math

from htauv_cli.common import add_params_flag, finite_float, load_model, positive_float, print_json
from plant.errors import ParameterError
from plant.model import GliderModel
from plant.trim import TrimPoint, hover, steady_glide, steady_level

ROUND_OFF = 1e-9
"""Printed values of a level flight or hover smaller than this (in the printed unit) are round-off, shown as 0."""

MAX_LEVEL_SPEED_FLAG = 20.0
"""Largest ``--speed`` (m/s) of a level flight, as :func:`plant.trim.steady_level` accepts."""

GLIDE_ONLY_FLAGS = ("glide_angle", "net_buoyancy", "piston", "elevator", "slider", "climb")
"""Flags of ``htauv trim`` that fix a steady glide only (their ``args`` names)."""


def add_trim_flags(parser: argparse.ArgumentParser) -> None:
    """The flags that fix a steady glide (shared with ``simulate``)."""
    g = parser.add_argument_group("steady glide (fix two of these; angles in degrees)")
    g.add_argument("--glide-angle", type=positive_float, metavar="DEG",
                   help="glide angle magnitude |zeta| in degrees (dive unless --climb)")
    g.add_argument("--pitch", type=finite_float, metavar="DEG",
                   help="pitch angle theta in degrees, positive nose-up (as gliders log it)")
    g.add_argument("--speed", type=positive_float, metavar="M_S", help="glide speed in m/s")
    g.add_argument("--net-buoyancy", type=finite_float, metavar="KG",
                   help="net buoyancy m_0 in kg (positive dives, negative climbs)")
    g.add_argument("--piston", type=finite_float, metavar="M", help="htauv: piston displacement d_p in m")
    g.add_argument("--elevator", type=finite_float, metavar="DEG",
                   help="htauv: elevator angle in degrees (default 0 when only one other value is given)")
    g.add_argument("--slider", type=finite_float, metavar="M", help="slocum: sliding-mass position r_p1 in m")
    g.add_argument("--climb", action="store_true", help="climb (surfacing) instead of dive")
    g.add_argument("--depth", type=finite_float, default=0.0, metavar="M",
                   help="depth of the glide in m (default 0): the water column there sets the net buoyancy")


def add_level_flags(parser: argparse.ArgumentParser) -> None:
    """``--level`` and ``--hover`` (one or the other), for vehicles with thrusters."""
    g = parser.add_argument_group("level flight and hover (vehicles with thrusters; instead of a glide)")
    modes = g.add_mutually_exclusive_group()
    modes.add_argument("--level", action="store_true",
                       help="propelled level flight at --speed (m/s) and --depth (m); --pitch (degrees) fixes "
                            "the pitch, else the pitch of least thrust")
    modes.add_argument("--hover", action="store_true", help="at rest and neutral at --depth (m)")


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _given(args: argparse.Namespace, names: tuple[str, ...]) -> list[str]:
    """The flags among ``names`` that the command line sets."""
    out = []
    for name in names:
        value = getattr(args, name, None)
        if value is not None and value is not False:
            out.append(name)
    return out


def _shown(args: argparse.Namespace, name: str) -> str:
    value = getattr(args, name)
    if value is True:
        return _flag(name)
    shown = " ".join(f"{v:g}" for v in value) if isinstance(value, (list, tuple)) else f"{value:g}"
    return f"{_flag(name)} {shown}"


def check_level_flags(model: GliderModel, args: argparse.Namespace, glide_only: tuple[str, ...]) -> None:
    """Refuse a ``--level`` or ``--hover`` request that a flag contradicts or misses, one message each.

    ``args.depth`` must be None when ``--depth`` is not given. Raises :class:`ParameterError` naming the
    flag, what was expected and what was found.
    """
    mode = "--level" if args.level else "--hover"
    takes = ("a level flight is fixed by --speed, --depth and optionally --pitch" if args.level
             else "a hover is fixed by --depth alone")
    extra = glide_only + (() if args.level else ("speed", "pitch"))
    for name in _given(args, extra):
        raise ParameterError(f"The '{_flag(name)}' flag does not apply with {mode}: {takes}. "
                             f"Got {_shown(args, name)}.")
    needed = {"speed": "--speed M_S", "depth": "--depth M"} if args.level else {"depth": "--depth M"}
    missing = [_flag(n) for n in needed if getattr(args, n) is None]
    if missing:
        what = "the level flight's speed and depth" if args.level else "the hover's depth"
        raise ParameterError(f"The '{mode}' flag needs {' and '.join(needed.values())}: {what}. "
                             f"Got no {' and no '.join(missing)}.")
    if args.level and not model.has_thruster:
        raise ParameterError(f"The '--level' flag needs a vehicle with thrusters (a [thruster] section in the "
                             f"parameter set). Got --params {args.params}, whose set '{model.params.name}' has none.")
    if args.depth < 0.0:
        raise ParameterError(f"The '--depth' flag must be at least 0 m with {mode}. Got {args.depth!r} instead.")
    if args.level and not args.speed <= MAX_LEVEL_SPEED_FLAG:
        raise ParameterError(f"The '--speed' flag must be in (0, {MAX_LEVEL_SPEED_FLAG:g}] m/s with --level. "
                             f"Got {args.speed!r} instead.")
    if args.level and args.pitch is not None and not -90.0 < args.pitch < 90.0:
        raise ParameterError(f"The '--pitch' flag must be in (-90, 90) deg. Got {args.pitch!r} instead.")


def level_trim_from_args(model: GliderModel, args: argparse.Namespace) -> TrimPoint:
    """Call :func:`plant.trim.steady_level` or :func:`plant.trim.hover` with the flags in SI units."""
    if args.level:
        pitch = None if args.pitch is None else math.radians(args.pitch)
        return steady_level(model, args.depth, args.speed, pitch)
    return hover(model, args.depth)


def trim_from_args(model, args: argparse.Namespace) -> TrimPoint:
    """Call :func:`plant.trim.steady_glide` with the flags converted to SI units."""
    return steady_glide(
        model,
        glide_angle=None if args.glide_angle is None else math.radians(args.glide_angle),
        pitch=None if args.pitch is None else math.radians(args.pitch),
        climb=args.climb, speed=args.speed, net_buoyancy=args.net_buoyancy, piston=args.piston,
        elevator=None if args.elevator is None else math.radians(args.elevator),
        slider=args.slider, depth=0.0 if args.depth is None else args.depth)


def trim_heading(trim: TrimPoint) -> str:
    """``"steady dive"``, ``"level flight"`` or ``"hover"`` and where: the first line of :func:`format_trim`."""
    name = trim.model.params.name
    if trim.kind == "level":
        return f"level flight of '{name}' at {trim['z']:g} m and {trim['V']:.6g} m/s"
    if trim.kind == "hover":
        return f"hover of '{name}' at {trim['z']:g} m"
    return f"steady {'climb' if trim.climb else 'dive'} of '{name}'"


def format_trim(trim: TrimPoint) -> str:
    """A two-column table of the trim point, angles in degrees (round-off of a level flight or hover as 0)."""
    m = trim.model
    lines = [f"{trim_heading(trim)} (residual {trim.residual:.2e})"]
    seen = set()
    for sig in m.outputs + m.states + m.inputs:
        if sig.name in seen or sig.name == "x":
            continue
        seen.add(sig.name)
        value = trim[sig.name]
        unit = sig.unit
        if unit == "rad":
            value, unit = math.degrees(value), "deg"
        elif unit == "rad/s":
            value, unit = math.degrees(value), "deg/s"
        if trim.kind != "glide" and abs(value) < ROUND_OFF:
            value = 0.0  # also no "-0"
        lines.append(f"  {sig.name:<18} {value:>12.6g} {unit:<6} {sig.description}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    model = load_model(args)
    if args.level or args.hover:
        check_level_flags(model, args, GLIDE_ONLY_FLAGS)
        trim = level_trim_from_args(model, args)
    else:
        trim = trim_from_args(model, args)
    if args.json:
        print_json(trim.as_dict() if trim.kind == "glide" else {**trim.as_dict(), "kind": trim.kind})
    else:
        print(format_trim(trim))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("trim", help="solve a steady glide (dive or climb), a level flight or a hover",
                            description="Solve a steady glide with two quantities fixed, or (a vehicle with "
                                        "thrusters) a propelled level flight at a speed and depth (--level), or a "
                                        "hover at a depth (--hover). Angles in degrees; --json prints every "
                                        "state, input and output in SI units (rad, m, m/s, kg, N, W, J).")
    add_params_flag(parser)
    add_trim_flags(parser)
    add_level_flags(parser)
    parser.set_defaults(depth=None)  # a glide's depth defaults to 0; level flight and hover need it given
    parser.add_argument("--json", action="store_true", help="print the result as JSON (SI units)")
    parser.set_defaults(func=run)
