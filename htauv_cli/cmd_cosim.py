"""``htauv cosim``: the MPC against the plant FMU (FMPy master), beside the MPC against the CasADi plant.

Flies the settings' sawtooth, or with ``--plan`` a mission plan (:mod:`controller.missions.plan`) leg by leg,
twice through the one closed-loop master (:func:`controller.missions.closed_loop.run_mission`): against the FMU
and against the CasADi plant. Writes into ``--out``: one CSV per run (``mission_mpc_vs_fmu.csv``,
``mission_mpc_vs_casadi.csv``: every state, input, output and controller-log column per step, SI units),
``mission.png`` (the standard mission figure of both runs), ``summary.md`` (the summary table of both
runs and their differences) and ``difference.json`` (largest differences of inputs and outputs, phase
switch times; with ``--plan`` also the leg events and leg end times of both runs), with ``--plan``
``leg_events.csv`` (every leg start, turn and end of both runs), and prints the table and the
differences.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from fmu.errors import FMUError
from htauv_cli.common import (
    add_out_flag,
    add_params_flag,
    load_model,
    output_folder,
    positive_float,
    positive_int,
    progress_bar,
    seed_int,
)
from plant.errors import ParameterError
from plant.model import GliderModel

COMPARED_OUTPUTS = ("z", "theta", "q", "V")
"""Outputs whose difference between the two runs is reported, besides every input and actuator state."""

EVENTS_FILE = "leg_events.csv"
"""The leg events of a ``--plan`` run (both runs, one event a row)."""

FLAGS_NOT_WITH_PLAN = ("cycles",)
"""Flags that set the sawtooth mission, which a plan replaces (its glide legs give their own cycles)."""


def compared_signals(model: GliderModel) -> tuple[str, ...]:
    """The signals whose difference between the two runs is reported: every input, the outputs of
    :data:`COMPARED_OUTPUTS`, the actuator states (elevator, piston, thrust) and, when the model keeps
    one, the total energy spent."""
    states = [a.state for a in model.actuators]
    energy = ["E_total"] if "E_total" in model.output_names else []
    return tuple(dict.fromkeys([*model.input_names, *COMPARED_OUTPUTS, *states, *energy]))


def register(subparsers) -> None:
    p = subparsers.add_parser("cosim", help="co-simulate the MPC against the plant FMU with FMPy",
                              description=__doc__.splitlines()[0] + " The FMU must have a Co-Simulation "
                                          "interface (see 'htauv fmu build'); --params names the controller's "
                                          "model and the CasADi plant.")
    p.add_argument("--fmu", required=True, metavar="FILE.fmu", help="the plant FMU (FMI 2.0 or 3.0, CS)")
    add_params_flag(p)
    p.add_argument("--settings", metavar="FILE", help="TOML file overriding the controller settings")
    p.add_argument("--plan", metavar="PLAN.toml",
                   help="fly this mission plan leg by leg (e.g. examples/missions/survey.toml; SI units, angles "
                        "in rad) instead of the settings' sawtooth; not with --cycles")
    p.add_argument("--cycles", type=positive_int, help="dive/climb cycles of the sawtooth (default from the settings)")
    p.add_argument("--controller-fmu", metavar="MPC.fmu",
                   help="fly this controller FMU (htauv fmu build --controller, built with the same --settings) "
                        "instead of the Python MPC in both runs")
    p.add_argument("--seed", type=seed_int, default=0,
                   help="measurement-noise seed, >= 0, the same for both runs (default 0)")
    p.add_argument("--no-noise", action="store_true", help="run without measurement noise")
    p.add_argument("--qp-tol", type=positive_float, metavar="EPS",
                   help="OSQP eps_abs and eps_rel of the MPC in both runs (default from the settings); the "
                        "runs cannot agree more closely than the QP is solved, e.g. 1e-8 for a tight comparison")
    p.add_argument("--reference", choices=("rk4", "cvodes"), default="rk4",
                   help="integrator of the CasADi reference plant: 'rk4' with the FMU's own fixed step "
                        "(isolates the FMU; the default) or 'cvodes' (variable step, tight tolerance)")
    add_out_flag(p, "out/cosim")
    p.set_defaults(func=run)


def divides(step: float, sample_time: float) -> bool:
    """Whether ``sample_time`` is a whole number of ``step``s (to 1e-9 relative)."""
    n = round(sample_time / step)
    return n >= 1 and abs(n * step - sample_time) <= 1e-9 * sample_time


def _switch_times(t: np.ndarray, phase: np.ndarray) -> list[float]:
    return [float(v) for v in t[1:][phase[1:] != phase[:-1]]]


def leg_end_times(events: list[tuple[float, int, str]]) -> list[float]:
    """The times (s) at which the legs of a plan ended (``"end"`` events; a leg that timed out ends the run)."""
    return [float(t) for t, _, event in events if event in ("end", "timeout")]


def _check_flags(args: argparse.Namespace) -> None:
    """Flags that cannot go together, refused before any work."""
    if args.plan is None:
        return
    for name in FLAGS_NOT_WITH_PLAN:
        if getattr(args, name) is not None:
            raise ParameterError(f"--{name.replace('_', '-')} does not apply to --plan: the plan's legs set the "
                                 "mission (a glide leg its own 'cycles')")


def run(args: argparse.Namespace) -> int:
    from controller.missions.closed_loop import run_mission
    from controller.mpc.controller import MpcController
    from controller.settings import load_settings
    from fmu.cosim import FmuPlant

    _check_flags(args)
    if not Path(args.fmu).is_file():
        raise FMUError(f"FMU file '{args.fmu}' does not exist")
    plan = None
    if args.plan is not None:
        from controller.missions.plan import load_plan

        plan = load_plan(args.plan)
    model = load_model(args)
    with FmuPlant(args.fmu, instance_name="check") as probe:
        fmu_step = probe.fixed_step_size
        missing = [n for n in model.state_names + model.input_names + model.output_names
                   if n not in probe.state_names + probe.input_names + probe.output_names]
    if missing:
        raise FMUError(f"the FMU '{args.fmu}' does not match the '{model.params.name}' model: it lacks "
                       f"{', '.join(missing)}")
    if args.reference == "rk4" and fmu_step is None:
        raise FMUError(f"the FMU '{args.fmu}' declares no fixed internal step; use --reference cvodes")
    mpc = {} if args.qp_tol is None else {"osqp": {"eps_abs": args.qp_tol, "eps_rel": args.qp_tol}}
    settings = load_settings(args.settings, mission={} if args.cycles is None else {"cycles": args.cycles}, mpc=mpc)

    from controller.missions.plan_flight import PlanMission

    def controller() -> tuple[Any, PlanMission | None]:
        """A fresh controller and its plan mission, if any (each run keeps its own leg events); with
        --controller-fmu the controller FMU (fmu.controller.FmuController) instead of the Python MPC."""
        mission = None if plan is None else PlanMission(model, plan, settings)
        if args.controller_fmu is not None:
            from fmu.controller import FmuController

            return FmuController(args.controller_fmu, model, settings, mission), mission
        return MpcController(model, settings, mission), mission

    ctrl, fmu_mission = controller()  # a plan the vehicle cannot fly is refused here, naming the leg and key
    rk4_step = fmu_step if args.reference == "rk4" else None
    if rk4_step is not None and not divides(rk4_step, ctrl.sample_time):
        raise FMUError(f"the FMU's fixed internal step {rk4_step:g} s does not divide the controller's sample "
                       f"time {ctrl.sample_time:g} s ('mpc.sample_time'): the CasADi reference cannot take the "
                       "same steps; rebuild the FMU with a --step-size that divides it, or use --reference cvodes")
    names = ["mission_mpc_vs_fmu.csv", "mission_mpc_vs_casadi.csv", "mission.png", "summary.md", "difference.json"]
    out = output_folder(args, names + ([EVENTS_FILE] if plan is not None else []))
    with out:
        with FmuPlant(args.fmu) as plant:
            fmu_run = run_mission(ctrl, plant=plant, noise=not args.no_noise, seed=args.seed,
                                  progress=progress_bar("MPC vs FMU   "))
        fmu_run.name = "MPC vs FMU"
        ref_ctrl, ref_mission = controller()
        reference = run_mission(ref_ctrl, noise=not args.no_noise, seed=args.seed, rk4_step=rk4_step,
                                progress=progress_bar("MPC vs CasADi"))
        reference.name = "MPC vs CasADi"
        events = None
        if fmu_mission is not None and ref_mission is not None:
            events = {"fmu": list(fmu_mission.events), "casadi": list(ref_mission.events)}
        paths = _write(out.folder, model, ctrl, fmu_run, reference, args, events)
    print(paths["title"])
    print(paths["table"])
    print(paths["lines"])
    written = [out.final(n) for n in ("mission.png", "summary.md", "difference.json")]
    if plan is not None:
        written.append(out.final(EVENTS_FILE))
    print(f"largest input difference: {paths['worst']:.2e} of the input range; wrote {', '.join(map(str, written))} "
          "and one CSV per run")
    return 0 if math.isfinite(paths["worst"]) else 1


def _write(folder: Path, model: GliderModel, ctrl, fmu_run, reference, args: argparse.Namespace,
           events: dict[str, list[tuple[float, int, str]]] | None) -> dict[str, Any]:
    """The two runs' outputs and their difference into ``folder``; the texts to print."""
    from controller.missions.closed_loop import compare
    from controller.reports.mission import summary_table, write_mission_outputs

    compared = compared_signals(model)
    diff = compare(fmu_run, reference, compared)
    input_rel = {a.input: diff[a.input] / (a.high - a.low) for a in model.actuators}
    switches = {"fmu": _switch_times(fmu_run.t, fmu_run.log["phase"]),
                "casadi": _switch_times(reference.t, reference.log["phase"])}
    report: dict[str, Any] = {"max_difference": {n: diff[n] for n in compared},
                              "max_difference_of_input_range": input_rel,
                              "phase_switch_times": switches,
                              "steps": {"fmu": int(fmu_run.t.size), "casadi": int(reference.t.size)},
                              "sample_time": fmu_run.sample_time,
                              "status": {"fmu": fmu_run.status, "casadi": reference.status}}
    title = f"{model.params.name}: {ctrl.mission.describe()}; plant FMU {Path(args.fmu).name} vs CasADi"
    paths = write_mission_outputs([fmu_run, reference], folder, title)
    lines = ["", "| difference FMU - CasADi | largest absolute | of the range |", "|---|---|---|"]
    for name in compared:
        unit = model.signal(name).unit
        lines.append(f"| {name} [{unit}] | {diff[name]:.3e} | {diff[name + '_rel']:.2e} |")
    same = switches["fmu"] == switches["casadi"]
    lines.append(f"\nphase switches at {', '.join(f'{v:g}' for v in switches['fmu'])} s (FMU) and "
                 f"{', '.join(f'{v:g}' for v in switches['casadi'])} s (CasADi): "
                 f"{'the same' if same else 'different'}")
    if events is not None:
        ends = {run: leg_end_times(ev) for run, ev in events.items()}
        report["leg_events"] = {run: [{"t": float(t), "leg": int(leg), "event": event} for t, leg, event in ev]
                                for run, ev in events.items()}
        report["leg_end_times"] = ends
        lines.append(f"leg ends at {', '.join(f'{v:g}' for v in ends['fmu'])} s (FMU) and "
                     f"{', '.join(f'{v:g}' for v in ends['casadi'])} s (CasADi): "
                     f"{'the same' if ends['fmu'] == ends['casadi'] else 'different'}")
        _write_events(folder / EVENTS_FILE, ctrl, events)
    (folder / "difference.json").write_text(json.dumps(report, indent=2) + "\n", "utf-8")
    with paths["summary"].open("a", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
    return {"title": title, "table": summary_table([fmu_run, reference]), "lines": "\n".join(lines),
            "worst": max(input_rel.values())}


def _write_events(path: Path, ctrl, events: dict[str, list[tuple[float, int, str]]]) -> None:
    """``leg_events.csv``: ``run, t [s], leg, kind, event`` of both runs, in time order per run."""
    import csv

    legs = ctrl.mission.legs  # a plan mission's
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["run", "t [s]", "leg", "kind", "event"])
        for run, ev in events.items():
            for t, leg, event in ev:
                writer.writerow([run, repr(float(t)), leg, legs[leg].kind, event])
