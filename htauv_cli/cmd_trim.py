"""``htauv trim``: solve a steady glide and print it (table or JSON)."""

from __future__ import annotations

import argparse
import math

from htauv_cli.common import add_params_flag, finite_float, load_model, positive_float, print_json
from plant.trim import TrimPoint, steady_glide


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


def trim_from_args(model, args: argparse.Namespace) -> TrimPoint:
    """Call :func:`plant.trim.steady_glide` with the flags converted to SI units."""
    return steady_glide(
        model,
        glide_angle=None if args.glide_angle is None else math.radians(args.glide_angle),
        pitch=None if args.pitch is None else math.radians(args.pitch),
        climb=args.climb, speed=args.speed, net_buoyancy=args.net_buoyancy, piston=args.piston,
        elevator=None if args.elevator is None else math.radians(args.elevator),
        slider=args.slider, depth=args.depth)


def format_trim(trim: TrimPoint) -> str:
    """A two-column table of the trim point, angles in degrees."""
    m = trim.model
    lines = [f"steady {'climb' if trim.climb else 'dive'} of '{m.params.name}' (residual {trim.residual:.2e})"]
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
        lines.append(f"  {sig.name:<18} {value:>12.6g} {unit:<6} {sig.description}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    model = load_model(args)
    trim = trim_from_args(model, args)
    if args.json:
        print_json(trim.as_dict())
    else:
        print(format_trim(trim))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("trim", help="solve a steady glide (dive or climb)",
                            description="Solve a steady glide with two quantities fixed. Angles in degrees; "
                                        "--json prints every state, input and output in SI units (rad, m, m/s, kg).")
    add_params_flag(parser)
    add_trim_flags(parser)
    parser.add_argument("--json", action="store_true", help="print the result as JSON (SI units)")
    parser.set_defaults(func=run)
