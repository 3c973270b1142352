"""``htauv mpc``: a sawtooth mission under the MPC, with the no-elevator and PID baselines; ``htauv mpc export``:
the MPC as a C library.

Writes into ``--out``: ``mission_mpc.csv``, ``mission_pid.csv``, ``mission_no_elevator.csv``
(every state, input, reference, phase, slack, solver status, iterations and solve time per
step, SI units), ``mission.png`` (the standard figure) and ``summary.md`` (the summary table),
and prints the table.
"""

from __future__ import annotations

import argparse
import math
import sys

from htauv_cli.common import (
    add_out_flag,
    add_params_flag,
    finite_float,
    load_model,
    output_folder,
    positive_int,
    progress_bar,
    seed_int,
)
from plant.errors import ParameterError


def _depth_range(text: str) -> tuple[float, float]:
    parts = text.split(":")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected SHALLOW:DEEP in metres, e.g. 5:50, got {text!r}")
    try:
        shallow, deep = float(parts[0]), float(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected SHALLOW:DEEP in metres, e.g. 5:50, got {text!r}") from None
    return shallow, deep


def register(subparsers) -> None:
    p = subparsers.add_parser("mpc", help="run a sawtooth mission under the MPC against the nonlinear plant",
                              description=__doc__.splitlines()[0])
    add_params_flag(p)
    p.add_argument("--settings", metavar="FILE", help="TOML file overriding controller/presets/mpc.toml")
    p.add_argument("--cycles", type=positive_int, help="dive/climb cycles (default from the settings: 3)")
    p.add_argument("--glide-angle", type=finite_float, metavar="DEG",
                   help="glide angle magnitude in degrees (default 25)")
    p.add_argument("--depth", type=_depth_range, metavar="SHALLOW:DEEP",
                   help="turning depths in metres, e.g. 5:50 (default 5:50)")
    p.add_argument("--horizon", type=int, metavar="N",
                   help="prediction horizon in steps (default 40); the move blocks and the soft-row stride "
                        "follow down to it unless given")
    p.add_argument("--blocks", type=int, help="input blocks of the move blocking (default 13)")
    p.add_argument("--mode", choices=("lti", "ltv"), help="LTI (phase trim model) or LTV (relinearised)")
    p.add_argument("--no-baselines", action="store_true", help="run the MPC only")
    p.add_argument("--seed", type=seed_int, default=0, help="measurement-noise seed, >= 0 (default 0)")
    p.add_argument("--from-rest", action="store_true",
                   help="start at rest and neutral at the surface (default: in the dive's steady glide)")
    add_out_flag(p, "out/mpc")
    p.set_defaults(func=run)
    actions = p.add_subparsers(dest="action", metavar="ACTION", parser_class=type(p))
    export = actions.add_parser("export", help="write the MPC as a C library (sources, CMakeLists.txt, Makefile, "
                                               "example main.c)",
                                description="Generate the C core of the MPC for the parameter set, settings and "
                                            "sawtooth mission (or plan): the filter, QP maps, target and fallback "
                                            "law as constant arrays, each phase's QP as OSQP generated code, the "
                                            "documented header htauv_mpc.h, a CMakeLists.txt and a Makefile, an "
                                            "example main.c that replays a CSV of measurements, OSQP's licence "
                                            "and a README.txt. Settings the core cannot bake (LTV mode, DAQP, "
                                            "OSQP's polishing, the nonlinear filter) are refused.")
    add_params_flag(export)
    export.add_argument("--settings", metavar="FILE",
                        help="TOML file overriding controller/presets/mpc.toml (the core needs "
                             "mpc.osqp.polishing = false: controller/mpc/export/core.toml)")
    export.add_argument("--plan", metavar="PLAN.toml", help="bake the phases of a mission plan (default: the "
                                                             "settings' sawtooth mission)")
    export.add_argument("--out", required=True, metavar="DIR", help="the folder to write (empty or absent)")
    export.set_defaults(func=run_export)


def run(args: argparse.Namespace) -> int:
    from controller.kinds import sawtooth_controllers
    from controller.missions.closed_loop import run_mission
    from controller.reports.mission import mission_output_names, summary_table, write_mission_outputs
    from controller.settings import load_settings

    mission: dict = {}
    mpc: dict = {}
    if args.cycles is not None:
        mission["cycles"] = args.cycles
    if args.glide_angle is not None:
        if not 0.0 < args.glide_angle < 90.0:
            raise ParameterError(f"The '--glide-angle' flag must be in (0, 90) deg. Got {args.glide_angle!r} instead.")
        mission["glide_angle"] = math.radians(args.glide_angle)
    if args.depth is not None:
        shallow, deep = args.depth
        if not shallow < deep:
            raise ParameterError(f"The '--depth' range must be SHALLOW:DEEP with SHALLOW < DEEP. "
                                 f"Got {shallow:g}:{deep:g} m instead (reversed).")
        mission["shallow_depth"], mission["deep_depth"] = shallow, deep
    for key in ("horizon", "blocks", "mode"):
        value = getattr(args, key)
        if value is not None:
            mpc[key] = value
    if mpc.get("horizon", 0) >= 1:
        base = load_settings(args.settings).mpc
        for key in ("blocks", "soft_stride"):
            if key not in mpc and getattr(base, key) > mpc["horizon"]:
                mpc[key] = mpc["horizon"]
                print(f"htauv mpc: note: --horizon {mpc['horizon']}: 'mpc.{key}' lowered from "
                      f"{getattr(base, key)} to {mpc['horizon']} (at most the horizon)", file=sys.stderr)
    settings = load_settings(args.settings, mission=mission, mpc=mpc)
    model = load_model(args)
    controllers = sawtooth_controllers(model, settings, baselines=not args.no_baselines)
    out = output_folder(args, mission_output_names(controllers))
    results = []
    with out:
        for ctrl in controllers:
            x0 = ctrl.mission.rest_state() if args.from_rest else None
            results.append(run_mission(ctrl, seed=args.seed, x0=x0, progress=progress_bar(f"{ctrl.name:12s}")))
        title = f"{model.params.name}: {controllers[0].mission.describe()}, MPC {settings.mpc.mode.upper()} " \
                f"N={settings.mpc.horizon}"
        write_mission_outputs(results, out.folder, title)
    print(title)
    print(summary_table(results))
    print(f"wrote {out.final('mission.png')}, {out.final('summary.md')} and one CSV per controller")
    return 0


def run_export(args: argparse.Namespace) -> int:
    from pathlib import Path

    from controller.missions.plan import load_plan
    from controller.missions.plan_flight import PlanMission
    from controller.mpc.controller import MpcController
    from controller.mpc.export.build import check_bakeable
    from controller.mpc.export.library import export_library
    from controller.settings import load_settings

    settings = load_settings(args.settings)
    check_bakeable(settings)
    model = load_model(args)
    mission = PlanMission(model, load_plan(args.plan), settings) if args.plan else None
    ctrl = MpcController(model, settings, mission)
    out = export_library(ctrl, Path(args.out))
    print(f"wrote {out}: the C core of the MPC for '{model.params.name}' ({len(ctrl.mission.phases)} phases, "
          f"{len(ctrl.measured)} measurements, {model.nu} commands); build with cmake or make (README.txt)")
    return 0
