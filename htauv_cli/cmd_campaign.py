"""``htauv campaign``: fly a robustness campaign, or replay one of its runs.

``htauv campaign CAMPAIGN.toml --out DIR`` flies every run of the campaign file on the chosen executor
and writes ``DIR/runs/`` (Parquet rows, written as runs finish), ``DIR/summary.md`` and the figures;
``--resume`` flies only the runs ``DIR`` is missing. ``--replay RUN_ID --out DIR2`` flies one run alone
(every controller, or ``--controller``) and writes its full mission outputs.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys

from htauv_cli.boundary import EXIT_FAILED, interrupted_line, one_line, stopped_by
from htauv_cli.common import positive_int, seed_int
from plant.errors import ParameterError


def register(subparsers) -> None:
    p = subparsers.add_parser("campaign", help="fly a robustness campaign (Monte Carlo, sweeps) or replay one run",
                              description=__doc__.splitlines()[0])
    p.add_argument("campaign", metavar="CAMPAIGN.toml", help="the campaign file (SI units; see the README)")
    p.add_argument("--out", default="out/campaign", metavar="DIR",
                   help="campaign folder: runs/ (Parquet rows), summary.md and figures (default: out/campaign)")
    p.add_argument("--executor", choices=("serial", "processes", "dask"),
                   help="where the runs fly: in this process, local worker processes (the default), or Dask "
                        "(a LocalCluster, or the cluster at --scheduler)")
    p.add_argument("--workers", type=positive_int, metavar="N",
                   help="worker processes of the local pool or LocalCluster (default: the machine's cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="address of a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--runs", type=positive_int, metavar="N",
                   help="fly runs 0..N-1 of the same sampling plan instead of the file's number")
    p.add_argument("--resume", action="store_true", help="complete the campaign in --out: fly only its missing runs")
    p.add_argument("--replay", type=seed_int, metavar="RUN_ID",
                   help="fly this run alone and write its full mission outputs into --out")
    p.add_argument("--controller", action="append", metavar="NAME",
                   help="with --replay: replay this controller only (repeatable; default: every controller)")
    p.set_defaults(func=run)


def _check_flags(args: argparse.Namespace) -> None:
    if args.replay is not None:
        for flag, value in (("--resume", args.resume), ("--runs", args.runs), ("--executor", args.executor),
                            ("--workers", args.workers), ("--scheduler", args.scheduler)):
            if value:
                raise ParameterError(f"{flag} does not apply to --replay (a replay flies one run in this process)")
    elif args.controller:
        raise ParameterError("--controller applies to --replay only (a campaign flies every controller)")
    if args.scheduler is not None and args.executor not in (None, "dask"):
        raise ParameterError(f"--scheduler applies to --executor dask. Got --executor {args.executor}.")


def run(args: argparse.Namespace) -> int:
    _check_flags(args)
    import fmu.controller  # noqa: F401 (registers the controller kind 'fmu': a campaign may fly a controller FMU)
    from controller.campaign import load_campaign, replay_run, run_campaign
    from controller.campaign.executors import ExecutorError, check_executor, check_scheduler

    executor = args.executor or ("dask" if args.scheduler else "processes")
    if args.replay is None:
        check_executor(executor, args.workers, args.scheduler)
        if args.scheduler is not None:
            check_scheduler(args.scheduler)  # at once, before the campaign is read and anything is written
    spec = load_campaign(args.campaign)
    if args.replay is not None:
        replay = replay_run(spec, args.replay, args.out, controllers=args.controller)
        errors = []
        for row in replay.rows.to_pylist():
            pitch = (f"pitch RMS {math.degrees(row['pitch_rms']):.3f} deg" if math.isfinite(row["pitch_rms"])
                     else "no pitch set point")
            print(f"run {row['run_id']}, {row['controller']}: {row['status']}; {row['error'] or pitch}")
            if row["status"] == "error":
                errors.append(row)
        print(f"wrote {', '.join(str(p) for p in replay.paths.values())}")
        if errors:
            print(f"htauv campaign: error: run {args.replay} of {', '.join(r['controller'] for r in errors)} raised "
                  f"{one_line(errors[0]['error'])}", file=sys.stderr)
        return EXIT_FAILED if errors else 0

    def note(text: str) -> None:
        print(f"htauv campaign: note: {text}", file=sys.stderr)

    try:
        result = run_campaign(spec, args.out, executor=executor, workers=args.workers, scheduler=args.scheduler,
                              runs=args.runs, resume=args.resume, progress=sys.stderr.isatty(), on_note=note)
    except KeyboardInterrupt as exc:
        # the workers are stopped; an interrupted run is never stored, so --resume flies it again
        signum = stopped_by(exc) or signal.SIGINT
        print(interrupted_line("htauv campaign", signum, f"the finished runs are kept in '{args.out}/runs': "
                                                         "run again with --resume to fly the rest"), file=sys.stderr)
        return 128 + signum
    except ExecutorError as exc:
        print(f"htauv campaign: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_FAILED
    print(f"campaign '{spec.name}': {result.flown} runs flown ({result.executor}), {result.failed} failed; "
          f"{result.rows.num_rows} rows in {result.out / 'runs'}")
    print(f"wrote {result.report}")
    if result.flown and result.failed == result.flown:
        print(f"htauv campaign: error: every run failed ({result.failed} of {result.flown}); see {result.report}",
              file=sys.stderr)
        return EXIT_FAILED
    return 0
