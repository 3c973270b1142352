"""Least-squares fit of the hydrodynamic coefficients (seed eqs 56-58) from a steady-flow table.

The seed obtains its K coefficients by fitting CFD results (lift, drag and
pitching moment at a grid of speeds, angles of attack and elevator angles) by
least squares. This module does the same from a CSV table (format in
:mod:`plant.hydro.table`)::

    table = read_hydro_table("cfd.csv")
    fit = fit_hydro(table, params=load_params("htauv"))     # the Munk moment of its added masses subtracted
    print(fit.to_toml())
    save_params(fit.apply_to(params), "fitted.toml")         # a complete parameter file
    plot_fit(fit, table, "hydro_fit.png")

Model
-----
Each force is linear in its three coefficients, so each is a separate ordinary least-squares
problem on the table rows (``|delta|`` or ``delta^2`` in the drag, the parameter set's
``elevator.drag_form`` unless ``drag_form`` says otherwise; the other form's R^2 is reported too)::

    L = KL0 V^2 + KL alpha V^2 + KL_delta delta V^2
    D = KD0 V^2 + KD alpha^2 V^2 + KD_delta |delta| V^2        (or KD_delta delta^2 V^2)
    M = KM0 V^2 + KM alpha V^2 + KM_delta delta V^2

The Munk moment
---------------
The equations of motion carry the added-mass (Munk) moment ``(m_f3 - m_f1) v1 v3`` explicitly, and
a steady CFD moment contains it. So by default (``munk="subtract"``) the Munk moment of the parameter
set's added masses, from the model itself (:func:`plant.hydro.synth.munk_moment`), is subtracted from
the table's moments and ``M`` above is the viscous moment; ``munk="keep"`` fits the raw moments,
for tables that exclude it. With the htauv's 71 kg added-mass difference the Munk slope is of the
order of the viscous ``KM`` itself: fitted raw, the static stability can flip.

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

import math
from collections.abc import Sequence

import numpy as np
import scipy.linalg

from plant.errors import DataError, ParameterError
from plant.hydro import COEFFICIENT_UNITS, COEFFICIENTS, FORCE_COEFFICIENTS, FORCES, lift_drag_moment
from plant.hydro.fit_result import MUNK_CHOICES, TOML_KIND, HydroFit, coefficient_sections
from plant.hydro.plot import plot_fit
from plant.hydro.table import COLUMN_UNITS, COLUMNS, FORCE_UNITS, MAX_ANGLE, HydroTable, read_hydro_table
from plant.params import DRAG_FORMS, Params, elevator_drag_form

__all__ = ["COEFFICIENT_UNITS", "COLUMNS", "COLUMN_UNITS", "DRAG_FORMS", "FITTED", "FORCE_COEFFICIENTS",
           "FORCE_UNITS", "MAX_ANGLE", "MUNK_CHOICES", "TOML_KIND", "WEIGHTINGS", "HydroFit", "HydroTable",
           "fit_hydro", "plot_fit", "read_hydro_table"]

FITTED: tuple[str, ...] = tuple(name for names in FORCE_COEFFICIENTS.values() for name in names)
"""All fitted coefficients of the htauv, force by force (the coefficients of :data:`plant.hydro.COEFFICIENTS`
whose metadata says ``fitted``); a kind without an elevator fits those of its own sections."""

WEIGHTINGS: tuple[str, ...] = ("force", "coefficient")
"""Accepted values of :func:`fit_hydro`'s ``weighting``."""

_RANK_TOL = 1e-9
"""A regressor whose (normalised) distance to the span of the others is below this cannot be
identified."""


def _fitted_names(kind: str) -> dict[str, tuple[str, ...]]:
    """The fitted coefficients of a kind, per force."""
    present = {f.name for fields in coefficient_sections(kind).values() for f in fields}
    return {force: tuple(n for n in names if n in present) for force, names in FORCE_COEFFICIENTS.items()}


def _regressors(table: HydroTable, names: dict[str, tuple[str, ...]], drag_form: str) -> dict[str, np.ndarray]:
    """Regressor column of each fitted coefficient, shape (n,), from the model itself."""
    columns = {}
    for force, coefficients in names.items():
        for name in coefficients:
            unit = {k: 0.0 for k in COEFFICIENTS}
            unit[name] = 1.0
            out = lift_drag_moment(table.V, table.alpha, table.delta, unit, drag_form=drag_form)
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


def _least_squares(X: np.ndarray, y: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Weighted least squares: coefficients, their covariance, R^2 and RMS of the unweighted residual."""
    n, k = X.shape
    Xw, yw = X * scale[:, None], y * scale
    beta, *_ = scipy.linalg.lstsq(Xw, yw)
    resid_w = yw - Xw @ beta
    Xw_pinv = scipy.linalg.pinv(Xw)
    cov = float(resid_w @ resid_w) / (n - k) * (Xw_pinv @ Xw_pinv.T)
    resid = y - X @ beta
    rss = float(resid @ resid)
    tss = float(np.sum((y - y.mean()) ** 2))
    return beta, cov, (1.0 - rss / tss if tss > 0.0 else math.nan), math.sqrt(rss / n)


def _viscous_moment(table: HydroTable, params: Params | None, munk: str) -> tuple[np.ndarray, float]:
    """The table's moments with the Munk moment of ``params`` subtracted (``munk="subtract"``), and m_f3 - m_f1."""
    if munk not in MUNK_CHOICES:
        raise ParameterError(f"The 'munk' parameter must be one of {', '.join(MUNK_CHOICES)}. Got {munk!r} instead.")
    if munk == "keep":
        return table.M, 0.0
    if params is None:
        raise ParameterError("munk='subtract' needs the parameter set whose added masses give the Munk moment: "
                             "pass params=... (or munk='keep' for a table whose moments exclude it)")
    from plant.hydro.synth import munk_moment
    from plant.model import GliderModel

    model = GliderModel(params)
    return table.M - munk_moment(model, table.V, table.alpha), params.body.added_mass_z - params.body.added_mass_x


def fit_hydro(table: HydroTable, weighting: str = "force", *, params: Params | None = None,
              munk: str = "subtract", drag_form: str | None = None) -> HydroFit:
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
    params : HtauvParams or SlocumParams, optional
        The vehicle: its added masses give the Munk moment, its kind the coefficients fitted (no
        elevator terms for the Slocum), its ``elevator.drag_form`` the drag's form.
    munk : {"subtract", "keep"}
        ``"subtract"`` (default, needs ``params``): fit the table's moments minus the Munk moment, which
        a steady CFD moment contains and the model adds itself; ``"keep"``: fit them as they are.
    drag_form : {"abs", "square"}, optional
        The elevator drag's form; default the parameter set's (``"abs"`` without one).

    Returns
    -------
    HydroFit
        Coefficients (SI), their standard errors, R^2 and residual RMS per force (and the drag's R^2
        in both forms), the table's range and how the fit was made.

    Raises
    ------
    DataError
        If the table has too few rows, or a coefficient cannot be identified from it (for
        example, no elevator deflection: KL_delta, KD_delta and KM_delta are unidentifiable).
    ParameterError
        If ``weighting``, ``munk`` or ``drag_form`` is not a valid choice, or ``munk="subtract"``
        comes without ``params``.
    """
    if weighting not in WEIGHTINGS:
        raise ParameterError(f"The 'weighting' parameter must be one of {', '.join(WEIGHTINGS)}. "
                             f"Got {weighting!r} instead.")
    kind = params.kind if params is not None else TOML_KIND
    if drag_form is None:
        drag_form = elevator_drag_form(params) if params is not None else "abs"
    if drag_form not in DRAG_FORMS:
        raise ParameterError(f"The 'drag_form' parameter must be one of {', '.join(DRAG_FORMS)}. "
                             f"Got {drag_form!r} instead.")
    M, munk_mass = _viscous_moment(table, params, munk)
    names = _fitted_names(kind)
    n = len(table)
    k = max(len(v) for v in names.values())
    if n < k + 1:
        raise DataError(f"{table.source}: {n} data row(s); at least {k + 1} are needed to fit {k} "
                        f"coefficients per force and estimate their standard errors")
    columns = _regressors(table, names, drag_form)
    bad = []
    for group in names.values():
        bad += _unidentifiable(np.column_stack([columns[name] for name in group]), group)
    if bad:
        raise _identifiability_error(table, bad)

    scale = 1.0 / table.V ** 2 if weighting == "coefficient" else np.ones(n)
    targets = {"L": table.L, "D": table.D, "M": M}
    coefficients: dict[str, float] = {}
    std_errors: dict[str, float] = {}
    r2: dict[str, float] = {}
    rms: dict[str, float] = {}
    for force, fitted in names.items():
        X = np.column_stack([columns[name] for name in fitted])
        beta, cov, r2[force], rms[force] = _least_squares(X, targets[force], scale)
        for name, value, var in zip(fitted, beta, np.diag(cov)):
            coefficients[name] = float(value)
            std_errors[name] = float(math.sqrt(max(var, 0.0)))
    drag_r2 = {}
    if names["D"] and "KD_delta" in names["D"]:
        for form in DRAG_FORMS:
            other = _regressors(table, {"D": names["D"]}, form)
            drag_r2[form] = r2["D"] if form == drag_form else _least_squares(
                np.column_stack([other[name] for name in names["D"]]), table.D, scale)[2]
    ordered = {name: coefficients[name] for name in COEFFICIENTS if name in coefficients}
    bad = [name for name in ordered if not (math.isfinite(ordered[name]) and math.isfinite(std_errors[name]))]
    if bad:
        raise DataError(f"{table.source}: the fit of {', '.join(bad)} is not finite: the table's values are too "
                        "large or too small for a least-squares fit")
    return HydroFit(coefficients=ordered, std_errors={name: std_errors[name] for name in ordered},
                    r2=r2, rms=rms, n_rows=n, source=table.source, weighting=weighting, munk=munk,
                    munk_mass=float(munk_mass), drag_form=drag_form, drag_r2=drag_r2,
                    alpha_max=float(np.max(np.abs(table.alpha))), speed_min=float(np.min(table.V)),
                    speed_max=float(np.max(table.V)), kind=kind, params=params)
