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


class _EarlySignals:
    """The handler of the stop signals before and after :mod:`plant.interrupts`' own: while armed (the
    toolkit's imports, about 0.5 s) it records the first signal, which stops the command once the imports
    are done; once disarmed (the process is ending) it does nothing.

    It never raises: raised inside an import, the exception can surface as another one (numpy's C core
    turns it into an ``ImportError`` about ``datetime``), which would end the command with a traceback.
    """

    def __init__(self) -> None:
        self.armed = True
        self.signum: int | None = None

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        if self.armed and self.signum is None:
            self.signum = signum


def _stopped_line(signum: int) -> str:
    """The one line of a command stopped before it started (no toolkit module needed)."""
    how = "interrupted" if signum == signal.SIGINT else f"terminated ({signal.Signals(signum).name})"
    return f"htauv: {how}; nothing was written"


def _run(argv: Sequence[str] | None, early: _EarlySignals) -> int:
    """The toolkit's imports, the parser and the command, with the stop signals held throughout but
    inside the command itself (:func:`htauv_cli.boundary.run_guarded` releases them there)."""
    from htauv_cli.boundary import run_guarded
    from plant import interrupts

    with interrupts.held(), interrupts.stop_signals():
        early.armed = False  # plant.interrupts' handlers are set: they record what comes from here on
        try:
            args = build_parser().parse_args(argv)
        except SystemExit:  # --help or a bad flag: a signal that came meanwhile stops the command instead
            if (early.signum or interrupts.pending()) is None:
                raise
            args = argparse.Namespace()
        signum = early.signum or interrupts.pending()
        if signum is not None:
            print(_stopped_line(signum), file=sys.stderr)
            return 128 + signum
        command = " ".join(str(v) for v in (args.command, getattr(args, "action", None)) if v)
        return run_guarded(command, lambda: args.func(args), debug=args.debug, verbose=args.verbose)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``htauv`` with ``argv``; return the exit status.

    From the first line to the end, a stop signal gives one line and the status 130 or 143: one that
    comes during the imports or the parsing is recorded and stops the command before it starts, one that
    comes during the command stops it where it lands (:func:`htauv_cli.boundary.run_guarded`), one that
    comes after the command decided its status is ignored.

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
    except KeyboardInterrupt as exc:  # not raised while the signals are held: the guard of last resort
        signum = getattr(exc, "signum", None) or early.signum or signal.SIGINT
        print(_stopped_line(signum), file=sys.stderr)
        status = 128 + signum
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
