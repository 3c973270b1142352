"""Entry point of the ``htauv`` command.

Each sub-command lives in its own module under :mod:`htauv_cli` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a callable
``func(args) -> int``. Every failure -- a bad flag, file or request, a file-system error, a
library's error, an unexpected internal error -- prints one line to stderr
(:mod:`htauv_cli.boundary`); bad input exits with status 2. SIGINT (Ctrl-C) and SIGTERM stop a
command from its first line on: one line, exit status 130 or 143.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence
from types import FrameType

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

COMMAND_MODULES = (
    "htauv_cli.cmd_trim",
    "htauv_cli.cmd_simulate",
    "htauv_cli.cmd_fit_hydro",
    "htauv_cli.cmd_calibrate",
    "htauv_cli.cmd_params",
    "htauv_cli.cmd_demo",
    "htauv_cli.cmd_analyze",
    "htauv_cli.cmd_mpc",
    "htauv_cli.cmd_mission",
    "htauv_cli.cmd_fmu",
    "htauv_cli.cmd_cosim",
    "htauv_cli.cmd_campaign",
)
"""Sub-command modules, in the order ``htauv --help`` lists them."""


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, without the usage block."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _add_global_flags(parser: argparse.ArgumentParser, default: object) -> None:
    """``--debug`` and ``--verbose``, accepted before or after the sub-command."""
    parser.add_argument("--debug", action="store_true", default=default,
                        help="show the traceback of an unexpected error")
    parser.add_argument("--verbose", action="store_true", default=default,
                        help="show what the libraries print (CasADi, OSQP, FMPy, the C compiler) and warnings")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="htauv", description="Pitch-control toolkit of the hybrid twin AUV. "
                                                     "Angles on the command line are in degrees; "
                                                     "all files and --json output use SI units.")
    _add_global_flags(parser, False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    for command in _commands(parser):
        _add_global_flags(command, argparse.SUPPRESS)
    return parser


def _commands(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """Every sub-command parser below ``parser``, nested ones (``fmu build``) included."""
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                out += [child, *_commands(child)]
    return out


class _StoppedEarly(KeyboardInterrupt):
    """SIGINT or SIGTERM while the toolkit is imported, before :mod:`plant.interrupts` handles them."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class _EarlySignals:
    """The handler of the stop signals around :mod:`plant.interrupts`' own: raises while armed (the
    toolkit's imports, about 0.5 s), does nothing once disarmed (the process is ending)."""

    def __init__(self) -> None:
        self.armed = True

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        if self.armed:
            self.armed = False
            raise _StoppedEarly(signum)


def _run(argv: Sequence[str] | None, early: _EarlySignals) -> int:
    from htauv_cli.boundary import interrupted_line, run_guarded, stopped_by
    from plant import interrupts

    with interrupts.stop_signals():
        early.armed = False  # from here on plant.interrupts' handlers are set (and then, again, the early ones)
        try:
            args = build_parser().parse_args(argv)
        except KeyboardInterrupt as exc:
            signum = stopped_by(exc) or signal.SIGINT
            print(interrupted_line("htauv", signum, "nothing was written"), file=sys.stderr)
            return 128 + signum
        command = " ".join(str(v) for v in (args.command, getattr(args, "action", None)) if v)
        return run_guarded(command, lambda: args.func(args), debug=args.debug, verbose=args.verbose)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``htauv`` with ``argv``; return the exit status.

    Without ``argv`` (the ``htauv`` program: the process's own arguments) the stop signals stay ignored
    after the command, while the interpreter shuts down (threads joined, worker processes reaped), so
    that a second Ctrl-C cannot end it with a traceback, and an interrupted command ends the process at
    once; with ``argv`` the previous handlers come back.
    """
    early = _EarlySignals()
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = {s: signal.signal(s, early) for s in STOP_SIGNALS} if in_main_thread else {}
    try:
        status = _run(argv, early)
    except _StoppedEarly as exc:
        how = "interrupted" if exc.signum == signal.SIGINT else f"terminated ({signal.Signals(exc.signum).name})"
        print(f"htauv: {how}; nothing was written", file=sys.stderr)
        status = 128 + exc.signum
    finally:
        early.armed = False
        if argv is not None:
            for s, handler in previous.items():
                signal.signal(s, handler)
    if argv is None and status in (128 + s for s in STOP_SIGNALS):
        # interrupted: the workers are stopped and the files closed; end now rather than through the
        # interpreter's teardown (a second or third signal there would end the process as killed)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
