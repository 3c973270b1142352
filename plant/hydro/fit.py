"""Least-squares fit of the hydrodynamic coefficients (seed eqs 56-58) from a steady-flow table.

The seed obtains its K coefficients by fitting CFD results (lift, drag and
pitching moment at a grid of speeds, angles of attack and elevator angles) by
least squares. This module does the same from a CSV table (format in
:mod:`plant.hydro.table`)::

    table = read_hydro_table("cfd.csv")
    fit = fit_hydro(table)
    print(fit.to_toml())
    plot_fit(fit, table, "hydro_fit.png")

Model
-----
Each force is linear in its three coefficients, so each is a separate ordinary least-squares
problem on the table rows (``|delta|`` in the drag, as in :mod:`plant.hydro`)::

    L = KL0 V^2 + KL alpha V^2 + KL_delta delta V^2
    D = KD0 V^2 + KD alpha^2 V^2 + KD_delta |delta| V^2
    M = KM0 V^2 + KM alpha V^2 + KM_delta delta V^2

Which coefficients are fitted, and from which force, is the parameter metadata's
(:data:`plant.hydro.FORCE_COEFFICIENTS`). The regressor of each coefficient is not written out here:
it is the model of :func:`plant.hydro.lift_drag_moment` evaluated with that coefficient set to one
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

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from plant.errors import DataError, ParameterError
from plant.hydro import COEFFICIENT_UNITS, COEFFICIENTS, FORCE_COEFFICIENTS, FORCES, lift_drag_moment
from plant.hydro.plot import plot_fit
from plant.hydro.table import COLUMN_UNITS, COLUMNS, FORCE_UNITS, MAX_ANGLE, HydroTable, read_hydro_table
from plant.params import ROLE_COEFFICIENT, Params, replace_params, section_classes

__all__ = ["COEFFICIENT_UNITS", "COLUMNS", "COLUMN_UNITS", "FITTED", "FORCE_COEFFICIENTS", "FORCE_UNITS",
           "MAX_ANGLE", "TOML_KIND", "WEIGHTINGS", "HydroFit", "HydroTable", "fit_hydro", "plot_fit",
           "read_hydro_table"]

FITTED: tuple[str, ...] = tuple(name for names in FORCE_COEFFICIENTS.values() for name in names)
"""All fitted coefficients, force by force (the coefficients of :data:`plant.hydro.COEFFICIENTS` whose
metadata says ``fitted``)."""

WEIGHTINGS: tuple[str, ...] = ("force", "coefficient")
"""Accepted values of :func:`fit_hydro`'s ``weighting``."""

TOML_KIND = "htauv"
"""The vehicle kind whose parameter-file layout :meth:`HydroFit.to_toml` follows."""

_RANK_TOL = 1e-9
"""A regressor whose (normalised) distance to the span of the others is below this cannot be
identified."""


def _coefficient_sections(kind: str) -> dict[str, tuple[dataclasses.Field, ...]]:
    """The coefficient fields of each section of a kind's parameter set, in file order, from the metadata.

    Sections without coefficients are left out.
    """
    sections = {}
    for section, cls in section_classes(kind).items():
        fields = tuple(f for f in dataclasses.fields(cls) if f.metadata["role"] == ROLE_COEFFICIENT)
        if fields:
            sections[section] = fields
    return sections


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
        def clean(d: Mapping[str, float]) -> dict[str, float | None]:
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

        quality = ", ".join(f"{f} {self.r2[f]:.5f}" for f in FORCES)
        rms = ", ".join(f"{f} {self.rms[f]:.3g} {FORCE_UNITS[f]}" for f in FORCES)
        out = [
            f"# Hydrodynamic coefficients (seed eqs 56-58) fitted by least squares to {self.source},",
            f"# {self.n_rows} rows, weighting '{self.weighting}'. R^2: {quality}.",
            f"# Residual RMS: {rms}.",
            "# A fragment: merge it into a complete parameter file.",
            "",
        ]
        for section, fields in _coefficient_sections(TOML_KIND).items():
            out.append(f"[{section}]")
            out += [line(f.name) for f in fields if f.metadata["fitted"]]
            for f in fields:
                if not f.metadata["fitted"]:
                    # the coefficients a steady table cannot identify are the pitch-rate terms
                    label = f.metadata["doc"].partition(" (")[0]
                    out += [f"# {f.name} ({label}) is not fitted: a steady-flow table has no pitch rate, so keep",
                            "# the parameter set's value or identify it from a dynamic test."]
            out.append("")
        return "\n".join(out)

    def apply_to(self, params: Params) -> Params:
        """A copy of an HTAUV parameter set with the fitted coefficients (``Kq`` kept).

        Raises
        ------
        ParameterError
            If a fitted value is outside the parameter's allowed range (for example a negative
            lift slope), or the parameter set has no parameter for a fitted coefficient (a kind
            without an elevator). Each coefficient's section is the one whose dataclass holds it.
        """
        changes = {section: {f.name: self.coefficients[f.name] for f in fields if f.name in self.coefficients}
                   for section, fields in _coefficient_sections(params.kind).items()}
        placed = {name for values in changes.values() for name in values}
        missing = [name for name in self.coefficients if name not in placed]
        if missing:
            raise ParameterError(f"The parameter set '{params.name}' (kind '{params.kind}') has no parameter "
                                 f"{', '.join(missing)}; the fitted coefficients need a kind "
                                 f"'{TOML_KIND}' parameter set.")
        return replace_params(params, **{section: values for section, values in changes.items() if values})


def _regressors(table: HydroTable) -> dict[str, np.ndarray]:
    """Regressor column of each fitted coefficient, shape (n,), from the model itself."""
    columns = {}
    for force, names in FORCE_COEFFICIENTS.items():
        for name in names:
            unit = {k: 0.0 for k in COEFFICIENTS}
            unit[name] = 1.0
            out = lift_drag_moment(table.V, table.alpha, table.delta, unit)
            columns[name] = np.asarray(out[FORCES.index(force)], dtype=float)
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
    # (column, what zero everywhere means, how the regressor sees the column's magnitude)
    for name, absent, even, even_value in (
            ("delta", "no elevator deflection", "|delta|", lambda a: f"{float(abs(a))!r} rad"),
            ("alpha", "no angle of attack", "alpha^2", lambda a: f"{float(a ** 2)!r} rad^2")):
        values = getattr(table, name)
        if np.all(values == 0.0):
            reasons.append(f"the table has {absent} ({name} = 0 in every row)")
        elif np.unique(values).size == 1:
            reasons.append(f"{name} takes the single value {float(values[0])!r} rad")
        elif np.unique(np.abs(values)).size == 1:
            reasons.append(f"{even} takes the single value {even_value(values[0])}")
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
    p = max(len(names) for names in FORCE_COEFFICIENTS.values())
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
        cov = float(resid_w @ resid_w) / (n - len(names)) * (Xw_pinv @ Xw_pinv.T)
        resid = y - X @ beta
        rss = float(resid @ resid)
        tss = float(np.sum((y - y.mean()) ** 2))
        for name, value, var in zip(names, beta, np.diag(cov)):
            coefficients[name] = float(value)
            std_errors[name] = float(math.sqrt(max(var, 0.0)))
        r2[force] = 1.0 - rss / tss if tss > 0.0 else math.nan
        rms[force] = math.sqrt(rss / n)
    ordered = {name: coefficients[name] for name in COEFFICIENTS if name in coefficients}
    bad = [name for name in ordered if not (math.isfinite(ordered[name]) and math.isfinite(std_errors[name]))]
    if bad:
        raise DataError(f"{table.source}: the fit of {', '.join(bad)} is not finite: the table's values are too "
                        "large or too small for a least-squares fit")
    return HydroFit(coefficients=ordered, std_errors={name: std_errors[name] for name in ordered},
                    r2=r2, rms=rms, n_rows=n, source=table.source, weighting=weighting)


