"""Piecewise-constant input tables read from CSV.

A table is read by :func:`plant.tables.read_table` (UTF-8, ``#`` comments, header names matched
without regard to case, units converted to SI; see :mod:`plant.tables`). Its header names ``t`` and
one column per model input (names as in :attr:`GliderModel.input_names`), each optionally followed by
a unit, e.g. ``delta_cmd [rad]`` or ``delta_cmd [deg]``; a column without a unit is in SI units.
Each row's inputs hold from its time until the next row's. Extra columns are an error, so a misspelt
input name cannot be silently ignored. The thrust command (:data:`OPTIONAL_INPUTS`) may be left out:
the thrusters are then off (0 N), so a glide's table serves the hybrid vehicle unchanged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from plant.errors import DataError
from plant.model import GliderModel
from plant.signals import THRUST_INPUT
from plant.tables import Column, read_table

OPTIONAL_INPUTS = {THRUST_INPUT.name: 0.0}
"""Inputs a table may leave out, and their value then (SI units)."""


def _columns(model: GliderModel) -> tuple[Column, ...]:
    """The columns of an input table of ``model``: ``t`` (s), then its inputs in their SI units."""
    return (Column("t", "s"), *(Column(s.name, s.unit, required=s.name not in OPTIONAL_INPUTS)
                                for s in model.inputs))


def read_input_table(path: str | Path, model: GliderModel) -> tuple[np.ndarray, np.ndarray]:
    """Read an input table.

    Returns
    -------
    t : numpy.ndarray, shape (n,)
        Switching times (s), strictly increasing.
    u : numpy.ndarray, shape (n, nu)
        Inputs from ``t[k]`` on, in the model's input order, SI units.

    Raises
    ------
    DataError
        Naming the file, line and column of what is wrong.
    """
    table = read_table(path, _columns(model), what="input table")
    t = table["t"]
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise DataError(f"{table.source}: column 't' must be strictly increasing; line {table.lines[k + 1]} has "
                        f"t = {float(t[k + 1])!r} after t = {float(t[k])!r}")
    return t, np.column_stack([table[name] if name in table else np.full(t.size, OPTIONAL_INPUTS[name])
                               for name in model.input_names])


def sample_input_table(t_table: np.ndarray, u_table: np.ndarray, t_grid: np.ndarray) -> np.ndarray:
    """The table's inputs held at each grid time (zero-order hold), shape (len(t_grid), nu).

    Before the first switching time the first row applies.
    """
    idx = np.searchsorted(t_table, t_grid, side="right") - 1
    return u_table[np.clip(idx, 0, len(t_table) - 1)]
