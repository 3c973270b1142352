"""``htauv fmu build --controller`` and ``htauv fmu ssp``: the MPC as an FMU, and the loop of plant and
controller FMUs as an SSP archive that standard masters run with no Python.

``htauv fmu build --controller`` exports the MPC core of ``--params`` / ``--settings`` (default the core's
settings, ``controller/mpc/export/core.toml``) and its mission (the settings' sawtooth, or ``--plan``'s
phases) as an FMI 2.0 or 3.0 Co-Simulation FMU. ``htauv fmu ssp`` connects a plant FMU and a controller
FMU name to name, with the plant starting at the mission's start state, the master's step at the
controller's sample time and the mission's duration as the stop time, and prints the ``ecos simulate``
command that flies it. With ``--plan`` the legs' modes and set points come from a schedule FMU
(:mod:`fmu.controller.schedule`) recorded from one Python run of the plan.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from htauv_cli.common import load_model, print_json
from plant.errors import OutputError, ParameterError
from plant.files import check_writable_folder

DELAYS = ("none", "one_step")


def _core_settings(args: argparse.Namespace):
    from importlib import resources

    from controller.settings import load_settings

    path = args.settings
    if path is None:
        path = str(resources.files("controller.mpc.export").joinpath("core.toml"))
    return load_settings(path, mpc={"computational_delay": args.computational_delay})


def _mission(model, settings, plan_path: str | None):
    if plan_path is None:
        return None
    from controller.missions.plan import load_plan
    from controller.missions.plan_flight import PlanMission

    return PlanMission(model, load_plan(plan_path), settings)


def _check_out(out: Path, suffix: str) -> None:
    if out.suffix != suffix:
        raise ParameterError(f"The '--out' file must end in '{suffix}'. Got {str(out)!r} instead.")
    if out.is_dir():
        raise OutputError(f"--out '{out}': is a folder; name the file to write")
    check_writable_folder(out.parent, "--out")


def run_build_controller(args: argparse.Namespace) -> int:
    """``htauv fmu build --controller``."""
    from fmu.controller.build import build_controller_fmu

    _check_out(Path(args.out), ".fmu")
    model = load_model(args)
    settings = _core_settings(args)
    mission = _mission(model, settings, args.plan)
    path = build_controller_fmu(model, args.out, settings=settings, mission=mission, fmi_version=args.fmi,
                                compiler=args.cc)
    summary = {"fmu": str(path), "fmi_version": args.fmi, "sample_time": settings.mpc.sample_time,
               "computational_delay": settings.mpc.computational_delay,
               "measurements": list(settings.estimator.measurements), "commands": list(model.input_names)}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {path}: FMI {args.fmi}.0 Co-Simulation MPC of '{model.params.name}' (sample time "
              f"{settings.mpc.sample_time:g} s, computational delay {settings.mpc.computational_delay}; measures "
              f"{', '.join(summary['measurements'])}; commands {', '.join(summary['commands'])})")
    return 0


def _schedule(args: argparse.Namespace, model, settings, folder: Path):
    """The plan flown once by the Python controller against the plant FMU (no noise), its mode and set-point
    schedule as an FMU in ``folder``, and the run."""
    from controller.missions.plan import load_plan
    from controller.missions.plan_flight import PlanMission
    from controller.mpc.controller import MpcController
    from fmu.controller.schedule import build_schedule_fmu, record_schedule
    from fmu.cosim import FmuPlant

    ctrl = MpcController(model, settings, PlanMission(model, load_plan(args.plan), settings))
    with FmuPlant(args.plant) as plant:
        schedule, run = record_schedule(ctrl, plant=plant, noise=False)
    return build_schedule_fmu(schedule, folder / "schedule.fmu"), ctrl.mission, run


def _baked(path: str, name: str) -> float | None:
    """The start value of a controller FMU's baked constant, None if it has none of that name."""
    from fmpy import read_model_description

    for v in read_model_description(path).modelVariables:
        if v.name == name and v.start is not None:
            return float(v.start)
    return None


def run_ssp(args: argparse.Namespace) -> int:
    """``htauv fmu ssp``."""
    import tempfile

    from controller.modes.sawtooth import SawtoothMission
    from fmu.ssp import Component, Connection, fmu_variables, loop_connections, write_ssp
    from fmu.ssp_run import ecos_command

    out = Path(args.out)
    _check_out(out, ".ssp")
    plant, controller = fmu_variables(args.plant), fmu_variables(args.controller)
    step = controller.step_size
    if step is None:
        raise ParameterError(f"--controller '{args.controller}': the FMU proposes no communication step "
                             "(DefaultExperiment stepSize); build it with 'htauv fmu build --controller'")
    model = load_model(args)
    settings = _core_settings(args)
    from controller.settings import COMPUTATIONAL_DELAYS

    baked_delay = _baked(args.controller, "baked.command_delay")
    if baked_delay is not None and int(baked_delay) != COMPUTATIONAL_DELAYS[settings.mpc.computational_delay]:
        raise ParameterError(f"--controller '{args.controller}' was built with a computational delay of "
                             f"{int(baked_delay)} sample(s); --computational-delay is "
                             f"'{settings.mpc.computational_delay}'")
    if abs(step - settings.mpc.sample_time) > 1e-12 * step:
        raise ParameterError(f"--controller '{args.controller}' samples every {step:g} s; the settings' "
                             f"'mpc.sample_time' is {settings.mpc.sample_time:g} s")
    measured = [n for n in controller.inputs if not n.startswith("setpoint.") and n not in ("mode", "reset")]
    links = loop_connections(plant, controller, required=measured)
    with tempfile.TemporaryDirectory(prefix="htauv_ssp_") as tmp:
        components = [Component("controller", Path(args.controller))]
        if args.plan is not None:
            schedule, mission, run = _schedule(args, model, settings, Path(tmp))
            components.append(Component("schedule", schedule))
            links += [Connection("schedule", n, "controller", n) for n in fmu_variables(schedule).outputs]
            stop = float(args.stop_time if args.stop_time is not None else len(run.t) * step)
        else:
            mission = SawtoothMission(model, settings.mission)
            stop = float(args.stop_time if args.stop_time is not None else mission.max_duration)
        x0 = mission.initial_state()
        start = {n: float(v) for n, v in zip(model.state_names, x0) if n in plant.settable}
        components.insert(0, Component("plant", Path(args.plant), start))
        path = write_ssp(out, components, links, step_size=step, stop_time=stop)
    cmd = " ".join(ecos_command(path, step_size=step, stop_time=stop))
    if args.json:
        print_json({"ssp": str(path), "step_size": step, "stop_time": stop, "connections": len(links),
                    "components": [c.name for c in components], "ecos": cmd})
    else:
        print(f"wrote {path}: {', '.join(c.name for c in components)}; {len(links)} connections, step {step:g} s, "
              f"stop {stop:g} s\nrun it: {cmd}")
    return 0


def add_controller_flags(build: argparse.ArgumentParser) -> None:
    """The ``--controller`` flags of ``htauv fmu build``."""
    build.add_argument("--controller", action="store_true",
                       help="export the MPC (the C core) instead of the plant: a Co-Simulation FMU whose inputs are "
                            "the measurements by the plant's output names, the mode and its set points")
    build.add_argument("--settings", metavar="FILE",
                       help="with --controller: the controller settings (default controller/mpc/export/core.toml)")
    build.add_argument("--plan", metavar="PLAN.toml", help="with --controller: bake the phases of this mission plan")
    build.add_argument("--computational-delay", choices=DELAYS, default="one_step",
                       help="with --controller: 'one_step' (default) optimises for the command acting one sample "
                            "after its measurement, as a fixed-step Jacobi master delivers it; 'none' as if at once")


def register_ssp(commands: argparse._SubParsersAction) -> None:
    """``htauv fmu ssp``."""
    from htauv_cli.common import add_params_flag, positive_float

    ssp = commands.add_parser("ssp", help="connect a plant FMU and a controller FMU in an SSP 1.0 archive",
                              description=__doc__.splitlines()[0])
    ssp.add_argument("--plant", required=True, metavar="PLANT.fmu", help="the plant FMU (htauv fmu build)")
    ssp.add_argument("--controller", required=True, metavar="MPC.fmu",
                     help="the controller FMU (htauv fmu build --controller)")
    add_params_flag(ssp)
    ssp.add_argument("--settings", metavar="FILE",
                     help="the mission settings (the sawtooth's start state and duration; default the core's)")
    ssp.add_argument("--plan", metavar="PLAN.toml",
                     help="fly this mission plan: its legs' modes and set points as a schedule FMU, recorded from "
                          "one Python run against the plant FMU (the controller FMU built with the same --plan)")
    ssp.add_argument("--computational-delay", choices=DELAYS, default="one_step",
                     help="the computational delay the controller FMU was built with (default one_step; checked "
                          "against the FMU): the Python run of a --plan flies with it")
    ssp.add_argument("--stop-time", type=positive_float, metavar="S",
                     help="the master's stop time in s (default the mission's max_duration)")
    ssp.add_argument("--out", required=True, metavar="LOOP.ssp", help="the SSP archive to write")
    ssp.add_argument("--json", action="store_true", help="print a summary as JSON")
    ssp.set_defaults(func=run_ssp)
