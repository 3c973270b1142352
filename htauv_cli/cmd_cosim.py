"""``htauv cosim``: the MPC against the plant FMU (FMPy master), beside the MPC against the CasADi plant.

Writes into ``--out``: one CSV per run (``mission_mpc_vs_fmu.csv``, ``mission_mpc_vs_casadi.csv``: every
state, input, output and controller-log column per step, SI units), ``mission.png`` (the standard
mission figure of both runs), ``summary.md`` (the summary table of both runs and their differences)
and ``difference.json`` (largest differences of inputs and outputs, phase switch times), and prints
the table and the differences.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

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
from plant.errors import FMUError

COMPARED = ("delta_cmd", "piston_speed_cmd", "z", "theta", "q", "V", "d_p", "delta")
"""Signals whose difference between the two runs is reported."""


def register(subparsers) -> None:
    p = subparsers.add_parser("cosim", help="co-simulate the MPC against the plant FMU with FMPy",
                              description=__doc__.splitlines()[0] + " The FMU must have a Co-Simulation "
                                          "interface (see 'htauv fmu build'); --params names the controller's "
                                          "model and the CasADi plant.")
    p.add_argument("--fmu", required=True, metavar="FILE.fmu", help="the plant FMU (FMI 2.0 or 3.0, CS)")
    add_params_flag(p)
    p.add_argument("--settings", metavar="FILE", help="TOML file overriding the controller settings")
    p.add_argument("--cycles", type=positive_int, help="dive/climb cycles (default from the settings)")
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


def run(args: argparse.Namespace) -> int:
    from controller.closed_loop import run_mission
    from controller.mpc import MpcController
    from controller.settings import load_settings
    from fmu.cosim import FmuPlant

    if not Path(args.fmu).is_file():
        raise FMUError(f"FMU file '{args.fmu}' does not exist")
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
    ctrl = MpcController(model, settings)
    rk4_step = fmu_step if args.reference == "rk4" else None
    if rk4_step is not None and not divides(rk4_step, ctrl.sample_time):
        raise FMUError(f"the FMU's fixed internal step {rk4_step:g} s does not divide the controller's sample "
                       f"time {ctrl.sample_time:g} s ('mpc.sample_time'): the CasADi reference cannot take the "
                       "same steps; rebuild the FMU with a --step-size that divides it, or use --reference cvodes")
    out = output_folder(args, ["mission_mpc_vs_fmu.csv", "mission_mpc_vs_casadi.csv", "mission.png", "summary.md",
                               "difference.json"])
    with out:
        with FmuPlant(args.fmu) as plant:
            fmu_run = run_mission(ctrl, plant=plant, noise=not args.no_noise, seed=args.seed,
                                  progress=progress_bar("MPC vs FMU   "))
        fmu_run.name = "MPC vs FMU"
        reference = run_mission(MpcController(model, settings), noise=not args.no_noise, seed=args.seed,
                                rk4_step=rk4_step, progress=progress_bar("MPC vs CasADi"))
        reference.name = "MPC vs CasADi"
        paths = _write(out.folder, model, ctrl, fmu_run, reference, args)
    print(paths["title"])
    print(paths["table"])
    print(paths["lines"])
    print(f"largest input difference: {paths['worst']:.2e} of the input range; wrote {out.final('mission.png')}, "
          f"{out.final('summary.md')}, {out.final('difference.json')} and one CSV per run")
    return 0 if math.isfinite(paths["worst"]) else 1


def _write(folder: Path, model, ctrl, fmu_run, reference, args: argparse.Namespace) -> dict:
    """The two runs' outputs and their difference into ``folder``; the texts to print."""
    from controller.closed_loop import compare
    from controller.mission_report import summary_table, write_mission_outputs

    diff = compare(fmu_run, reference, COMPARED)
    input_rel = {a.input: diff[a.input] / (a.high - a.low) for a in model.actuators}
    switches = {"fmu": _switch_times(fmu_run.t, fmu_run.log["phase"]),
                "casadi": _switch_times(reference.t, reference.log["phase"])}
    report = {"max_difference": {n: diff[n] for n in COMPARED},
              "max_difference_of_input_range": input_rel,
              "phase_switch_times": switches,
              "steps": {"fmu": int(fmu_run.t.size), "casadi": int(reference.t.size)},
              "sample_time": fmu_run.sample_time}
    title = f"{model.params.name}: {ctrl.mission.describe()}; plant FMU {Path(args.fmu).name} vs CasADi"
    paths = write_mission_outputs([fmu_run, reference], folder, title)
    (folder / "difference.json").write_text(json.dumps(report, indent=2) + "\n", "utf-8")
    lines = ["", "| difference FMU - CasADi | largest absolute | of the range |", "|---|---|---|"]
    for name in COMPARED:
        unit = model.signal(name).unit
        lines.append(f"| {name} [{unit}] | {diff[name]:.3e} | {diff[name + '_rel']:.2e} |")
    same = switches["fmu"] == switches["casadi"]
    lines.append(f"\nphase switches at {', '.join(f'{v:g}' for v in switches['fmu'])} s (FMU) and "
                 f"{', '.join(f'{v:g}' for v in switches['casadi'])} s (CasADi): "
                 f"{'the same' if same else 'different'}")
    with paths["summary"].open("a", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
    return {"title": title, "table": summary_table([fmu_run, reference]), "lines": "\n".join(lines),
            "worst": max(input_rel.values())}
