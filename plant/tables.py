"""CSV tables: one reader of named columns with units and one writer, for every table of the toolkit.

A table file, as :func:`read_table` reads it and :func:`write_columns_csv` writes it:

* UTF-8 text, with or without a byte-order mark; LF or CRLF line endings. Other encodings, binary
  content and NUL bytes are refused.
* Blank lines (also rows whose cells are all empty) and lines starting with ``#`` (comments) are
  skipped, before the header or between rows.
* The first other line is the header. Its names are matched to the expected columns without regard
  to case (``alpha``, ``ALPHA`` and ``Alpha`` are the same column), so no two expected columns may
  differ in case only. A name may carry a unit in brackets or parentheses, ``alpha [rad]`` or
  ``L (N)``; a name without one is taken as SI. A unit other than the column's SI unit is converted
  when :data:`UNITS` knows it (``alpha [deg]`` is read in degrees and returned in rad) and refused
  otherwise.
* A line is one row of comma-separated cells. A cell may be quoted to hold commas (not line breaks),
  and a quote must close right before the next comma or the end of the line.
* Every data row has one cell per header name, and every cell of an expected column is a finite
  number.

Messages name the file, the line (1-based, as an editor counts) and the column.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from plant.errors import DataError, ParameterError
from plant.files import atomic_file


def _unit_table() -> dict[str, tuple[str, float]]:
    units: dict[str, tuple[str, float]] = {
        # other spellings of SI units
        "m s^-1": ("m/s", 1.0), "m s-1": ("m/s", 1.0), "m*s^-1": ("m/s", 1.0),
        "rad s^-1": ("rad/s", 1.0), "rad s-1": ("rad/s", 1.0),
        "kg s^-1": ("kg/s", 1.0), "kg s-1": ("kg/s", 1.0),
        "-": ("", 1.0), "1": ("", 1.0),
        # other units, converted by a factor
        "deg": ("rad", math.pi / 180.0), "°": ("rad", math.pi / 180.0),
        "deg/s": ("rad/s", math.pi / 180.0), "°/s": ("rad/s", math.pi / 180.0),
        "mm": ("m", 1e-3), "cm": ("m", 1e-2), "km": ("m", 1e3),
        "mm/s": ("m/s", 1e-3), "cm/s": ("m/s", 1e-2), "km/h": ("m/s", 1.0 / 3.6),
        "ms": ("s", 1e-3), "min": ("s", 60.0), "h": ("s", 3600.0),
        "g/s": ("kg/s", 1e-3),
        "kN": ("N", 1e3),
        "kPa": ("Pa", 1e3), "bar": ("Pa", 1e5), "dbar": ("Pa", 1e4),
    }
    for prefix, factor in (("", 1.0), ("k", 1e3)):
        for sep in (" ", "*", ".", "", "·"):
            if prefix or sep != " ":  # "N m" is the SI spelling itself
                units[f"{prefix}N{sep}m"] = ("N m", factor)
    return units


UNITS: Mapping[str, tuple[str, float]] = MappingProxyType(_unit_table())
"""Units a header may name besides a column's SI unit: ``{unit: (SI unit, factor)}``, SI value = factor *
value. Units are case-sensitive (``mm`` is not ``Mm``); runs of spaces count as one. ``""`` is the SI
unit of a dimensionless column."""


@dataclass(frozen=True)
class Column:
    """An expected column of a table.

    Attributes
    ----------
    name : str
        Its name in the header (matched without regard to case).
    unit : str
        Its SI unit (``""`` if dimensionless); values are returned in this unit.
    required : bool
        Whether a table without the column is refused.
    """

    name: str
    unit: str = ""
    required: bool = True


@dataclass(frozen=True, eq=False)
class Table:
    """The expected columns of a table file, in SI units.

    Attributes
    ----------
    source : str
        The file, as quoted in messages.
    columns : dict of str to ndarray
        Each expected column found in the header (by its :attr:`Column.name`), shape (n,), SI units.
    lines : ndarray of int, shape (n,)
        The line of each data row in the file (1-based).
    """

    source: str
    columns: dict[str, np.ndarray]
    lines: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: object) -> bool:
        return name in self.columns

    def __len__(self) -> int:
        return int(self.lines.size)


_UNIT_SUFFIX = re.compile(r"^(?P<name>[^\[\(]*?)\s*(?:\[(?P<b>[^\]]*)\]|\((?P<p>[^\)]*)\))\s*$")
_MAX_QUOTED = 40
"""Longest cell text quoted in a message (a longer one is cut)."""


def _split_header(cell: str) -> tuple[str, str | None]:
    """``"alpha [rad]" -> ("alpha", "rad")``, ``"L (N)" -> ("L", "N")``; ``"V"`` and ``"V []"`` -> ``("V", None)``."""
    text = cell.strip()
    match = _UNIT_SUFFIX.match(text)
    if match is None:
        return text, None
    unit = match.group("b") if match.group("b") is not None else match.group("p")
    return match.group("name").strip(), " ".join(unit.split()) or None


def _quoted(text: str) -> str:
    return repr(text if len(text) <= _MAX_QUOTED else text[:_MAX_QUOTED] + "...")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _unit_factor(column: Column, unit: str | None, cell: str, source: str, line: int) -> float:
    """The factor from the header's unit to the column's SI unit, or a DataError naming both."""
    if unit is None or unit == column.unit:
        return 1.0
    si, factor = UNITS.get(unit, (None, 0.0))
    if si == column.unit:
        return factor
    si_text = f"SI unit '{column.unit}'" if column.unit else "SI unit '' (dimensionless)"
    others = [u for u, (target, _) in UNITS.items() if target == column.unit]
    alternatives = f" or one of: {', '.join(others)}" if others else ""
    raise DataError(f"{source}: line {line}: column {cell.strip()!r} has unit '{unit}'; it cannot be converted "
                    f"to the {si_text} of column '{column.name}': write '{column.name} [{column.unit or '-'}]'"
                    f"{alternatives}")


def _decode(data: bytes, source: str) -> str:
    """The text of a UTF-8 file (a byte-order mark dropped), or a DataError saying why it is not one."""
    for bom, name in ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
                      (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16")):
        if data.startswith(bom):
            raise DataError(f"{source}: cannot read table: the file is {name} text; save it as UTF-8")
    nul = data.find(b"\x00")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise DataError(f"{source}: cannot read table: line {line} holds a NUL byte; expected UTF-8 text, "
                        f"not binary data")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise DataError(f"{source}: cannot read table: line {line} is not UTF-8 text (byte "
                        f"0x{data[exc.start]:02x}); save the file as UTF-8") from None


def _rows(text: str, source: str) -> Iterator[tuple[int, list[str]]]:
    """``(line number, cells)`` of every line that is neither blank nor a comment."""
    for number, line in enumerate(text.split("\n"), start=1):
        line = line.removesuffix("\r")
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if "\r" in line:
            raise DataError(f"{source}: line {number}: carriage return inside a line; expected LF or CRLF "
                            f"line endings")
        try:
            cells = next(csv.reader([line], strict=True))
        except csv.Error as exc:
            raise DataError(f"{source}: line {number}: not valid CSV ({exc})") from None
        if any(cell.strip() for cell in cells):
            yield number, cells


def _header(cells: Sequence[str], columns: Sequence[Column], extra_columns: bool, source: str,
            line: int) -> dict[str, tuple[int, float]]:
    """``{column name: (index in the row, unit factor)}`` of the expected columns the header names."""
    lookup = {c.name.lower(): c for c in columns}
    names = ", ".join(c.name if c.required else f"{c.name} (optional)" for c in columns)
    found: dict[str, tuple[int, float]] = {}
    unknown: list[str] = []
    for i, cell in enumerate(cells):
        name, unit = _split_header(cell)
        column = lookup.get(name.lower())
        if column is None:
            unknown.append(name)
            continue
        if column.name in found:
            raise DataError(f"{source}: line {line}: column '{column.name}' appears twice in the header")
        found[column.name] = (i, _unit_factor(column, unit, cell, source, line))
    missing = [c.name for c in columns if c.required and c.name not in found]
    if missing and all(_is_number(cell) for cell in cells):
        raise DataError(f"{source}: line {line}: no header; the first line that is not a comment must name "
                        f"the columns {names}, found numbers")
    if missing:
        text = ", ".join(_quoted(c.strip()) for c in cells)
        raise DataError(f"{source}: line {line}: header lacks column(s) {', '.join(missing)}; expected {names}, "
                        f"found {text}")
    if unknown and not extra_columns:
        raise DataError(f"{source}: line {line}: the header must name only the columns {names}; "
                        f"unknown {unknown!r}")
    return found


def _value(cells: Sequence[str], index: int, factor: float, name: str, source: str, line: int) -> float:
    text = cells[index].strip()
    if not text:
        raise DataError(f"{source}: line {line}, column '{name}': empty cell")
    try:
        value = float(text)
    except ValueError:
        raise DataError(f"{source}: line {line}, column '{name}': expected a number, got {_quoted(text)}") from None
    if factor != 1.0:
        value *= factor
    if not math.isfinite(value):
        raise DataError(f"{source}: line {line}, column '{name}': value {_quoted(text)} is not finite")
    return value


MAX_TABLE_BYTES = 256 * 1024 * 1024
"""Largest table file read (bytes)."""
MAX_TABLE_ROWS = 1_000_000
"""Most data rows of a table."""


def read_table(path: str | Path, columns: Sequence[Column], *, extra_columns: bool = False,
               what: str = "file") -> Table:
    """Read the expected columns of a CSV table (format in the module docstring), in SI units.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    columns : sequence of Column
        The expected columns; their order is the order of :attr:`Table.columns`.
    extra_columns : bool
        Whether the header may name other columns (ignored) besides the expected ones. Refuse them
        where a misspelt name must not be silently ignored.
    what : str
        What the file is, in the messages "no such ..." and "empty ..." (``"file"``, ``"input table"``).

    Returns
    -------
    Table
        The expected columns found, converted to their SI units, and the line of each row.

    Raises
    ------
    DataError
        If the file is missing, unreadable, not UTF-8 text or empty; the header lacks a required
        column, names one twice, names an unknown one (unless ``extra_columns``) or gives a unit that
        cannot be converted; a row has a different number of cells than the header, or a cell of an
        expected column is empty, not a number or not finite. The message names the file, the line and
        the column.
    ParameterError
        If two expected columns have names that differ in case only.
    """
    by_case = [c.name.lower() for c in columns]
    if len(set(by_case)) != len(by_case):
        raise ParameterError(f"The 'columns' argument must have names that differ other than in case. "
                             f"Got {', '.join(c.name for c in columns)} instead.")
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise DataError(f"{source}: no such {what}")
    try:
        size = path.stat().st_size
        if size > MAX_TABLE_BYTES:
            raise DataError(f"{source}: the table has {size} bytes; at most {MAX_TABLE_BYTES} are read")
        data = path.read_bytes()
    except OSError as exc:
        raise DataError(f"{source}: cannot read table: {exc.strerror}") from None

    wanted: list[tuple[str, int, float]] | None = None  # (name, index in the row, unit factor)
    width = 0
    values: list[list[float]] = []
    lines: list[int] = []
    for line, cells in _rows(_decode(data, source), source):
        if wanted is None:
            found = _header(cells, columns, extra_columns, source, line)
            wanted = [(c.name, *found[c.name]) for c in columns if c.name in found]
            width = len(cells)
            continue
        if len(cells) != width:
            raise DataError(f"{source}: line {line}: {len(cells)} cells, expected {width} (as the header)")
        values.append([_value(cells, i, factor, name, source, line) for name, i, factor in wanted])
        lines.append(line)
        if len(values) > MAX_TABLE_ROWS:
            raise DataError(f"{source}: line {line}: more than {MAX_TABLE_ROWS} data rows")

    if wanted is None:
        names = ", ".join(c.name for c in columns)
        raise DataError(f"{source}: empty {what}; expected a header {names} and data rows")
    if not values:
        raise DataError(f"{source}: header but no data rows")
    array = np.array(values, dtype=float)
    return Table(source=source, columns={name: array[:, j] for j, (name, _, _) in enumerate(wanted)},
                 lines=np.array(lines, dtype=int))


def write_columns_csv(path: str | Path, columns: Sequence[tuple[str, str]],
                      get: Callable[[str], np.ndarray], comment: str = "") -> Path:
    """Write columns as a CSV table that :func:`read_table` reads back exactly.

    Parameters
    ----------
    path : str or Path
        Output file; missing directories are created. It is written beside the destination and
        renamed into place, so an error leaves no half-written file.
    columns : sequence of (str, str)
        ``(name, SI unit)`` of each column, in file order; the header reads ``name [unit]``
        (``name [-]`` if the unit is ``""``).
    get : callable
        ``get(name)`` -> the column's values, shape (n,), written with ``repr(float)`` (full precision).
    comment : str
        Text written first as ``#`` comment lines, one per line of the text.

    Returns
    -------
    Path
        The file written (UTF-8, LF line endings).
    """
    path = Path(path)
    data = np.column_stack([np.asarray(get(name), dtype=float) for name, _ in columns])
    with atomic_file(path, "w", newline="", encoding="utf-8") as fh:
        for line in comment.splitlines():
            fh.write(f"# {line}".rstrip() + "\n")
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow([f"{n} [{u or '-'}]" for n, u in columns])
        writer.writerows([[repr(float(v)) for v in row] for row in data])
    return path
