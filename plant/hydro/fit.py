"""Least-squares fit of the hydrodynamic coefficients (seed eqs 56-58) from a steady-flow table.

The seed obtains its K coefficients by fitting CFD results (lift, drag and
pitching moment at a grid of speeds, angles of attack and elevator angles) by
least squares. This module does the same from a CSV table::

    table = read_hydro_table("cfd.csv")
    fit = fit_hydro(table)
    print(fit.to_toml())
    plot_fit(fit, table, "hydro_fit.png")

Table format
------------
* Lines starting with ``#`` are comments; they may precede the header or sit between rows. Blank
  lines are skipped.
* The first other line is the header. It must name the columns ``V``, ``alpha``, ``delta``, ``L``,
  ``D`` and ``M`` in any order (case-insensitive); other columns are allowed and ignored.
* A header name may carry a unit suffix in brackets or parentheses, ``alpha [rad]`` or ``L (N)``.
  The suffix is checked, not converted: every column must be in SI units (see :data:`COLUMN_UNITS`),
  and a table in degrees is refused rather than silently misread.
* Every cell of the six columns must be a finite number; ``V`` must be > 0.

Model
-----
Each force is linear in its three coefficients, so each is a separate ordinary least-squares
problem on the table rows (``|delta|`` in the drag, as in :mod:`plant.hydro`)::

    L = KL0 V^2 + KL alpha V^2 + KL_delta delta V^2
    D = KD0 V^2 + KD alpha^2 V^2 + KD_delta |delta| V^2
    M = KM0 V^2 + KM alpha V^2 + KM_delta delta V^2

The regressor of each coefficient is not written out here: it is the model of
:func:`plant.hydro.lift_drag_moment` evaluated with that coefficient set to one
and all others to zero, so the fit can never drift from the model it feeds.
The seed fits in two stages (the body terms at delta = 0, then the elevator
terms at fixed V and alpha); here the three coefficients of a force are fitted
jointly on every row, which uses all the data and yields standard errors.

By default the forces are fitted as they are (``weighting="force"``). With ``weighting="coefficient"`` each row
is divided by ``V^2`` first (a fit of the force coefficients), which suits
tables whose error is a fraction of the force: see :func:`fit_hydro`.

The pitch-damping coefficient ``Kq`` multiplies the pitch rate, which is zero in
a steady-flow table; it cannot be fitted here and keeps the value of the
parameter set.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np
import scipy.linalg

from plant.errors import DataError, ParameterError
from plant.hydro import COEFFICIENTS, lift_drag_moment
from plant.params import Elevator, Hydrodynamics, Params, replace_params

COLUMNS: tuple[str, ...] = ("V", "alpha", "delta", "L", "D", "M")
"""Required columns of a table, in the order of :class:`HydroTable`'s arrays."""

COLUMN_UNITS: dict[str, tuple[str, ...]] = {
    "V": ("m/s", "m s^-1", "m s-1", "m*s^-1"),
    "alpha": ("rad",),
    "delta": ("rad",),
    "L": ("N",),
    "D": ("N",),
    "M": ("N m", "N*m", "N.m", "Nm", "N·m"),
}
"""Unit suffixes accepted in a header, per column (the first is the canonical spelling)."""

FORCE_COEFFICIENTS: dict[str, tuple[str, ...]] = {
    "L": ("KL0", "KL", "KL_delta"),
    "D": ("KD0", "KD", "KD_delta"),
    "M": ("KM0", "KM", "KM_delta"),
}
"""The coefficients fitted from each force column."""

FITTED: tuple[str, ...] = tuple(name for names in FORCE_COEFFICIENTS.values() for name in names)
"""All fitted coefficients (every one of :data:`plant.hydro.COEFFICIENTS` except ``Kq``)."""

WEIGHTINGS: tuple[str, ...] = ("force", "coefficient")
"""Accepted values of :func:`fit_hydro`'s ``weighting``."""

FORCE_UNITS: dict[str, str] = {"L": "N", "D": "N", "M": "N m"}

MAX_ANGLE = math.pi / 2
"""Largest |alpha| or |delta| (rad) a table may hold; larger values mean the column is in degrees."""

_RANK_TOL = 1e-9
"""A regressor whose (normalised) distance to the span of the others is below this cannot be
identified."""

_FORCE_INDEX = {"L": 0, "D": 1, "M": 2}
_FORCE_NAMES = {"L": "lift", "D": "drag", "M": "pitching moment"}


def _coefficient_units() -> dict[str, str]:
    units = {}
    for cls in (Hydrodynamics, Elevator):
        for f in dataclasses.fields(cls):
            if f.name in FITTED:
                units[f.name] = f.metadata["unit"]
    return units


COEFFICIENT_UNITS: dict[str, str] = _coefficient_units()
"""SI unit of each fitted coefficient, taken from the parameter dataclasses."""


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
    lines: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        if self.lines is None:
            object.__setattr__(self, "lines", np.arange(1, np.size(self.V) + 1))

    @classmethod
    def from_arrays(cls, V: Any, alpha: Any, delta: Any, L: Any, D: Any, M: Any,
                    source: str = "<arrays>") -> "HydroTable":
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
        bad = np.flatnonzero(self.V <= 0.0)
        if bad.size:
            raise DataError(f"{self.source}: {where} {self.lines[bad[0]]}, column 'V': speed must be "
                            f"> 0 m/s, got {float(self.V[bad[0]])!r}")
        for name in ("alpha", "delta"):
            values = getattr(self, name)
            bad = np.flatnonzero(np.abs(values) > MAX_ANGLE)
            if bad.size:
                raise DataError(f"{self.source}: {where} {self.lines[bad[0]]}, column '{name}': "
                                f"|{name}| = {float(abs(values[bad[0]]))!r} exceeds pi/2 rad; the table must "
                                f"be in rad, not degrees")

    def to_csv(self, path: Union[str, Path], comment: str = "") -> Path:
        """Write the table as CSV with an SI-unit header (``V [m/s]``, ``alpha [rad]``, ...).

        Parameters
        ----------
        path : str or Path
            Output file; its directory must exist.
        comment : str
            Text written first as ``#`` comment lines (one per line of the text).

        Returns
        -------
        Path
            The file written.
        """
        path = Path(path)
        with path.open("w", newline="", encoding="utf-8") as fh:
            for line in comment.splitlines():
                fh.write(f"# {line}".rstrip() + "\n")
            writer = csv.writer(fh, lineterminator="\n")
            writer.writerow([f"{name} [{COLUMN_UNITS[name][0]}]" for name in COLUMNS])
            for row in zip(*(getattr(self, name) for name in COLUMNS)):
                writer.writerow([repr(float(value)) for value in row])
        return path


_UNIT_SUFFIX = re.compile(r"^(?P<name>[^\[\(]*?)\s*(?:\[(?P<b>[^\]]*)\]|\((?P<p>[^\)]*)\))\s*$")


def _split_header(cell: str) -> tuple[str, Optional[str]]:
    """``"alpha [rad]" -> ("alpha", "rad")``; ``"V" -> ("V", None)``."""
    text = cell.strip()
    match = _UNIT_SUFFIX.match(text)
    if match is None:
        return text, None
    unit = match.group("b") if match.group("b") is not None else match.group("p")
    return match.group("name").strip(), " ".join(unit.split())


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _parse_header(cells: Sequence[str], source: str, line: int) -> dict[str, int]:
    """Map each required column to its index in the row, checking names and units."""
    index: dict[str, int] = {}
    lookup = {name.lower(): name for name in COLUMNS}
    for i, cell in enumerate(cells):
        name, unit = _split_header(cell)
        column = lookup.get(name.lower())
        if column is None:
            continue
        if column in index:
            raise DataError(f"{source}: line {line}: column '{column}' appears twice in the header")
        if unit is not None and unit not in COLUMN_UNITS[column]:
            raise DataError(f"{source}: line {line}: column '{cell.strip()}' has unit '{unit}'; "
                            f"the table must be in SI units: '{column} [{COLUMN_UNITS[column][0]}]'")
        index[column] = i
    missing = [name for name in COLUMNS if name not in index]
    if missing and all(_is_number(cell) for cell in cells):
        raise DataError(f"{source}: line {line}: no header; the first line that is not a comment must "
                        f"name the columns V, alpha, delta, L, D, M (SI units), found numbers")
    if missing:
        found = ", ".join(repr(c.strip()) for c in cells) or "nothing"
        raise DataError(f"{source}: line {line}: header lacks column(s) {', '.join(missing)}; "
                        f"expected V, alpha, delta, L, D, M (SI units), found {found}")
    return index


def _parse_cell(text: str, column: str, source: str, line: int) -> float:
    stripped = text.strip()
    if not stripped:
        raise DataError(f"{source}: line {line}, column '{column}': empty cell")
    try:
        value = float(stripped)
    except ValueError:
        raise DataError(f"{source}: line {line}, column '{column}': expected a number, "
                        f"got {stripped!r}") from None
    if not math.isfinite(value):
        raise DataError(f"{source}: line {line}, column '{column}': value {stripped!r} is not finite")
    return value


def read_hydro_table(path: Union[str, Path]) -> HydroTable:
    """Read a steady-flow table of lift, drag and moment from a CSV file.

    The format is described in the module docstring: a header naming ``V, alpha, delta, L, D, M``
    (optionally with SI unit suffixes), SI values, ``#`` comment lines allowed.

    Parameters
    ----------
    path : str or Path
        The CSV file.

    Returns
    -------
    HydroTable
        The six columns as arrays of shape (n,), with the file line of each row.

    Raises
    ------
    DataError
        If the file is missing, unreadable or empty, the header lacks a column, a row has too few
        cells, a cell is not a finite number, an angle is beyond pi/2 rad or a speed is not > 0.
        The message names the file, the line and the column.
    """
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise DataError(f"{source}: no such file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"{source}: cannot read table: {exc}") from None

    index: Optional[dict[str, int]] = None
    values: list[list[float]] = []
    lines: list[int] = []
    for line_no, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = next(csv.reader([line]))
        if index is None:
            index = _parse_header(cells, source, line_no)
            continue
        needed = max(index.values()) + 1
        if len(cells) < needed:
            raise DataError(f"{source}: line {line_no}: {len(cells)} cells, expected at least {needed} "
                            f"(as the header)")
        values.append([_parse_cell(cells[index[name]], name, source, line_no) for name in COLUMNS])
        lines.append(line_no)

    if index is None:
        raise DataError(f"{source}: empty file; expected a header V, alpha, delta, L, D, M and data rows")
    if not values:
        raise DataError(f"{source}: header but no data rows")
    data = np.array(values, dtype=float)
    table = HydroTable(*(data[:, j] for j in range(len(COLUMNS))), source=source,
                       lines=np.array(lines, dtype=int))
    table._check_ranges("line")
    return table


@dataclass(frozen=True)
class HydroFit:
    """Result of :func:`fit_hydro`.

    Attributes
    ----------
    coefficients : dict of str to float
        The fitted coefficients (:data:`FITTED`), SI units (:data:`COEFFICIENT_UNITS`).
    std_errors : dict of str to float
        One-sigma standard error of each coefficient (same units), from the residual variance
        ``RSS / (n - 3)`` of its force and the covariance ``(X^T X)^-1`` of the regressors.
    r2 : dict of str to float
        Coefficient of determination of ``"L"``, ``"D"`` and ``"M"``, ``1 - RSS/TSS`` with TSS about
        the mean (NaN if the column is constant).
    rms : dict of str to float
        Root-mean-square residual of each force (N, N, N m).
    n_rows : int
        Number of table rows fitted.
    source : str
        Where the table came from.
    weighting : str
        The ``weighting`` passed to :func:`fit_hydro`.
    """

    coefficients: dict[str, float]
    std_errors: dict[str, float]
    r2: dict[str, float]
    rms: dict[str, float]
    n_rows: int
    source: str = "<arrays>"
    weighting: str = "force"

    def predict(self, V: Any, alpha: Any, delta: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Lift (N), drag (N) and moment (N m) of the fitted model at V (m/s), alpha, delta (rad).

        Inputs broadcast against each other; the outputs have the broadcast shape.
        """
        V, alpha, delta = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (V, alpha, delta)))
        k = {name: 0.0 for name in COEFFICIENTS} | self.coefficients
        L, D, M = lift_drag_moment(V, alpha, delta, k)
        return np.asarray(L), np.asarray(D), np.asarray(M)

    def as_dict(self) -> dict[str, Any]:
        """Plain-data form (JSON-ready; non-finite numbers become None), SI units."""
        def clean(d: Mapping[str, float]) -> dict[str, Optional[float]]:
            return {k: (float(v) if math.isfinite(v) else None) for k, v in d.items()}

        return {
            "source": self.source,
            "n_rows": self.n_rows,
            "weighting": self.weighting,
            "coefficients": clean(self.coefficients),
            "std_errors": clean(self.std_errors),
            "units": {name: COEFFICIENT_UNITS[name] for name in FITTED},
            "r2": clean(self.r2),
            "rms": clean(self.rms),
            "rms_units": dict(FORCE_UNITS),
        }

    def to_toml(self) -> str:
        """A TOML fragment with the fitted coefficients in the layout of the parameter files.

        ``[hydrodynamics]`` holds KL0 KL KD0 KD KM0 KM and ``[elevator]`` holds KL_delta KD_delta
        KM_delta; each value is followed by its unit and standard error as a comment. ``Kq`` is
        left out (a steady table cannot identify it), as are the elevator's servo limits: merge the
        fragment into a complete parameter file.
        """
        def fmt(value: float) -> str:
            # six significant digits, but always a TOML float ("300.0", not the integer "300")
            return repr(float(f"{value:.6g}"))

        def line(name: str) -> str:
            value = fmt(self.coefficients[name])
            return (f"{name:<8} = {value:<10}  # {COEFFICIENT_UNITS[name]}, "
                    f"standard error {self.std_errors[name]:.3g}")

        quality = ", ".join(f"{f} {self.r2[f]:.5f}" for f in ("L", "D", "M"))
        rms = ", ".join(f"{f} {self.rms[f]:.3g} {FORCE_UNITS[f]}" for f in ("L", "D", "M"))
        out = [
            f"# Hydrodynamic coefficients (seed eqs 56-58) fitted by least squares to {self.source},",
            f"# {self.n_rows} rows, weighting '{self.weighting}'. R^2: {quality}.",
            f"# Residual RMS: {rms}.",
            "# A fragment: merge it into a complete parameter file.",
            "",
            "[hydrodynamics]",
            *(line(name) for name in FORCE_COEFFICIENTS["L"][:2] + FORCE_COEFFICIENTS["D"][:2]
              + FORCE_COEFFICIENTS["M"][:2]),
            "# Kq (pitch damping) is not fitted: a steady-flow table has no pitch rate, so keep",
            "# the parameter set's value or identify it from a dynamic test.",
            "",
            "[elevator]",
            *(line(name) for name in ("KL_delta", "KD_delta", "KM_delta")),
            "",
        ]
        return "\n".join(out)

    def apply_to(self, params: Params) -> Params:
        """A copy of an HTAUV parameter set with the fitted coefficients (``Kq`` kept).

        Raises
        ------
        ParameterError
            If a fitted value is outside the parameter's allowed range (for example a negative
            lift slope), or the parameter set has no elevator.
        """
        hydro = {name: self.coefficients[name] for name in ("KL0", "KL", "KD0", "KD", "KM0", "KM")}
        elev = {name: self.coefficients[name] for name in ("KL_delta", "KD_delta", "KM_delta")}
        return replace_params(params, hydrodynamics=hydro, elevator=elev)


def _regressors(table: HydroTable) -> dict[str, np.ndarray]:
    """Regressor column of each fitted coefficient, shape (n,), from the model itself."""
    columns = {}
    for force, names in FORCE_COEFFICIENTS.items():
        for name in names:
            unit = {k: 0.0 for k in COEFFICIENTS}
            unit[name] = 1.0
            out = lift_drag_moment(table.V, table.alpha, table.delta, unit)
            columns[name] = np.asarray(out[_FORCE_INDEX[force]], dtype=float)
    return columns


def _unidentifiable(X: np.ndarray, names: Sequence[str]) -> list[str]:
    """Names of the columns of X (shape (n, p)) that lie (nearly) in the span of the others."""
    norms = np.linalg.norm(X, axis=0)
    bad = [name for name, norm in zip(names, norms) if norm == 0.0]
    if bad:
        return bad
    Xn = X / norms
    for j, name in enumerate(names):
        others = np.delete(Xn, j, axis=1)
        coef, *_ = scipy.linalg.lstsq(others, Xn[:, j])
        if np.linalg.norm(Xn[:, j] - others @ coef) < _RANK_TOL:
            bad.append(name)
    return bad


def _identifiability_error(table: HydroTable, bad: Sequence[str]) -> DataError:
    """A DataError saying which coefficients cannot be identified and, where it can tell, why."""
    reasons = []
    if np.all(table.delta == 0.0):
        reasons.append("the table has no elevator deflection (delta = 0 in every row)")
    elif np.unique(table.delta).size == 1:
        reasons.append(f"delta takes the single value {float(table.delta[0])!r} rad")
    elif np.unique(np.abs(table.delta)).size == 1:
        reasons.append(f"|delta| takes the single value {float(abs(table.delta[0]))!r} rad")
    if np.all(table.alpha == 0.0):
        reasons.append("the table has no angle of attack (alpha = 0 in every row)")
    elif np.unique(table.alpha).size == 1:
        reasons.append(f"alpha takes the single value {float(table.alpha[0])!r} rad")
    elif np.unique(np.abs(table.alpha)).size == 1:
        reasons.append(f"alpha^2 takes the single value {float(table.alpha[0] ** 2)!r} rad^2")
    why = "; ".join(reasons) if reasons else "their regressors are linearly dependent on this grid"
    return DataError(f"{table.source}: cannot identify {', '.join(bad)}: {why}. "
                     f"Vary V, alpha and delta (both signs or several magnitudes) across the rows")


def fit_hydro(table: HydroTable, weighting: str = "force") -> HydroFit:
    """Fit the coefficients of seed eqs 56-58 to a steady-flow table by linear least squares.

    Parameters
    ----------
    table : HydroTable
        At least 4 rows (3 coefficients per force plus one degree of freedom for the residual
        variance), with enough variation in alpha and delta to separate the coefficients.
    weighting : {"force", "coefficient"}
        ``"force"`` (default): minimise the squared residuals of L, D, M themselves (N, N m), right
        when the table's error has the same size at every speed. ``"coefficient"``: minimise the
        residuals of ``L/V^2, D/V^2, M/V^2``, right when the error is proportional to the force
        (typical of CFD), where the ``"force"`` fit lets the fastest rows dominate and its standard
        errors come out too small. Standard errors assume equal error variance in the chosen
        form; R^2 and the RMS are reported on the forces in both cases.

    Returns
    -------
    HydroFit
        Coefficients (SI), their standard errors, R^2 and residual RMS per force.

    Raises
    ------
    DataError
        If the table has too few rows, or a coefficient cannot be identified from it (for
        example, no elevator deflection: KL_delta, KD_delta and KM_delta are unidentifiable).
    ParameterError
        If ``weighting`` is not one of :data:`WEIGHTINGS`.
    """
    if weighting not in WEIGHTINGS:
        raise ParameterError(f"The 'weighting' parameter must be one of {', '.join(WEIGHTINGS)}. "
                             f"Got {weighting!r} instead.")
    n = len(table)
    p = len(FORCE_COEFFICIENTS["L"])
    if n < p + 1:
        raise DataError(f"{table.source}: {n} data row(s); at least {p + 1} are needed to fit {p} "
                        f"coefficients per force and estimate their standard errors")
    columns = _regressors(table)
    bad = []
    for names in FORCE_COEFFICIENTS.values():
        bad += _unidentifiable(np.column_stack([columns[name] for name in names]), names)
    if bad:
        raise _identifiability_error(table, bad)

    coefficients: dict[str, float] = {}
    std_errors: dict[str, float] = {}
    r2: dict[str, float] = {}
    rms: dict[str, float] = {}
    for force, names in FORCE_COEFFICIENTS.items():
        X = np.column_stack([columns[name] for name in names])
        y = getattr(table, force)
        scale = 1.0 / table.V ** 2 if weighting == "coefficient" else np.ones(n)
        Xw, yw = X * scale[:, None], y * scale
        beta, *_ = scipy.linalg.lstsq(Xw, yw)
        resid_w = yw - Xw @ beta
        Xw_pinv = scipy.linalg.pinv(Xw)
        cov = float(resid_w @ resid_w) / (n - p) * (Xw_pinv @ Xw_pinv.T)
        resid = y - X @ beta
        rss = float(resid @ resid)
        tss = float(np.sum((y - y.mean()) ** 2))
        for name, value, var in zip(names, beta, np.diag(cov)):
            coefficients[name] = float(value)
            std_errors[name] = float(math.sqrt(max(var, 0.0)))
        r2[force] = 1.0 - rss / tss if tss > 0.0 else math.nan
        rms[force] = math.sqrt(rss / n)
    ordered = {name: coefficients[name] for name in COEFFICIENTS if name in coefficients}
    return HydroFit(coefficients=ordered, std_errors={name: std_errors[name] for name in ordered},
                    r2=r2, rms=rms, n_rows=n, source=table.source, weighting=weighting)


def plot_fit(fit: HydroFit, table: HydroTable, path: Union[str, Path, None] = None,
             speed: Optional[float] = None) -> Any:
    """Plot the table against the fitted model: L, D and M vs alpha, one curve per delta.

    Parameters
    ----------
    fit : HydroFit
    table : HydroTable
    path : str or Path, optional
        If given, the figure is saved there (PNG, 120 dpi).
    speed : float, optional
        Speed (m/s) of the rows shown; default the table speed closest to 1 m/s.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels; markers are table rows, lines the fitted model; angles in degrees.
    """
    # The object-oriented API leaves pyplot and the user's backend alone.
    from matplotlib.figure import Figure

    speeds = np.unique(table.V)
    target = 1.0 if speed is None else speed
    V = float(speeds[np.argmin(np.abs(speeds - target))])
    rows = np.isclose(table.V, V)
    deltas = np.unique(table.delta[rows])
    alpha_line = np.linspace(table.alpha[rows].min(), table.alpha[rows].max(), 100)

    fig = Figure(figsize=(12, 4), layout="constrained")
    axes = fig.subplots(1, 3)
    colors = [f"C{i % 10}" for i in range(deltas.size)]
    for ax, force in zip(axes, ("L", "D", "M")):
        values = getattr(table, force)
        for delta, color in zip(deltas, colors):
            sel = rows & (table.delta == delta)
            fitted = fit.predict(V, alpha_line, delta)[_FORCE_INDEX[force]]
            ax.plot(np.degrees(table.alpha[sel]), values[sel], "o", ms=3.5, color=color)
            ax.plot(np.degrees(alpha_line), fitted, "-", lw=1.2, color=color,
                    label=f"delta = {np.degrees(delta):.0f} deg")
        ax.set_xlabel("angle of attack alpha [deg]")
        ax.set_ylabel(f"{_FORCE_NAMES[force]} {force} [{FORCE_UNITS[force]}]")
        ax.set_title(f"{force}: R^2 = {fit.r2[force]:.4f}")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(f"Fitted model (lines) vs table (markers) at V = {V:g} m/s: {Path(fit.source).name}",
                 fontsize=10)
    if path is not None:
        fig.savefig(Path(path), dpi=120)
    return fig
