"""Helpers shared by the sub-commands: flag types, parameter loading, output directory, JSON."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

from plant.model import GliderModel
from plant.output_folder import OutputFolder
from plant.params import PRESETS, load_params


def finite_float(text: str) -> float:
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}")
    return value


def seed_int(text: str) -> int:
    """argparse type: a random seed, a whole number >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return value


def add_params_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", default="htauv", metavar="NAME|FILE",
                        help=f"parameter set: a preset ({', '.join(PRESETS)}) or a TOML file (default: htauv)")


def add_out_flag(parser: argparse.ArgumentParser, default: str = "out") -> None:
    parser.add_argument("--out", default=default, metavar="DIR",
                        help=f"directory for CSV, PNG and report files (default: {default})")


def load_model(args: argparse.Namespace) -> GliderModel:
    return GliderModel(load_params(args.params))


def output_folder(args: argparse.Namespace, names: Sequence[str] = ()) -> OutputFolder:
    """The ``--out`` folder, checked now (before any work): results are written into a temporary
    folder beside it and moved in at the end of the ``with`` block, or not at all."""
    return OutputFolder(args.out, names, what="--out")


def print_json(data: Any) -> None:
    json.dump(data, sys.stdout, indent=2, sort_keys=False)
    sys.stdout.write("\n")


def progress_bar(label: str) -> Callable[[float], None]:
    """A callable ``progress(fraction)`` drawing a tqdm bar on stderr, only when stderr is a terminal
    (quiet otherwise, so logs and pipes get the results and errors only)."""
    if not sys.stderr.isatty():
        return lambda fraction: None
    from tqdm import tqdm

    bar = tqdm(total=100, desc=label, unit="%", leave=True, file=sys.stderr,
               bar_format="{desc} {bar} {n_fmt}% [{elapsed}<{remaining}]")

    def progress(fraction: float) -> None:
        pct = int(100 * min(max(fraction, 0.0), 1.0))
        if pct > bar.n:
            bar.update(pct - bar.n)
        if pct >= 100:
            bar.close()

    return progress
