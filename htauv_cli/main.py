"""Entry point of the ``htauv`` command.

Each sub-command lives in its own module under :mod:`htauv_cli` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a callable
``func(args) -> int``. Errors of the toolkit (:class:`~plant.errors.HtauvError`)
and bad flags print one line to stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from plant.errors import HtauvError

COMMAND_MODULES = (
    "htauv_cli.cmd_trim",
    "htauv_cli.cmd_simulate",
    "htauv_cli.cmd_fit_hydro",
    "htauv_cli.cmd_demo",
    "htauv_cli.cmd_analyze",
    "htauv_cli.cmd_mpc",
    "htauv_cli.cmd_fmu",
    "htauv_cli.cmd_cosim",
)
"""Sub-command modules, in the order ``htauv --help`` lists them."""


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, without the usage block."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="htauv", description="Pitch-control toolkit of the hybrid twin AUV. "
                                                     "Angles on the command line are in degrees; "
                                                     "all files and --json output use SI units.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except HtauvError as exc:
        print(f"htauv {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader (e.g. `| head`) went away: stop quietly, as Unix tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except KeyboardInterrupt:
        print(f"htauv {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
