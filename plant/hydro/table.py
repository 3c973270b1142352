"""Steady-flow tables of lift, drag and pitching moment, the input of :mod:`plant.hydro.fit`.

Table format
------------
A CSV file read by :func:`plant.tables.read_table` (see :mod:`plant.tables`):

* UTF-8; lines starting with ``#`` are comments, before the header or between rows; blank lines are
  skipped.
* The first other line is the header. It must name the columns ``V``, ``alpha``, ``delta``, ``L``,
  ``D`` and ``M`` in any order (case-insensitive); other columns are allowed and ignored.
* A header name may carry a unit in brackets or parentheses, ``alpha [rad]`` or ``L (N)``. A column
  without one is in its SI unit (:data:`COLUMN_UNITS`); another unit is converted when
  :data:`plant.tables.UNITS` knows it (``alpha [deg]``, ``V [km/h]``, ``M [kN m]``) and refused otherwise.
* Every row has one cell per header name; every cell of the six columns is a finite number; ``V``
  must be > 0 and ``|alpha|``, ``|delta|`` at most pi/2 rad (larger angles mean a column in degrees
  whose header does not say so).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from plant.errors import DataError
from plant.hydro import FORCES
from plant.tables import Column, read_table, write_columns_csv

COLUMN_UNITS: dict[str, str] = {"V": "m/s", "alpha": "rad", "delta": "rad", "L": "N", "D": "N", "M": "N m"}
"""The columns of a table, in the order of :class:`HydroTable`'s arrays, and their SI units."""

COLUMNS: tuple[str, ...] = tuple(COLUMN_UNITS)
"""Required columns of a table, in the order of :class:`HydroTable`'s arrays."""

FORCE_UNITS: dict[str, str] = {force: COLUMN_UNITS[force] for force in FORCES}
"""SI unit of each force column (``"L"``, ``"D"``, ``"M"``)."""

MAX_SPEED = 100.0
"""Largest speed (m/s) a table may hold: beyond any vehicle of this kind (and V^2 stays far from overflow)."""
MAX_FORCE = 1e9
"""Largest |L|, |D| (N) or |M| (N m) a table may hold."""

MAX_ANGLE = math.pi / 2
"""Largest |alpha| or |delta| (rad) a table may hold; larger values mean the column is in degrees."""


@dataclass(frozen=True, eq=False)
class HydroTable:
    """A steady-flow table of lift, drag and moment.

    Attributes
    ----------
    V, alpha, delta : ndarray, shape (n,)
        Speed (m/s, > 0), angle of attack (rad) and elevator angle (rad, positive trailing edge down).
    L, D, M : ndarray, shape (n,)
        Lift (N), drag (N) and pitching moment (N m).
    source : str
        Where the table came from (a file path or ``"<arrays>"``), quoted in messages.
    lines : ndarray of int, shape (n,)
        Line number of each row in the source file (1-based), or the row number (1-based) for
        arrays.

    Build one with :func:`read_hydro_table` or :meth:`from_arrays`, which check the values.
    """

    V: np.ndarray
    alpha: np.ndarray
    delta: np.ndarray
    L: np.ndarray
    D: np.ndarray
    M: np.ndarray
    source: str = "<arrays>"
    lines: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.lines is None:
            object.__setattr__(self, "lines", np.arange(1, np.size(self.V) + 1))

    @classmethod
    def from_arrays(cls, V: Any, alpha: Any, delta: Any, L: Any, D: Any, M: Any,
                    source: str = "<arrays>") -> HydroTable:
        """Build a table from six equally long 1-D arrays (SI units), checking them as a file is.

        Raises
        ------
        DataError
            If the arrays differ in length or are not 1-D, or a value is non-finite, an angle
            exceeds :data:`MAX_ANGLE` or a speed is not positive.
        """
        arrays = {}
        for name, value in zip(COLUMNS, (V, alpha, delta, L, D, M)):
            arr = np.asarray(value, dtype=float)
            if arr.ndim != 1:
                raise DataError(f"{source}: column '{name}' must be 1-D, got shape {arr.shape}")
            arrays[name] = arr
        n = arrays["V"].size
        for name, arr in arrays.items():
            if arr.size != n:
                raise DataError(f"{source}: column '{name}' has {arr.size} values, expected {n} (as V)")
        for name, arr in arrays.items():
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise DataError(f"{source}: row {bad[0] + 1}, column '{name}': "
                                f"value {float(arr[bad[0]])!r} is not finite")
        table = cls(**arrays, source=source)
        table._check_ranges("row")
        return table

    def __len__(self) -> int:
        return int(self.V.size)

    def _check_ranges(self, where: str) -> None:
        lines = np.asarray(self.lines)
        def too_large(limit: float) -> Callable[[np.ndarray], np.ndarray]:
            return lambda v: np.abs(v) > limit

        def force_text(f: str) -> Callable[[float], str]:
            return lambda v: f"|{f}| = {abs(v)!r} {FORCE_UNITS[f]} exceeds {MAX_FORCE:g} {FORCE_UNITS[f]}"

        def angle_text(a: str) -> Callable[[float], str]:
            return lambda v: (f"|{a}| = {abs(v)!r} exceeds pi/2 rad; the table must be in rad, not degrees, "
                              f"unless its header says so ('{a} [deg]')")

        rules: list[tuple[str, Callable[[np.ndarray], np.ndarray], Callable[[float], str]]] = [
            ("V", lambda v: v <= 0.0, lambda v: f"speed must be > 0 m/s, got {v!r}"),
            ("V", lambda v: v > MAX_SPEED, lambda v: f"speed must be at most {MAX_SPEED:g} m/s, got {v!r}")]
        rules += [(f, too_large(MAX_FORCE), force_text(f)) for f in ("L", "D", "M")]
        rules += [(a, too_large(MAX_ANGLE), angle_text(a)) for a in ("alpha", "delta")]
        for name, broken, says in rules:
            values = getattr(self, name)
            bad = np.flatnonzero(broken(values))
            if bad.size:
                raise DataError(f"{self.source}: {where} {lines[bad[0]]}, column '{name}': "
                                f"{says(float(values[bad[0]]))}")

    def to_csv(self, path: str | Path, comment: str = "") -> Path:
        """Write the table as CSV with an SI-unit header (``V [m/s]``, ``alpha [rad]``, ...).

        Written by :func:`plant.tables.write_columns_csv`, so :func:`read_hydro_table` reads it back
        exactly.

        Parameters
        ----------
        path : str or Path
            Output file; missing directories are created.
        comment : str
            Text written first as ``#`` comment lines (one per line of the text).

        Returns
        -------
        Path
            The file written.
        """
        return write_columns_csv(path, list(COLUMN_UNITS.items()), lambda name: getattr(self, name),
                                 comment=comment)


def read_hydro_table(path: str | Path) -> HydroTable:
    """Read a steady-flow table of lift, drag and moment from a CSV file.

    The format is described in the module docstring: a header naming ``V, alpha, delta, L, D, M``
    (optionally with unit suffixes, converted to SI), ``#`` comment lines allowed.

    Parameters
    ----------
    path : str or Path
        The CSV file.

    Returns
    -------
    HydroTable
        The six columns as arrays of shape (n,), SI units, with the file line of each row.

    Raises
    ------
    DataError
        If the file is missing, unreadable or empty, the header lacks a column or gives a unit that
        cannot be converted, a row has a different number of cells than the header, a cell is not a
        finite number, an angle is beyond pi/2 rad or a speed is not > 0. The message names the
        file, the line and the column.
    """
    table = read_table(path, [Column(name, unit) for name, unit in COLUMN_UNITS.items()], extra_columns=True)
    hydro = HydroTable(V=table["V"], alpha=table["alpha"], delta=table["delta"], L=table["L"], D=table["D"],
                       M=table["M"], source=table.source, lines=table.lines)
    hydro._check_ranges("line")
    return hydro
