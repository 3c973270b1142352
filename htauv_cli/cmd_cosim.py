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

from htauv_cli.common import (add_out_flag, add_params_flag, load_model, out_dir, positive_float, positive_int,
                              progress_bar)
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
    p.add_argument("--seed", type=int, default=0, help="measurement-noise seed, the same for both runs (default 0)")
    p.add_argument("--no-noise", action="store_true", help="run without measurement noise")
    p.add_argument("--qp-tol", type=positive_float, metavar="EPS",
                   help="OSQP eps_abs and eps_rel of the MPC in both runs (default from the settings); the "
                        "runs cannot agree more closely than the QP is solved, e.g. 1e-8 for a tight comparison")
    p.add_argument("--reference", choices=("rk4", "cvodes"), default="rk4",
                   help="integrator of the CasADi reference plant: 'rk4' with the FMU's own fixed step "
                        "(isolates the FMU; the default) or 'cvodes' (variable step, tight tolerance)")
    add_out_flag(p, "out/cosim")
    p.set_defaults(func=run)


def _switch_times(t: np.ndarray, phase: np.ndarray) -> list[float]:
    return [float(v) for v in t[1:][phase[1:] != phase[:-1]]]


def run(args: argparse.Namespace) -> int:
    from controller.closed_loop import MissionResult, run_mission
    from controller.mission_report import summary_table, write_mission_outputs
    from controller.mpc import LOG_COLUMNS, MpcController
    from controller.settings import load_settings

    from fmu.cosim import FMUPlant, compare, cosimulate

    if not Path(args.fmu).is_file():
        raise FMUError(f"FMU file '{args.fmu}' does not exist")
    model = load_model(args)
    with FMUPlant(args.fmu, instance_name="check") as probe:
        fmu_step = probe.fixed_step_size
        missing = [n for n in model.state_names + model.input_names + model.output_names
                   if n not in probe.state_names + probe.input_names + probe.output_names]
    if missing:
        raise FMUError(f"the FMU '{args.fmu}' does not match the '{model.params.name}' model: it lacks "
                       f"{', '.join(missing)}")
    mpc = {} if args.qp_tol is None else {"osqp": {"eps_abs": args.qp_tol, "eps_rel": args.qp_tol}}
    settings = load_settings(args.settings, mission={} if args.cycles is None else {"cycles": args.cycles}, mpc=mpc)
    out = out_dir(args)
    e = settings.estimator
    std = None if args.no_noise else [e.std_z, e.std_theta, e.std_q, e.std_d_p, e.std_delta]

    ctrl = MpcController(model, settings)
    cos = cosimulate(args.fmu, ctrl, t_end=settings.mission.max_duration, x0=ctrl.mission.initial_state(),
                     noise_std=std, seed=args.seed, progress=progress_bar("MPC vs FMU   "))
    cos.meta["log_units"] = dict(LOG_COLUMNS)
    fmu_run = MissionResult(name="MPC vs FMU", model=model, t=cos.t,
                            x=np.column_stack([cos[n] for n in model.state_names]), u=cos.u,
                            y=np.column_stack([cos[n] for n in model.output_names]), log=cos.log,
                            sample_time=cos.sample_time, depth_envelope=ctrl.mission.depth_envelope,
                            wall_time=cos.wall_time, completed=cos.completed)
    rk4_step = fmu_step if args.reference == "rk4" else None
    if args.reference == "rk4" and fmu_step is None:
        raise FMUError(f"the FMU '{args.fmu}' declares no fixed internal step; use --reference cvodes")
    reference = run_mission(MpcController(model, settings), noise=not args.no_noise, seed=args.seed,
                            rk4_step=rk4_step, progress=progress_bar("MPC vs CasADi"))
    reference.name = "MPC vs CasADi"

    diff = compare(cos, reference, COMPARED)
    lo, hi = model.input_bounds
    input_rel = {n: diff[n] / float(hi[i] - lo[i]) for i, n in enumerate(model.input_names)}
    switches = {"fmu": _switch_times(cos.t, cos.log["phase"]), "casadi": _switch_times(reference.t,
                                                                                       reference.log["phase"])}
    report = {"max_difference": {n: diff[n] for n in COMPARED},
              "max_difference_of_input_range": input_rel,
              "phase_switch_times": switches,
              "steps": {"fmu": int(cos.t.size), "casadi": int(reference.t.size)},
              "sample_time": cos.sample_time}
    title = f"{model.params.name}: {ctrl.mission.describe()}; plant FMU {Path(args.fmu).name} vs CasADi"
    paths = write_mission_outputs([fmu_run, reference], out, title)
    (out / "difference.json").write_text(json.dumps(report, indent=2) + "\n", "utf-8")
    lines = ["", "| difference FMU - CasADi | largest absolute | of the range |", "|---|---|---|"]
    for name in COMPARED:
        unit = model.outputs[model.output_index(name)].unit if name in model.output_names else \
            model.inputs[model.input_index(name)].unit
        lines.append(f"| {name} [{unit}] | {diff[name]:.3e} | {diff[name + '_rel']:.2e} |")
    same = switches["fmu"] == switches["casadi"]
    lines.append(f"\nphase switches at {', '.join(f'{v:g}' for v in switches['fmu'])} s (FMU) and "
                 f"{', '.join(f'{v:g}' for v in switches['casadi'])} s (CasADi): "
                 f"{'the same' if same else 'different'}")
    with paths["summary"].open("a", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
    print(title)
    print(summary_table([fmu_run, reference]))
    print("\n".join(lines))
    worst = max(input_rel.values())
    print(f"largest input difference: {worst:.2e} of the input range; wrote {out}/mission.png, "
          f"{out}/summary.md, {out}/difference.json and one CSV per run")
    return 0 if math.isfinite(worst) else 1
