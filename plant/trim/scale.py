"""What a trim checks of the parameter set besides the request: values legal one by one but absurd together.

- The water column down to the trim's depth must be physical (:func:`check_trim_depth`: a positive
  density and a positive hull volume at every depth from the surface down, :func:`plant.water.check_water_column`).
- A vehicle whose net buoyancy keeps one sign over its buoyancy actuator's whole travel at the trim's
  depth can never be neutral: a failed hover, or a failed glide in the direction that sign forbids, says
  so, naming the masses and the displaced mass (:func:`buoyancy_balance`).
- A parameter whose magnitude no vehicle has in SI units (beyond :data:`MAGNITUDE_LIMIT` either way: a
  displaced mass of 1e300 kg, a drag coefficient or a density at the edge of the float range) makes the
  balance equations meaningless; when a trim then fails, :func:`naming_extremes` turns the failure into
  a :class:`~plant.errors.ParameterError` that names those parameters instead of "no steady glide exists".
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from typing import ParamSpec, TypeVar

from plant.errors import ParameterError, TrimError
from plant.model import GliderModel
from plant.water import check_water_column

MAGNITUDE_LIMIT = 1e30
"""A parameter of magnitude above this, or non-zero below its inverse (SI units), is named as the likely
cause of a failed trim: the smallest and largest quantities of a vehicle (a hull's compressibility,
4e-10 1/Pa; the pressure at 11 km, 1.1e8 Pa) lie well within."""

_P = ParamSpec("_P")
_T = TypeVar("_T")


def parameter_values(model: GliderModel) -> dict[str, float]:
    """The model's parameter values by name (``"environment.rho"``, ...)."""
    return {s.name: float(v) for s, v in zip(model.parameter_specs, model.p0)}


def check_trim_depth(model: GliderModel, depth: float) -> None:
    """Refuse a trim at ``depth`` (m) if the water column is not physical anywhere above it.

    Raises
    ------
    ParameterError
        Naming the water-column parameters (density gradient or table, compressibility, thermal
        expansion) and the depth where density or hull volume is not positive.
    """
    check_water_column(parameter_values(model), len(model.params.environment.density_table), depth,
                       f"the trim's 'depth' {depth:g} m")


def extreme_parameters(model: GliderModel) -> list[str]:
    """``'name' = value unit`` of every parameter of magnitude beyond :data:`MAGNITUDE_LIMIT` either way."""
    out = []
    for spec, value in zip(model.parameter_specs, model.p0):
        size = abs(float(value))
        if size > MAGNITUDE_LIMIT or 0.0 < size < 1.0 / MAGNITUDE_LIMIT:
            unit = f" {spec.unit}" if spec.unit not in ("", "-") else ""
            out.append(f"'{spec.name}' = {float(value):g}{unit}")
    return out


def buoyancy_balance(model: GliderModel, depth: float, climb: bool | None) -> str | None:
    """Why the vehicle cannot dive (``climb`` False), climb (True) or hover (None) at ``depth`` whatever its
    buoyancy actuator does, or None if it can be made heavy, light or neutral as asked."""
    name = model.buoyancy_state
    lo, hi = model.actuator(name).travel
    m_lo, m_hi = sorted((model.net_buoyancy(lo, depth), model.net_buoyancy(hi, depth)))
    if climb is None and m_lo <= 0.0 <= m_hi or climb is False and m_hi > 0.0 or climb is True and m_lo < 0.0:
        return None
    P = parameter_values(model)
    what = {None: "neutral", False: "heavy", True: "light"}[climb]
    return (f"at {depth:g} m the net buoyancy stays within [{m_lo:.4g}, {m_hi:.4g}] kg over the {name} travel "
            f"[{lo:g}, {hi:g}] {model.signal(name).unit}, so it is never {what}: the hull displaces "
            f"'body.displaced_mass' = {P['body.displaced_mass']:g} kg at the surface against "
            f"'body.static_mass' + 'body.moving_mass' = {P['body.static_mass'] + P['body.moving_mass']:g} kg")


def naming_extremes(func: Callable[_P, _T]) -> Callable[_P, _T]:
    """A trim (its first argument the model) whose failure names the parameters of extreme magnitude.

    A :class:`~plant.errors.TrimError` or an arithmetic error (a division by a vanishing piston
    effect, an overflow) of a set with such parameters becomes a :class:`~plant.errors.ParameterError`
    naming them, the trim's own reason after; without any, a TrimError stays one (a hover's, or a
    glide's whose direction the net buoyancy's sign forbids, followed by :func:`buoyancy_balance`) and
    an arithmetic error becomes a TrimError saying the equations could not be evaluated.
    """
    signature = inspect.signature(func)

    @functools.wraps(func)
    def trim(*args: _P.args, **kwargs: _P.kwargs) -> _T:
        model = args[0] if args else kwargs["model"]
        if not isinstance(model, GliderModel):
            raise ParameterError(f"the trim needs a GliderModel. Got {type(model).__name__} instead.")
        try:
            return func(*args, **kwargs)
        except (TrimError, ArithmeticError) as exc:
            extremes = extreme_parameters(model)
            reason = str(exc) if isinstance(exc, TrimError) else (
                f"the balance equations could not be evaluated ({type(exc).__name__}: {exc})")
            if not extremes:
                bound = signature.bind(*args, **kwargs).arguments
                kind = {"hover": None, "steady_glide": bool(bound.get("climb", False))}
                balance = (buoyancy_balance(model, float(bound.get("depth", 0.0)), kind[func.__name__])
                           if func.__name__ in kind and bound.get("net_buoyancy") is None else None)
                if balance is not None:
                    raise TrimError(f"{reason}; {balance}") from None
                if isinstance(exc, TrimError):
                    raise
                raise TrimError(reason) from None
            which = (f"The parameter {extremes[0]} is" if len(extremes) == 1
                     else f"The parameters {', '.join(extremes)} are")
            raise ParameterError(f"{which} of a magnitude no vehicle has (beyond {MAGNITUDE_LIMIT:g} or below "
                                 f"{1.0 / MAGNITUDE_LIMIT:g} in SI units), which the set's other values cannot "
                                 f"balance: {reason}") from None

    return trim
