"""Unit algebra on the SI unit strings of the model's tables (``"m/s"``, ``"kg m^2"``, ``"rad/s^2"``)."""

from __future__ import annotations

from plant.errors import ParameterError

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def parse_unit(unit: str) -> dict[str, int]:
    """Exponents of the base units of ``unit``, e.g. ``"kg/m/rad^2" -> {"kg": 1, "m": -1, "rad": -2}``."""
    exps: dict[str, int] = {}
    if unit in ("", "1", "-"):
        return exps
    for k, part in enumerate(unit.split("/")):
        sign = 1 if k == 0 else -1
        for token in part.split():
            name, _, power = token.partition("^")
            if name == "1" and not power:
                continue
            if name not in BASE_UNITS:
                raise ParameterError(f"unit '{unit}': expected products of {', '.join(BASE_UNITS)}, got '{name}'")
            try:
                e = int(power) if power else 1
            except ValueError:
                raise ParameterError(f"unit '{unit}': expected an integer exponent, got '{power}'") from None
            exps[name] = exps.get(name, 0) + sign * e
    return {k: v for k, v in exps.items() if v != 0}


def format_unit(exps: dict[str, int]) -> str:
    """The unit string of base-unit exponents: numerator first, then one ``/`` per denominator unit."""
    num = [b if exps[b] == 1 else f"{b}^{exps[b]}" for b in BASE_UNITS if exps.get(b, 0) > 0]
    den = [b if exps[b] == -1 else f"{b}^{-exps[b]}" for b in BASE_UNITS if exps.get(b, 0) < 0]
    return (" ".join(num) if num else "1") + "".join(f"/{d}" for d in den)


def inverse_square_unit(unit: str) -> str:
    """The unit of a weight on the square of a quantity in ``unit``: ``"rad" -> "1/rad^2"``,
    ``"m/s" -> "s^2/m^2"``."""
    return format_unit({k: -2 * v for k, v in parse_unit(unit).items()})
