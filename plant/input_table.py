"""Piecewise-constant input tables read from CSV.

A table has a header row with ``t`` and one column per model input (names as
in :attr:`GliderModel.input_names`, optionally followed by a unit in brackets,
e.g. ``delta_cmd [rad]``; values in SI units). Each row's inputs hold from its
time until the next row's. Extra columns are an error, so a misspelt input
name cannot be silently ignored.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Union

import numpy as np

from plant.errors import DataError
from plant.model import GliderModel


def _column_name(header: str) -> str:
    return header.split("[", 1)[0].strip()


def read_input_table(path: Union[str, Path], model: GliderModel) -> tuple[np.ndarray, np.ndarray]:
    """Read an input table.

    Returns
    -------
    t : numpy.ndarray, shape (n,)
        Switching times (s), strictly increasing.
    u : numpy.ndarray, shape (n, nu)
        Inputs from ``t[k]`` on, in the model's input order.

    Raises
    ------
    DataError
        Naming the file, row and column of what is wrong.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such input table")
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    if not rows:
        raise DataError(f"{path}: the input table is empty; expected a header row 't, "
                        f"{', '.join(model.input_names)}'")
    header = [_column_name(h) for h in rows[0]]
    expected = ["t", *model.input_names]
    missing = [c for c in expected if c not in header]
    extra = [c for c in header if c not in expected]
    if missing or extra:
        raise DataError(f"{path}: header must have the columns {', '.join(expected)}; "
                        f"missing {missing or 'none'}, unknown {extra or 'none'}")
    if len(rows) < 2:
        raise DataError(f"{path}: the input table has a header but no data rows")
    order = [header.index(c) for c in expected]
    data = np.empty((len(rows) - 1, len(expected)))
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise DataError(f"{path}: row {i} has {len(row)} cells, expected {len(header)}")
        for j, col in enumerate(order):
            cell = row[col].strip()
            try:
                value = float(cell)
            except ValueError:
                raise DataError(f"{path}: row {i}, column '{expected[j]}': expected a number, got {cell!r}") from None
            if not math.isfinite(value):
                raise DataError(f"{path}: row {i}, column '{expected[j]}': expected a finite number, got {cell!r}")
            data[i - 2, j] = value
    t = data[:, 0]
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise DataError(f"{path}: column 't' must be strictly increasing; row {k + 3} has t = {float(t[k + 1])!r} "
                        f"after t = {float(t[k])!r}")
    return t, data[:, 1:]


def sample_input_table(t_table: np.ndarray, u_table: np.ndarray, t_grid: np.ndarray) -> np.ndarray:
    """The table's inputs held at each grid time (zero-order hold), shape (len(t_grid), nu).

    Before the first switching time the first row applies.
    """
    idx = np.searchsorted(t_table, t_grid, side="right") - 1
    return u_table[np.clip(idx, 0, len(t_table) - 1)]
