"""Unit strings of the toolkit: products and quotients of SI base units (and rad) with integer powers.

A unit string is a numerator of space-separated factors, optionally followed by ``/``-separated
denominator factors, each ``name`` or ``name^power``: ``"kg/m/rad^2"``, ``"kg m^2"``, ``"s^2/m^2"``;
a name is a base unit or one of the named units N, J, W, Pa (:data:`DERIVED_UNITS`).
``""`` (or ``"1"``) is dimensionless. The same strings name the signals and parameters of
:class:`~plant.model.GliderModel`, the CSV columns, the plot axes and the FMU's unit definitions.
"""

from __future__ import annotations

from collections.abc import Mapping

from plant.errors import ParameterError

BASE_UNITS: tuple[str, ...] = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
"""The units a unit string is built from, in the order :func:`format_unit` writes them."""

DERIVED_UNITS: dict[str, dict[str, int]] = {
    "N": {"kg": 1, "m": 1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "Pa": {"kg": 1, "m": -1, "s": -2},
}
"""Named SI units a unit string may also use (force, energy, power, pressure), in base units."""


def parse_unit(unit: str) -> dict[str, int]:
    """Exponents of the base units of a unit string.

    Parameters
    ----------
    unit : str
        E.g. ``"kg/m/rad^2"`` or ``"kg m^2"``; ``""`` and ``"1"`` are dimensionless.

    Returns
    -------
    dict of str to int
        ``{base unit: exponent}`` without zero exponents, e.g. ``{"kg": 1, "m": -1, "rad": -2}``.

    Raises
    ------
    ParameterError
        For a factor that is not one of :data:`BASE_UNITS` or an exponent that is not an integer.
    """
    exps: dict[str, int] = {}
    if unit in ("", "1"):
        return exps
    for k, part in enumerate(unit.split("/")):
        sign = 1 if k == 0 else -1
        for token in part.split():
            name, _, power = token.partition("^")
            if name == "1" and not power:
                continue
            if name not in BASE_UNITS and name not in DERIVED_UNITS:
                raise ParameterError(f"unit '{unit}': expected products of "
                                     f"{', '.join(BASE_UNITS + tuple(DERIVED_UNITS))}, got '{name}'")
            try:
                e = int(power) if power else 1
            except ValueError:
                raise ParameterError(f"unit '{unit}': expected an integer exponent, got '{power}'") from None
            for base, b_exp in DERIVED_UNITS.get(name, {name: 1}).items():
                exps[base] = exps.get(base, 0) + sign * e * b_exp
    return {k: v for k, v in exps.items() if v != 0}


def format_unit(exponents: Mapping[str, int]) -> str:
    """The unit string of base-unit exponents (the inverse of :func:`parse_unit`).

    Positive powers form the numerator (``"1"`` if there are none), each negative power one
    ``/`` factor, in the order of :data:`BASE_UNITS`: ``{"kg": 1, "m": -1, "s": -1}`` -> ``"kg/m/s"``.
    No non-zero exponent at all gives ``""`` (dimensionless).
    """
    def factor(base: str, power: int) -> str:
        return base if power == 1 else f"{base}^{power}"

    num = [factor(b, exponents[b]) for b in BASE_UNITS if exponents.get(b, 0) > 0]
    den = [factor(b, -exponents[b]) for b in BASE_UNITS if exponents.get(b, 0) < 0]
    if not num and not den:
        return ""
    text = " ".join(num) if num else "1"
    return text + "".join(f"/{d}" for d in den)


def derivative_unit(unit: str) -> str:
    """The unit of the time derivative of a quantity in ``unit``: ``"m"`` -> ``"m/s"``, ``"m/s"`` -> ``"m/s^2"``.

    Raises
    ------
    ParameterError
        If ``unit`` does not parse (:func:`parse_unit`).
    """
    exps = parse_unit(unit)
    exps["s"] = exps.get("s", 0) - 1
    return format_unit(exps)


def inverse_square_unit(unit: str) -> str:
    """The unit of a weight on the square of a quantity in ``unit``, so that the weighted square is dimensionless.

    ``"rad"`` -> ``"1/rad^2"``, ``"m/s"`` -> ``"s^2/m^2"``, ``"rad/s"`` -> ``"s^2/rad^2"``,
    ``"kg/s"`` -> ``"s^2/kg^2"``; a dimensionless quantity gives ``""``.

    Raises
    ------
    ParameterError
        If ``unit`` does not parse (:func:`parse_unit`).
    """
    return format_unit({b: -2 * e for b, e in parse_unit(unit).items()})
