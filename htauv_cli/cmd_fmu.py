"""``htauv fmu build``: export the plant as a standalone native FMU (FMI 2.0 or 3.0, CS and/or ME); with
``--controller`` the MPC, and ``htauv fmu ssp`` the loop of both (:mod:`htauv_cli.cmd_fmu_loop`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from fmu.export import (
    DEFAULT_COMMUNICATION_STEP,
    DEFAULT_STEP_SIZE,
    MAX_INTERNAL_STEPS_PER_COMMUNICATION,
    MIN_STEP_SIZE,
    build_fmu,
    layout,
)
from htauv_cli.cmd_fmu_loop import add_controller_flags, register_ssp, run_build_controller
from htauv_cli.common import add_params_flag, load_model, positive_float, print_json
from plant.errors import OutputError, ParameterError
from plant.files import check_writable_folder


def _check_flags(args: argparse.Namespace) -> None:
    """What the build would refuse after its work, refused first and by flag."""
    if args.step_size < MIN_STEP_SIZE:
        raise ParameterError(f"The '--step-size' flag must be at least {MIN_STEP_SIZE:g} s: a smaller step takes "
                             f"more than {MAX_INTERNAL_STEPS_PER_COMMUNICATION} internal RK4 steps per "
                             f"{DEFAULT_COMMUNICATION_STEP:g} s communication step. Got {args.step_size!r} instead.")
    out = Path(args.out)
    if out.suffix != ".fmu":
        raise ParameterError(f"The '--out' file must end in '.fmu'. Got {args.out!r} instead.")
    if out.is_dir():
        raise OutputError(f"--out '{out}': is a folder; name the FMU file to write")
    if out.parent.exists() and not out.parent.is_dir():
        raise OutputError(f"--out '{out}': '{out.parent}' is a file, not a folder")
    check_writable_folder(out.parent, "--out")


def run_build(args: argparse.Namespace) -> int:
    if args.controller:
        return run_build_controller(args)
    _check_flags(args)
    model = load_model(args)
    path = build_fmu(model, args.out, fmi_version=args.fmi, interface=args.interface, step_size=args.step_size,
                     compiler=args.cc)
    lay = layout(model)
    counts = {kind: len(lay.by_kind(kind)) for kind in ("state", "input", "parameter")}
    counts["output"] = sum(v.causality == "output" for v in lay.variables)
    tunable = sum(v.variability == "tunable" for v in lay.by_kind("parameter"))
    if args.json:
        print_json({"fmu": str(path), "fmi_version": args.fmi, "interface": args.interface,
                    "step_size": args.step_size, "variables": len(lay.variables), **counts, "tunable": tunable})
    else:
        kinds = {"cs": "Co-Simulation", "me": "Model Exchange", "both": "Co-Simulation and Model Exchange"}
        print(f"wrote {path}: FMI {args.fmi}.0 {kinds[args.interface]} of '{model.params.name}' "
              f"({counts['state']} states, {counts['input']} inputs, {counts['output']} outputs, "
              f"{counts['parameter']} parameters of which {tunable} tunable; fixed RK4 step {args.step_size:g} s)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("fmu", help="export the plant as an FMU",
                            description="Functional Mock-up Unit export of the plant model.")
    commands = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))
    commands.required = True
    build = commands.add_parser("build", help="generate, compile and package the FMU",
                                description="Generate C code of the model with CasADi, compile it with the "
                                            "FMI layer using the system C compiler (warnings as errors) and "
                                            "package binary, sources and buildDescription.xml as an FMU. "
                                            "States start at rest and neutral at the surface (energies at "
                                            "zero), inputs at zero; all values in SI units.")
    add_params_flag(build)
    build.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    build.add_argument("--interface", choices=("cs", "me", "both"), default="both",
                       help="Co-Simulation, Model Exchange or both (default both)")
    build.add_argument("--step-size", type=positive_float, default=DEFAULT_STEP_SIZE, metavar="S",
                       help=f"fixed internal RK4 step of Co-Simulation in s (default {DEFAULT_STEP_SIZE:g})")
    build.add_argument("--cc", metavar="COMPILER", help="C compiler (default: $CC, else cc/gcc/clang on PATH)")
    build.add_argument("--out", required=True, metavar="FILE.fmu", help="the FMU file to write")
    build.add_argument("--json", action="store_true", help="print a summary as JSON")
    add_controller_flags(build)
    build.set_defaults(func=run_build)
    register_ssp(commands)
