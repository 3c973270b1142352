"""Entry point of the ``htauv`` command.

Each sub-command lives in its own module under :mod:`htauv_cli` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a callable
``func(args) -> int``. Every failure -- a bad flag, file or request, a file-system error, a
library's error, an unexpected internal error -- prints one line to stderr
(:mod:`htauv_cli.boundary`); bad input exits with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from htauv_cli.boundary import run_guarded

COMMAND_MODULES = (
    "htauv_cli.cmd_trim",
    "htauv_cli.cmd_simulate",
    "htauv_cli.cmd_fit_hydro",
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


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    command = " ".join(str(v) for v in (args.command, getattr(args, "fmu_command", None)) if v)
    return run_guarded(command, lambda: args.func(args), debug=args.debug, verbose=args.verbose)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
