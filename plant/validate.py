"""Argument checks shared by the public API: each raises ParameterError naming the argument,
what was expected and what was found."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from plant.errors import ParameterError


def range_text(low: float, high: float, low_open: bool, unit: str) -> str:
    """An allowed range as messages write it: ``"(0.0, inf] m"``, ``"[1, 1000]"``."""
    low_text = "-inf" if low == -math.inf else repr(low)
    high_text = "inf" if high == math.inf else repr(high)
    return f"{'(' if low_open else '['}{low_text}, {high_text}]" + (f" {unit}" if unit else "")


def toml_number(value: Any, key: str, what: str, allowed: str, *, integer: bool = False) -> float | int:
    """A TOML value as a number (float, or int with ``integer``), refused by key if it is none.

    ``what`` is "parameter" or "setting"; ``allowed`` the range text (:func:`range_text`).
    """
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
        raise ParameterError(f"The '{key}' {what} must be {kind} in {allowed}. "
                             f"Got {value!r} ({type(value).__name__}) instead.")
    if integer:
        return int(value)
    try:
        return float(value)
    except OverflowError:
        raise ParameterError(f"The '{key}' {what} must be {kind} in {allowed}. Got an integer too large for a "
                             f"float ({len(str(abs(value)))} digits) instead.") from None


def check_finite(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite real number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not math.isfinite(value):
        raise ParameterError(f"The '{name}' argument must be a finite number. Got {value!r} instead.")
    return float(value)


def check_positive(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a float if it is a finite number > 0; ``unit`` (e.g. "seconds") names its unit."""
    if isinstance(value, bool) or not (isinstance(value, (int, float, np.floating)) and math.isfinite(value)
                                       and value > 0):
        of = f" of {unit}" if unit else ""
        raise ParameterError(f"The '{name}' argument must be a positive number{of}. Got {value!r} instead.")
    return float(value)


def check_vector(name: str, value: Any, size: int, labels: Sequence[str]) -> np.ndarray:
    """``value`` as a finite float vector of ``size`` entries named ``labels``, shape (size,)."""
    v = np.asarray(value, dtype=float).ravel()
    if v.size != size:
        raise ParameterError(f"{name} must have {size} entries ({', '.join(labels)}). Got {v.size} instead.")
    if not np.all(np.isfinite(v)):
        bad = int(np.argmax(~np.isfinite(v)))
        raise ParameterError(f"{name} must be finite. Got {float(v[bad])!r} for '{labels[bad]}' instead.")
    return v
