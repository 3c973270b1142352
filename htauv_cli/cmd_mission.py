"""``htauv mission``: fly a mission plan (TOML) under the MPC and the PID baseline against the nonlinear plant.

Writes into ``--out``: ``mission_mpc.csv`` and ``mission_pid.csv`` (every state, input, power, energy,
reference, phase, leg and solver figure per step, SI units), ``mission.png`` (depth, pitch, elevator,
thrust, piston, speed and energy, the legs shaded), ``legs.csv`` and ``summary.md`` (per leg and
controller: duration, distance, depth and pitch errors, energy in Wh and Wh/km, pumped volume, piston
reversals, solver failures), and prints the table. A leg that cannot complete ends the run with a
status naming it; the outputs are written all the same, and the command exits with status 3.
"""

from __future__ import annotations

import argparse

from htauv_cli.common import add_out_flag, add_params_flag, load_model, output_folder, progress_bar, seed_int

EXIT_NOT_COMPLETED = 3
"""Exit status of a run in which a mission did not complete (its outputs are written)."""


def register(subparsers) -> None:
    p = subparsers.add_parser("mission", help="fly a mission plan (glide, descend, inspect, hover, surface legs)",
                              description=__doc__.splitlines()[0])
    p.add_argument("plan", metavar="PLAN.toml", help="the mission plan (see examples/missions/survey.toml)")
    add_params_flag(p)
    p.add_argument("--settings", metavar="FILE", help="TOML file overriding controller/presets/mpc.toml")
    p.add_argument("--no-baselines", action="store_true", help="fly the MPC only")
    p.add_argument("--controller-fmu", metavar="MPC.fmu",
                   help="the MPC is this controller FMU (htauv fmu build --controller --plan PLAN.toml) flown "
                        "through FMPy: its phase changes fall one sample after the Python MPC's")
    p.add_argument("--seed", type=seed_int, default=0, help="measurement-noise seed, >= 0 (default 0)")
    add_out_flag(p, "out/mission")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from controller.kinds import plan_controllers
    from controller.missions.plan import load_plan
    from controller.missions.plan_flight import fly_plan
    from controller.reports.legs import leg_table, plan_output_names, write_plan_outputs
    from controller.settings import load_settings

    plan = load_plan(args.plan)
    settings = load_settings(args.settings)
    model = load_model(args)
    out = output_folder(args, plan_output_names(["MPC"] if args.no_baselines else ["MPC", "PID"]))
    controllers = plan_controllers(model, plan, settings, baselines=not args.no_baselines)
    if args.controller_fmu is not None:
        from controller.missions.plan_flight import PlanMission
        from controller.mpc.controller import MpcController
        from fmu.controller import FmuController

        i = next(k for k, c in enumerate(controllers) if isinstance(c, MpcController))
        fmu = FmuController(args.controller_fmu, model, settings, PlanMission(model, plan, settings))
        fmu.name = controllers[i].name  # in the MPC's place: its outputs, its row of the tables
        controllers[i] = fmu
    with out:
        results = fly_plan(controllers, seed=args.seed, progress=lambda name: progress_bar(f"{name:6s}"))
        title = f"{model.params.name}: {controllers[0].mission.describe()}"
        rows = write_plan_outputs(results, plan, out.folder, title)
    print(title)
    for r in results:
        print(f"{r.name}: {r.status}")
    print(leg_table(rows))
    print(f"wrote {out.final('mission.png')}, {out.final('legs.csv')}, {out.final('summary.md')} and one CSV "
          "per controller")
    return 0 if all(r.completed for r in results) else EXIT_NOT_COMPLETED
