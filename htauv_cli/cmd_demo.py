"""``htauv demo``: the elevator-effect study (equal net buoyancy, elevator 0 vs deflected)."""

from __future__ import annotations

import argparse
import csv
import math

from htauv_cli.common import add_out_flag, add_params_flag, load_model, out_dir, positive_float, print_json
from plant.elevator_study import DEFAULT_DEFLECTIONS_DEG, format_table, plot_study, run_study, summary_rows


def run(args: argparse.Namespace) -> int:
    model = load_model(args)
    runs = run_study(model, piston=args.piston, deflections_deg=[0.0, *args.deflections], duration=args.duration)
    folder = out_dir(args)
    rows = summary_rows(runs)
    with (folder / "elevator_effect.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    for run_ in runs:
        tag = f"{'climb' if run_.climb else 'dive'}_{abs(math.degrees(run_.elevator)):.0f}deg"
        run_.result.to_csv(folder / f"elevator_effect_{tag}.csv")
    plot_study(runs, folder / "elevator_effect.png")
    if args.json:
        print_json(rows)
    else:
        print(f"Elevator effect at equal net buoyancy (piston d_p = +-{args.piston} m), "
              f"values after {args.duration:g} s:")
        print(format_table(runs))
        print(f"wrote {folder / 'elevator_effect.png'} and CSV files to {folder}")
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
    parser.add_argument("--json", action="store_true", help="print the final values as JSON (SI units)")
    add_out_flag(parser)
    parser.set_defaults(func=run)
