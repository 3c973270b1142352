"""The result of a hydrodynamic fit: coefficients, their quality, and their way into a parameter set."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from plant.errors import ParameterError
from plant.hydro import COEFFICIENTS, FORCES, fitted_range_text, lift_drag_moment
from plant.hydro.table import FORCE_UNITS
from plant.params import ROLE_COEFFICIENT, Params, coefficient_unit, replace_params, section_classes

TOML_KIND = "htauv"
"""The vehicle kind whose parameter-file layout :meth:`HydroFit.to_toml` follows without a parameter set."""

MUNK_CHOICES: tuple[str, ...] = ("subtract", "keep")
"""Accepted values of :func:`~plant.hydro.fit.fit_hydro`'s ``munk``."""


def coefficient_sections(kind: str) -> dict[str, tuple[dataclasses.Field, ...]]:
    """The coefficient fields of each section of a kind's parameter set, in file order, from the metadata.

    Sections without coefficients are left out.
    """
    sections = {}
    for section, cls in section_classes(kind).items():
        fields = tuple(f for f in dataclasses.fields(cls) if f.metadata.get("role") == ROLE_COEFFICIENT)
        if fields:
            sections[section] = fields
    return sections


def fitted_units(kind: str, drag_form: str) -> dict[str, str]:
    """The dimensional unit of each coefficient of a kind with an elevator drag form."""
    out = {}
    for fields in coefficient_sections(kind).values():
        for f in fields:
            unit = f.metadata["unit"]
            for option, by_choice in f.metadata.get("unit_by", {}).items():
                if option == "elevator.drag_form" and drag_form in by_choice:
                    unit = by_choice[drag_form]
            out[f.name] = unit
    return out


@dataclass(frozen=True)
class HydroFit:
    """Result of :func:`~plant.hydro.fit.fit_hydro`.

    Attributes
    ----------
    coefficients : dict of str to float
        The fitted coefficients (those of the kind whose metadata says ``fitted``), dimensional SI
        units (:attr:`units`).
    std_errors : dict of str to float
        One-sigma standard error of each coefficient (same units), from the residual variance
        ``RSS / (n - 3)`` of its force and the covariance ``(X^T X)^-1`` of the regressors.
    r2 : dict of str to float
        Coefficient of determination of ``"L"``, ``"D"`` and ``"M"``, ``1 - RSS/TSS`` with TSS about
        the mean (NaN if the column is constant); the moment's is that of the fitted (viscous) moment.
    rms : dict of str to float
        Root-mean-square residual of each force (N, N, N m).
    n_rows : int
        Number of table rows fitted.
    source : str
        Where the table came from.
    weighting : str
        The ``weighting`` passed to :func:`~plant.hydro.fit.fit_hydro`.
    munk : {"subtract", "keep"}
        Whether the Munk moment of ``params``'s added masses was subtracted from the table's moments.
    munk_mass : float
        ``m_f3 - m_f1`` (kg) of that Munk moment ``(m_f3 - m_f1) V^2 sin(alpha) cos(alpha)`` (0 with "keep").
    drag_form : {"abs", "square"}
        The elevator drag's form fitted; ``drag_r2`` holds the drag's R^2 in each form.
    alpha_max, speed_min, speed_max : float
        The table's range: largest ``|alpha|`` (rad) and the speeds (m/s).
    kind : str
        The vehicle kind whose coefficients were fitted.
    params : HtauvParams or SlocumParams or None
        The parameter set given to the fit.
    """

    coefficients: dict[str, float]
    std_errors: dict[str, float]
    r2: dict[str, float]
    rms: dict[str, float]
    n_rows: int
    source: str = "<arrays>"
    weighting: str = "force"
    munk: str = "keep"
    munk_mass: float = 0.0
    drag_form: str = "abs"
    drag_r2: dict[str, float] = field(default_factory=dict)
    alpha_max: float = math.nan
    speed_min: float = math.nan
    speed_max: float = math.nan
    kind: str = TOML_KIND
    params: Params | None = None

    @property
    def units(self) -> dict[str, str]:
        """The unit of each fitted coefficient (SI, dimensional)."""
        units = fitted_units(self.kind, self.drag_form)
        return {name: units[name] for name in self.coefficients}

    def predict(self, V: Any, alpha: Any, delta: Any, *, munk: bool = False) -> tuple[np.ndarray, np.ndarray,
                                                                                     np.ndarray]:
        """Lift (N), drag (N) and moment (N m) of the fitted model at V (m/s), alpha, delta (rad).

        Inputs broadcast against each other; the outputs have the broadcast shape. With ``munk`` the
        moment includes the Munk moment that was subtracted (what the table holds).
        """
        V, alpha, delta = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (V, alpha, delta)))
        k = {name: 0.0 for name in COEFFICIENTS} | self.coefficients
        L, D, M = (np.asarray(v) for v in lift_drag_moment(V, alpha, delta, k, drag_form=self.drag_form))
        if munk and self.munk == "subtract" and self.params is not None:
            from plant.hydro.synth import munk_moment
            from plant.model import GliderModel

            M = M + munk_moment(GliderModel(self.params), V, alpha)
        return L, D, M

    def as_dict(self) -> dict[str, Any]:
        """Plain-data form (JSON-ready; non-finite numbers become None), SI units."""
        def clean(d: Mapping[str, float]) -> dict[str, float | None]:
            return {k: (float(v) if math.isfinite(v) else None) for k, v in d.items()}

        return {
            "source": self.source,
            "n_rows": self.n_rows,
            "weighting": self.weighting,
            "munk": self.munk,
            "munk_mass": self.munk_mass,
            "drag_form": self.drag_form,
            "coefficients": clean(self.coefficients),
            "std_errors": clean(self.std_errors),
            "units": self.units,
            "r2": clean(self.r2),
            "drag_r2": clean(self.drag_r2),
            "rms": clean(self.rms),
            "rms_units": dict(FORCE_UNITS),
            "range": clean({"alpha_max": self.alpha_max, "speed_min": self.speed_min, "speed_max": self.speed_max}),
        }

    def munk_note(self) -> list[str]:
        """Why the Munk moment was subtracted (or kept), as lines of text."""
        if self.munk == "keep":
            return ["The table's moments were fitted as they are (munk 'keep'): right only for a table whose",
                    "moments exclude the Munk moment (m_f3 - m_f1) v1 v3, which the equations of motion carry."]
        slope = self.munk_mass
        KM = self.coefficients.get("KM", math.nan)
        return [(f"The Munk moment (m_f3 - m_f1) v1 v3 of '{self.params.name if self.params else ''}' "
                f"(m_f3 - m_f1 = {slope:.4g} kg) was subtracted"),
                "from the table's moments (munk 'subtract'): the equations of motion carry it explicitly and a",
                "steady CFD moment contains it, so KM is the viscous slope. Fitted raw, KM would come out about",
                (f"{slope:.4g} kg/rad higher ({KM + slope:.4g} instead of {KM:.4g}) and be counted twice, "
                "which can flip the static stability.")]

    def to_toml(self) -> str:
        """A TOML fragment with the fitted coefficients in the layout of the parameter files.

        Each section holds its fitted coefficients, each followed by its unit and standard error as a
        comment, ``[hydrodynamics]`` the fitted range (``fit_alpha_max``, ``fit_speed_min``,
        ``fit_speed_max``) and ``[elevator]`` the ``drag_form``. Coefficients a steady table cannot
        identify (``Kq``, the large-angle terms) are left out, as are masses and servo limits: merge the
        fragment into a complete parameter file (or let ``htauv fit-hydro --write-params`` do it).
        """
        def fmt(value: float) -> str:
            # six significant digits, but always a TOML float ("300.0", not the integer "300")
            return repr(float(f"{value:.6g}"))

        units = self.units

        def line(name: str) -> str:
            return (f"{name:<8} = {fmt(self.coefficients[name]):<10}  # {units[name]}, "
                    f"standard error {self.std_errors[name]:.3g}")

        quality = ", ".join(f"{f} {self.r2[f]:.5f}" for f in FORCES)
        rms = ", ".join(f"{f} {self.rms[f]:.3g} {FORCE_UNITS[f]}" for f in FORCES)
        out = [
            f"# Hydrodynamic coefficients (seed eqs 56-58) fitted by least squares to {self.source},",
            f"# {self.n_rows} rows, weighting '{self.weighting}'. R^2: {quality}.",
            f"# Residual RMS: {rms}.",
            *(f"# {text}" for text in self.munk_note()),
        ]
        if self.drag_r2:
            out.append("# Elevator drag R^2 by form: " + ", ".join(f"{k} {v:.5f}" for k, v in self.drag_r2.items())
                       + f"; fitted '{self.drag_form}'.")
        out += ["# A fragment: merge it into a complete parameter file.", ""]
        for section, fields in coefficient_sections(self.kind).items():
            out.append(f"[{section}]")
            out += [line(f.name) for f in fields if f.name in self.coefficients]
            for f in fields:
                if not f.metadata["fitted"]:
                    label = f.metadata["doc"].partition(" (")[0]
                    out += [f"# {f.name} ({label}) is not fitted: {f.metadata['not_fitted']}, so keep",
                            "# the parameter set's value or identify it from another test."]
            if section == "hydrodynamics" and math.isfinite(self.alpha_max):
                out += [(f"fit_alpha_max = {fmt(self.alpha_max)}  # rad, the table's range "
                        f"({fitted_range_text(self.alpha_max, self.speed_min, self.speed_max)})"),
                        f"fit_speed_min = {fmt(self.speed_min)}  # m/s",
                        f"fit_speed_max = {fmt(self.speed_max)}  # m/s"]
            if section == "elevator":
                out.append(f'drag_form = "{self.drag_form}"')
            out.append("")
        return "\n".join(out)

    def apply_to(self, params: Params) -> Params:
        """A copy of a parameter set with the fitted coefficients, the table's range and the drag form.

        The coefficients a table cannot identify (``Kq``, the large-angle terms) keep their values; in a
        set of ``hydrodynamics.form = "coefficients"`` the fitted values are made dimensionless with the
        set's surface density, reference area and length. A stall angle below the table's range is
        raised to it (eqs 56-58 hold over the data).

        Raises
        ------
        ParameterError
            If a fitted value is outside the parameter's allowed range (for example a negative
            lift slope), or the parameter set has no parameter for a fitted coefficient (a kind
            without an elevator). Each coefficient's section is the one whose dataclass holds it.
        """
        h = params.hydrodynamics
        scale = {"L": 1.0, "D": 1.0, "M": 1.0}
        if h.form == "coefficients":
            q = 0.5 * params.environment.rho * h.reference_area
            scale = {"L": q, "D": q, "M": q * h.reference_length}
        changes: dict[str, dict[str, Any]] = {}
        for section, fields in coefficient_sections(params.kind).items():
            values = {f.name: self.coefficients[f.name] / scale[f.metadata["force"]] for f in fields
                      if f.name in self.coefficients}
            if values:
                changes[section] = values
        placed = {name for values in changes.values() for name in values}
        missing = [name for name in self.coefficients if name not in placed]
        if missing:
            raise ParameterError(f"The parameter set '{params.name}' (kind '{params.kind}') has no parameter "
                                 f"{', '.join(missing)}; the fitted coefficients need a kind "
                                 f"'{self.kind}' parameter set.")
        if math.isfinite(self.alpha_max):
            changes.setdefault("hydrodynamics", {}).update(
                fit_alpha_max=self.alpha_max, fit_speed_min=self.speed_min, fit_speed_max=self.speed_max,
                stall_angle=max(h.stall_angle, self.alpha_max))
        if "elevator" in changes:
            changes["elevator"]["drag_form"] = self.drag_form
        return replace_params(params, **changes)

    def coefficient_units(self, params: Params) -> dict[str, str]:
        """The unit of each fitted coefficient once applied to ``params`` (its hydrodynamic form)."""
        forces = {f.name: f.metadata["force"] for fields in coefficient_sections(self.kind).values() for f in fields}
        return {n: coefficient_unit(u, forces[n], params.hydrodynamics.form) for n, u in self.units.items()}
