"""``htauv demo``: the elevator-effect study (equal net buoyancy, elevator 0 vs deflected)."""

from __future__ import annotations

import argparse
import csv
import math

from htauv_cli.common import add_out_flag, add_params_flag, load_model, output_folder, positive_float, print_json
from plant.elevator_study import DEFAULT_DEFLECTIONS_DEG, format_table, plot_study, run_study, summary_rows
from plant.errors import ParameterError
from plant.simulate import MAX_SAMPLES

STUDY_SAMPLE_TIME = 1.0
"""Output sample time (s) of the study's runs."""


def _tag(climb: bool, elevator_deg: float) -> str:
    return f"{'climb' if climb else 'dive'}_{abs(elevator_deg):.0f}deg"


def run(args: argparse.Namespace) -> int:
    model = load_model(args)
    deflections = [0.0, *args.deflections]
    samples = math.floor(args.duration / STUDY_SAMPLE_TIME) + 1
    if samples > MAX_SAMPLES:
        raise ParameterError(f"--duration {args.duration:g} s gives {samples:.3g} samples per run at "
                             f"{STUDY_SAMPLE_TIME:g} s; at most {MAX_SAMPLES} are allowed")
    tags = [_tag(False, d) for d in deflections]
    if len(set(tags)) < len(tags):
        raise ParameterError(f"--deflections must be distinct whole degrees besides 0 (each run writes "
                             f"elevator_effect_<phase>_<deg>deg.csv). Got {args.deflections!r} instead.")
    names = ["elevator_effect.csv", "elevator_effect.png"]
    names += [f"elevator_effect_{_tag(climb, d)}.csv" for climb in (False, True) for d in deflections]
    out = output_folder(args, names)
    runs = run_study(model, piston=args.piston, deflections_deg=deflections, duration=args.duration,
                     dt=STUDY_SAMPLE_TIME, from_rest=args.from_rest)
    rows = summary_rows(runs)
    with out:
        with out.path("elevator_effect.csv").open("w", newline="", encoding="utf-8") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
            writer.writeheader()
            writer.writerows(rows)
        for run_ in runs:
            run_.result.to_csv(out.path(f"elevator_effect_{_tag(run_.climb, math.degrees(run_.elevator))}.csv"))
        plot_study(runs, out.path("elevator_effect.png"))
    if args.json:
        print_json(rows)
    else:
        start = ("from rest, the piston driven to" if args.from_rest else "from the zero-elevator glide, piston")
        print(f"Elevator effect at equal net buoyancy ({start} d_p = +-{args.piston} m), "
              f"values after {args.duration:g} s:")
        print(format_table(runs))
        worst = max(runs, key=lambda r: r.result.fitted_range.time_outside)
        print(f"longest excursion ({'climb' if worst.climb else 'dive'}, elevator "
              f"{math.degrees(worst.elevator) + 0.0:.0f} deg): {worst.result.fitted_range.describe()}")
        print(f"wrote {out.final('elevator_effect.png')} and CSV files to {out.destination}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("demo", help="the elevator-effect study (dive and climb)",
                            description="Run the elevator-effect study: at the same net buoyancy, elevator at 0 "
                                        "and deflected (positive diving, negative surfacing); prints the final "
                                        "values and writes CSV and a figure.")
    add_params_flag(parser)
    parser.add_argument("--piston", type=positive_float, default=0.05, metavar="M",
                        help="piston displacement magnitude in m (default 0.05)")
    parser.add_argument("--deflections", type=positive_float, nargs="+", default=list(DEFAULT_DEFLECTIONS_DEG[1:]),
                        metavar="DEG", help="elevator magnitudes in degrees besides 0 (default 5 10 15)")
    parser.add_argument("--duration", type=positive_float, default=300.0, metavar="S",
                        help="length of each run in s (default 300)")
    parser.add_argument("--from-rest", action="store_true",
                        help="the paper's set-up: start suspended at rest with neutral buoyancy and drive the "
                             "piston at its speed limit to --piston (default: released from the zero-elevator "
                             "steady glide at --piston)")
    parser.add_argument("--json", action="store_true", help="print the final values as JSON (SI units)")
    add_out_flag(parser)
    parser.set_defaults(func=run)
