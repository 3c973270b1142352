"""Flight logs read from CSV, checked, in SI units.

A log is a table as :func:`plant.tables.read_table` reads it (unit headers converted to SI, ``#`` comments;
other columns a glider logs are ignored). Its columns, by name:

* ``t [s]``: time, strictly increasing;
* ``z [m]`` (depth, positive down) or ``p [Pa]`` (gauge pressure, also ``[dbar]``, ``[bar]``, ``[kPa]``), which
  is turned into depth through the parameter set's water column;
* ``theta [rad]`` (or ``[deg]``): pitch, positive nose-up;
* the vehicle's buoyancy state under its own name and unit (:attr:`plant.model.GliderModel.buoyancy_state`:
  ``d_p [m]`` of the htauv's pistons, ``m_b [kg]`` of the Slocum's ballast);
* optionally ``u_water [m/s]`` (speed through the water, e.g. a DVL's), ``rho [kg/m^3]`` (the density
  measured), and, on a vehicle that has them, ``delta [rad]`` (elevator) and ``thrust [N]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plant import water
from plant.errors import DataError
from plant.model import GliderModel
from plant.tables import Column, read_table

MIN_LOG_ROWS = 10
"""Fewest data rows of a log."""

OPTIONAL_COLUMNS: dict[str, str] = {"u_water": "m/s", "rho": "kg/m^3", "delta": "rad", "thrust": "N"}
"""Columns a log may have beside time, depth, pitch and the buoyancy state, with their SI units."""


@dataclass(frozen=True, eq=False)
class FlightLog:
    """The columns of a flight log, SI units, each shape (n,).

    Attributes
    ----------
    source : str
        The file, as quoted in messages.
    t, z, theta, buoyancy : numpy.ndarray
        Time (s), depth (m, from the pressure if the log gives that), pitch (rad) and the buoyancy state
        (its unit: m of piston travel, kg of ballast).
    buoyancy_state : str
        The name of the buoyancy state.
    optional : dict of str to numpy.ndarray
        The optional columns the log has (:data:`OPTIONAL_COLUMNS`), by name.
    lines : numpy.ndarray of int
        The file line of each row.
    depth_from : str
        ``"z"`` or ``"p"``: which column gave the depth.
    """

    source: str
    t: np.ndarray
    z: np.ndarray
    theta: np.ndarray
    buoyancy: np.ndarray
    buoyancy_state: str
    optional: dict[str, np.ndarray]
    lines: np.ndarray
    depth_from: str = "z"

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def columns(self) -> list[str]:
        """The log's columns that were read (the others a glider logs are ignored), by name."""
        return ["t", self.depth_from, "theta", self.buoyancy_state, *self.optional]

    @property
    def duration(self) -> float:
        """Time from the first to the last row (s)."""
        return float(self.t[-1] - self.t[0])


def log_columns(model: GliderModel) -> tuple[Column, ...]:
    """The columns a log of ``model``'s vehicle may have, in SI units."""
    unit = model.signal(model.buoyancy_state).unit
    optional = [name for name in OPTIONAL_COLUMNS if name not in ("delta", "thrust")]
    if model.has_elevator:
        optional.append("delta")
    if model.has_thruster:
        optional.append("thrust")
    return (Column("t", "s"), Column("z", "m", required=False), Column("p", "Pa", required=False),
            Column("theta", "rad"), Column(model.buoyancy_state, unit),
            *(Column(name, OPTIONAL_COLUMNS[name], required=False) for name in optional))


def depth_from_pressure(p: np.ndarray, model: GliderModel) -> np.ndarray:
    """Depth (m) of gauge pressures ``p`` (Pa) in the parameter set's water column (its inverse, on a grid)."""
    P = dict(zip(model.parameter_names, model.p0))
    rows = len(model.params.environment.density_table)
    env = model.params.environment
    bottom = 1.5 * float(np.max(p)) / (env.rho * env.g) + 10.0
    water.check_water_column(P, rows, bottom, f"the log's pressures (to {float(np.max(p)):.6g} Pa)")
    grid = np.linspace(0.0, bottom, 20001)
    return np.interp(p, np.asarray(water.pressure(grid, P, rows), dtype=float), grid)


def read_log(path: str | Path, model: GliderModel) -> FlightLog:
    """Read and check a flight log (format in the module docstring).

    Parameters
    ----------
    path : str or Path
        The CSV file.
    model : GliderModel
        The vehicle: its buoyancy state names a column, its water column turns pressure into depth.

    Returns
    -------
    FlightLog

    Raises
    ------
    DataError
        Naming the file, the column and what was expected, if a column is missing or has a unit that does
        not convert, a cell is not a finite number, the time does not increase, both or neither of ``z``
        and ``p`` are given, or the log has fewer than :data:`MIN_LOG_ROWS` rows.
    """
    table = read_table(path, log_columns(model), extra_columns=True, what="flight log")
    source = table.source
    if ("z" in table) == ("p" in table):
        found = "both" if "z" in table else "neither"
        raise DataError(f"{source}: a flight log gives its depth as column 'z [m]' or its pressure as column "
                        f"'p [Pa]' (or 'p [dbar]'); expected one of them, got {found}")
    if len(table) < MIN_LOG_ROWS:
        raise DataError(f"{source}: the log is too short: expected at least {MIN_LOG_ROWS} data rows, "
                        f"got {len(table)}")
    t = table["t"]
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise DataError(f"{source}: column 't' must be strictly increasing; line {table.lines[k + 1]} has "
                        f"t = {float(t[k + 1])!r} after t = {float(t[k])!r}")
    if "z" in table:
        z, depth_from = table["z"], "z"
    else:
        if np.any(table["p"] < -1e5):
            k = int(np.argmax(table["p"] < -1e5))
            raise DataError(f"{source}: line {table.lines[k]}, column 'p': expected a gauge pressure (Pa, 0 at "
                            f"the surface), got {float(table['p'][k])!r} Pa")
        z, depth_from = depth_from_pressure(np.maximum(table["p"], 0.0), model), "p"
    optional = {name: table[name] for name in OPTIONAL_COLUMNS if name in table}
    return FlightLog(source=source, t=t, z=z, theta=table["theta"], buoyancy=table[model.buoyancy_state],
                     buoyancy_state=model.buoyancy_state, optional=optional, lines=table.lines,
                     depth_from=depth_from)
