"""``htauv simulate``: an open-loop run from a steady glide or from a slow level glide."""

from __future__ import annotations

import argparse
import math

import numpy as np

from htauv_cli.cmd_trim import (
    GLIDE_ONLY_FLAGS,
    add_level_flags,
    add_trim_flags,
    check_level_flags,
    level_trim_from_args,
    trim_from_args,
)
from htauv_cli.common import (
    add_out_flag,
    add_params_flag,
    finite_float,
    load_model,
    output_folder,
    positive_float,
    print_json,
)
from plant.errors import ParameterError, SolverError
from plant.input_table import read_input_table, sample_input_table
from plant.library_output import library_output
from plant.simulate import MAX_SAMPLES, level_glide_state, simulate
from plant.trim.scale import MAGNITUDE_LIMIT, extreme_parameters

_TRIM_FLAGS = ("glide_angle", "pitch", "speed", "net_buoyancy", "piston", "elevator", "slider")


def initial_state(model, args: argparse.Namespace) -> tuple[np.ndarray, np.ndarray]:
    """Start state and the input that holds it (a trim point if any trim flag, --level or --hover is given)."""
    if args.level or args.hover:
        check_level_flags(model, args, GLIDE_ONLY_FLAGS)
        trim = level_trim_from_args(model, args)
        return trim.x, trim.u
    if any(getattr(args, name) is not None for name in _TRIM_FLAGS):
        trim = trim_from_args(model, args)
        return trim.x, trim.u
    return level_glide_state(model, depth=args.depth), np.zeros(model.nu)


def run(args: argparse.Namespace) -> int:
    model = load_model(args)
    if args.dt > args.duration:
        raise ParameterError(f"--dt must not exceed --duration. Got dt = {args.dt} s, duration = {args.duration} s.")
    samples = math.floor(args.duration / args.dt + 0.5) + 1
    if samples > MAX_SAMPLES:
        raise ParameterError(f"--duration {args.duration:g} s at --dt {args.dt:g} s gives {samples:.3g} samples; at "
                             f"most {MAX_SAMPLES} are allowed (a longer --dt or a shorter --duration)")
    commands = {"--elevator-cmd": args.elevator_cmd, "--piston-speed-cmd": args.piston_speed_cmd,
                "--thrust-cmd": args.thrust_cmd}
    given = [flag for flag, value in commands.items() if value is not None]
    if args.inputs is not None and given:
        raise ParameterError(f"{given[0]} cannot be combined with --inputs: the table gives every input")
    if args.thrust_cmd is not None and not model.has_thruster:
        raise ParameterError(f"--thrust-cmd needs a vehicle with thrusters; the '{model.params.name}' parameter set "
                             "has none")
    out = output_folder(args, ["simulation.csv", "simulation.png"])
    x0, u_hold = initial_state(model, args)
    t = np.arange(0.0, args.duration + args.dt / 2, args.dt)
    if args.inputs is not None:
        t_tab, u_tab = read_input_table(args.inputs, model)
        inputs = sample_input_table(t_tab, u_tab, t)
    else:
        u = u_hold.copy()
        if args.elevator_cmd is not None or args.piston_speed_cmd is not None:
            if not {"delta_cmd", "piston_speed_cmd"} <= set(model.input_names):
                raise ParameterError("--elevator-cmd and --piston-speed-cmd need a vehicle with an elevator and a "
                                     "piston; use --inputs TABLE.csv for this vehicle")
            if args.elevator_cmd is not None:
                u[model.input_index("delta_cmd")] = math.radians(args.elevator_cmd)
            if args.piston_speed_cmd is not None:
                u[model.input_index("piston_speed_cmd")] = args.piston_speed_cmd
        if args.thrust_cmd is not None:
            u[model.input_index("thrust_cmd")] = args.thrust_cmd
        inputs = u
    with out:
        try:
            with library_output():  # CVODES' warnings (through CasADi's prints) for --verbose, not the terminal
                result = simulate(model, x0, t, inputs, method=args.method, rtol=args.rtol, atol=args.atol)
        except SolverError as exc:
            extremes = extreme_parameters(model)
            if not extremes:
                raise
            raise ParameterError(f"{', '.join(extremes)}: of a magnitude no vehicle has (beyond {MAGNITUDE_LIMIT:g} "
                                 f"or below {1 / MAGNITUDE_LIMIT:g} in SI units): {exc}") from None
        result.to_csv(out.path("simulation.csv"))
        result.plot(out.path("simulation.png"), label=model.params.name)
    final = result.final()
    final["surfaced"] = result.surfaced
    if args.json:
        print_json(final)
    else:
        print(f"simulated {result.t[-1]:g} s of '{model.params.name}'"
              f"{' (ended at the surface)' if result.surfaced else ''}: final depth {final['z']:.2f} m, "
              f"pitch {math.degrees(final['theta']):.2f} deg, speed {final['V']:.3f} m/s")
        print(f"wrote {out.final('simulation.csv')} and {out.final('simulation.png')}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("simulate", help="open-loop simulation with CSV and figure",
                            description="Simulate the nonlinear model. Starts from the steady glide the trim "
                                        "flags fix (or the level flight or hover of --level, --hover), else "
                                        "from a slow level glide (0.1 m/s) at --depth. Inputs: "
                                        "the trim input held, constant commands, or a CSV table (t and the "
                                        "model's input names, SI units, held until the next row). Angles on "
                                        "the command line in degrees.")
    add_params_flag(parser)
    add_trim_flags(parser)
    add_level_flags(parser)
    parser.add_argument("--duration", type=positive_float, default=600.0, metavar="S",
                        help="simulated time in s (default 600)")
    parser.add_argument("--dt", type=positive_float, default=1.0, metavar="S",
                        help="output sample time in s (default 1)")
    parser.add_argument("--inputs", metavar="CSV", help="piecewise-constant input table")
    parser.add_argument("--elevator-cmd", type=finite_float, metavar="DEG",
                        help="htauv: constant elevator command in degrees")
    parser.add_argument("--piston-speed-cmd", type=finite_float, metavar="M_S",
                        help="htauv: constant piston speed command in m/s")
    parser.add_argument("--thrust-cmd", type=finite_float, metavar="N",
                        help="constant thrust command in N (vehicles with thrusters)")
    parser.add_argument("--method", choices=("cvodes", "rk4"), default="cvodes", help="integrator")
    parser.add_argument("--rtol", type=positive_float, default=1e-8, help="CVODES relative tolerance")
    parser.add_argument("--atol", type=positive_float, default=1e-10, help="CVODES absolute tolerance")
    parser.add_argument("--json", action="store_true", help="print the final values as JSON (SI units)")
    add_out_flag(parser)
    parser.set_defaults(func=run)
