"""``htauv calibrate``: fit parameters so that the model's steady glides match a flight log's."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

from htauv_cli.common import add_out_flag, add_params_flag, output_folder, positive_float, print_json
from plant.calibration import SegmentRule, calibrate, fit_dynamic, plot_calibration, plot_dynamic, read_log
from plant.errors import ParameterError
from plant.model import GliderModel
from plant.params import load_params, save_params

PARAMS_NAME = "calibrated.toml"
SEGMENTS_NAME = "segments.csv"
SUMMARY_NAME = "calibration.json"
PNG_NAME = "calibration.png"
DYNAMIC_PNG_NAME = "calibration_dynamic.png"
FILES = {"params": PARAMS_NAME, "segments": SEGMENTS_NAME, "summary": SUMMARY_NAME, "figure": PNG_NAME}


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def _names(text: str, flag: str) -> list[str]:
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise ParameterError(f"{flag}: expected comma-separated parameter names 'section.key', got {text!r}")
    return names



def _rule(args: argparse.Namespace) -> SegmentRule:
    return SegmentRule(settle=args.settle, min_duration=args.min_duration, buoyancy_tol=args.buoyancy_tol / 100.0,
                       pitch_tol=math.radians(args.pitch_tol), rate_tol=args.rate_tol, min_rate=args.min_rate,
                       min_depth=args.min_depth)


def _progress() -> tuple[Callable[[int], None] | None, Callable[[], None]]:
    """A count of model evaluations on stderr when it is a terminal, and the function that closes it."""
    if not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(desc="calibrate", unit=" evaluations", file=sys.stderr, leave=False)

    def step(count: int) -> None:
        bar.update(count - bar.n)

    return step, bar.close


def run(args: argparse.Namespace) -> int:
    files = FILES | ({"dynamic_figure": DYNAMIC_PNG_NAME} if args.dynamic else {})
    out = output_folder(args, list(files.values()))
    params = load_params(args.params)
    names = _names(args.fit, "--fit")
    dynamic_names = _names(args.dynamic, "--dynamic") if args.dynamic else []
    rule = _rule(args)
    log = read_log(args.log, GliderModel(params))
    progress, close = _progress()
    try:
        cal = calibrate(log, params, names, rule=rule, progress=progress)
        dyn = fit_dynamic(log, cal.fitted, dynamic_names, rule=rule, progress=progress) if dynamic_names else None
    finally:
        close()
    fitted = cal.fitted if dyn is None else dyn.fitted
    errors = [f"{n} {cal.std_errors[n]:.3g} {cal.units[n]}" for n in cal.names]
    extra = {"log_columns": log.columns} | ({"dynamic": dyn.as_dict()} if dyn is not None else {})
    with out:
        header = (f"'{params.name}' with {', '.join(cal.names)} fitted to the steady segments of {cal.source}"
                  + (f" and {', '.join(dyn.names)} to its transitions" if dyn is not None else "")
                  + " by htauv calibrate\n(standard errors: " + ", ".join(errors)
                  + ("".join(f", {n} {dyn.std_errors[n]:.3g}" for n in dyn.names) if dyn is not None else "") + ").")
        save_params(fitted, out.path(PARAMS_NAME), header=header)
        cal.write_segments_csv(out.path(SEGMENTS_NAME))
        cal.write_json(out.path(SUMMARY_NAME), extra)
        plot_calibration(cal, out.path(PNG_NAME))
        if dyn is not None:
            plot_dynamic(dyn, out.path(DYNAMIC_PNG_NAME))
    paths = {key: str(out.final(name)) for key, name in files.items()}
    if args.json:
        print_json(cal.as_dict() | extra | {"files": paths})
    else:
        print(f"Steady fit of {', '.join(cal.names)} to {args.log} ('{params.name}', {len(log)} rows, "
              f"{log.duration:g} s; columns {', '.join(log.columns)}):")
        print(cal.format_table())
        if dyn is not None:
            print(f"\nDynamic fit of {', '.join(dyn.names)} to the pitch through the transitions:")
            print(dyn.format_table())
        print("wrote " + ", ".join(paths.values()))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("calibrate", help="fit parameters to the steady dives and climbs of a flight log",
                            description="Find the steady dives and climbs of a flight log (CSV with unit headers: "
                                        "'t [s]', 'z [m]' or the gauge pressure 'p [dbar]' (or Pa, kPa, bar), "
                                        "'theta [rad]' or '[deg]', the vehicle's buoyancy state ('d_p [m]' of the "
                                        "htauv, 'm_b [kg]' of the Slocum); optionally 'u_water [m/s]', "
                                        "'rho [kg/m^3]', 'delta [rad]', 'thrust [N]'; other columns are ignored) "
                                        "and fit the --fit parameters by least squares so that the model's steady "
                                        "glides there match their vertical speed, speed through the water and "
                                        "pitch. Prints the fitted values with standard errors and correlations "
                                        f"and writes {', '.join(FILES.values())} to --out.")
    parser.add_argument("log", metavar="LOG.csv", help="the flight log (SI units unless a header names its unit)")
    add_params_flag(parser)
    parser.add_argument("--fit", required=True, metavar="NAMES",
                        help="comma-separated parameters to fit, as the parameter file names them, e.g. "
                             "hydrodynamics.KD0,hydrodynamics.KL,body.displaced_mass")
    parser.add_argument("--dynamic", metavar="NAMES",
                        help="then also fit these parameters (moment and damping coefficients, e.g. "
                             "hydrodynamics.KM,hydrodynamics.Kq) by simulating the transitions between the steady "
                             "segments with the logged actuators and matching the logged pitch; needs every "
                             f"actuator logged; writes {DYNAMIC_PNG_NAME}")
    rule = SegmentRule()
    parser.add_argument("--settle", type=non_negative_float, default=rule.settle, metavar="S",
                        help=f"seconds dropped at the start of each hold of the buoyancy state (default "
                             f"{rule.settle:g})")
    parser.add_argument("--min-duration", type=positive_float, default=rule.min_duration, metavar="S",
                        help=f"shortest steady segment in seconds (default {rule.min_duration:g})")
    parser.add_argument("--buoyancy-tol", type=positive_float, default=100 * rule.buoyancy_tol, metavar="PCT",
                        help="largest change of the buoyancy state within a hold, in percent of its travel "
                             f"(default {100 * rule.buoyancy_tol:g})")
    parser.add_argument("--pitch-tol", type=positive_float, default=math.degrees(rule.pitch_tol), metavar="DEG",
                        help="largest standard deviation of the pitch and elevator over a segment, in degrees "
                             f"(default {math.degrees(rule.pitch_tol):g})")
    parser.add_argument("--rate-tol", type=positive_float, default=rule.rate_tol, metavar="M/S",
                        help="largest difference of the depth rates of a segment's two halves, m/s (default "
                             f"{rule.rate_tol:g})")
    parser.add_argument("--min-rate", type=non_negative_float, default=rule.min_rate, metavar="M/S",
                        help=f"smallest depth rate magnitude of a segment, m/s (default {rule.min_rate:g})")
    parser.add_argument("--min-depth", type=non_negative_float, default=rule.min_depth, metavar="M",
                        help=f"shallowest depth of a segment's samples, m (default {rule.min_depth:g})")
    parser.add_argument("--json", action="store_true",
                        help="print the fitted values, standard errors, correlations and RMS as JSON (SI units)")
    add_out_flag(parser)
    parser.set_defaults(func=run)
