"""Distributions of a campaign's sampled quantities, read from their TOML tables.

A quantity is a number (fixed for the whole campaign) or a table::

    KM = {distribution = "uniform", relative = 0.2}             # nominal * (1 -+ 0.2)
    KL = {distribution = "normal", std = 30.0, truncate = true}  # mean: the nominal value
    rho = {distribution = "lognormal", sigma = 0.01}             # median: the nominal value
    KM_delta = {distribution = "grid", relative = [-0.2, 0.0, 0.2]}

==============  ============================================================  ==========================
distribution    keys (absolute | relative to the nominal value)              support
==============  ============================================================  ==========================
``normal``      ``mean`` (default nominal), ``std`` | ``relative`` (std/|nom|)  (-inf, inf)
``uniform``     ``low`` and ``high`` | ``relative`` (nominal * (1 -+ r))         [low, high]
``lognormal``   ``median`` (default nominal, either sign), ``sigma`` (of log)   (0, inf) * sign(median)
``grid``        ``values`` | ``relative`` (nominal * (1 + r) for each r)        the values
==============  ============================================================  ==========================

A distribution whose support leaves the quantity's valid range is refused unless the table says
``truncate = true``: it is then truncated to the range (inverse CDF on the range's share of the
probability); one whose parameters overflow the float range (a relative spread of 1e308) is refused.
Every value is drawn by the inverse CDF of a uniform number in [0, 1) that the sampling plan gives
(:mod:`controller.campaign.sampling`), taken within ``[U_EDGE, 1 - U_EDGE]`` so that an unbounded
distribution never draws an infinity: :meth:`Distribution.extremes` are then the most extreme values
any run can get. scipy.stats provides the distributions.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from plant.errors import ParameterError
from plant.validate import check_keys

_INF = math.inf

KINDS = ("normal", "uniform", "lognormal", "grid")
"""The distributions a quantity table may name."""

FIXED = "fixed"
"""Kind of a quantity given as a plain number."""

U_EDGE = 2.0 ** -53
"""The uniform numbers a draw takes lie in ``[U_EDGE, 1 - U_EDGE]``: the spacing of a double in [0.5, 1),
the largest number below 1 that ``Generator.random`` gives; a 0 (a 2^-53 chance) counts as ``U_EDGE``."""

_KEYS = {
    "normal": ("mean", "std", "relative", "truncate"),
    "uniform": ("low", "high", "relative", "truncate"),
    "lognormal": ("median", "sigma", "truncate"),
    "grid": ("values", "relative"),
}


@dataclass(frozen=True)
class Range:
    """A valid range ``[low, high]`` (ends excluded with ``low_open`` / ``high_open``) in ``unit``."""

    low: float = -_INF
    high: float = _INF
    low_open: bool = False
    high_open: bool = False
    unit: str = ""

    def contains(self, value: float) -> bool:
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return math.isfinite(value) and above and below

    def text(self) -> str:
        lo = "(" if self.low_open or self.low == -_INF else "["
        hi = ")" if self.high_open or self.high == _INF else "]"
        low = "-inf" if self.low == -_INF else f"{self.low:g}"
        high = "inf" if self.high == _INF else f"{self.high:g}"
        return f"{lo}{low}, {high}{hi}" + (f" {self.unit}" if self.unit not in ("", "-") else "")


def number(value: Any, key: str, what: str = "a number") -> float:
    """A TOML number as a float (not a bool, finite), or ParameterError naming ``key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"The '{key}' key must be {what}. Got {value!r} instead.")
    try:
        out = float(value)
    except OverflowError:
        raise ParameterError(f"The '{key}' key must be {what}. Got an integer too large for a float "
                             f"({len(str(abs(value)))} digits) instead.") from None
    if not math.isfinite(out):
        raise ParameterError(f"The '{key}' key must be {what}. Got {value!r} instead.")
    return out


@dataclass(frozen=True)
class Distribution:
    """One quantity's distribution (see the module docstring).

    Attributes
    ----------
    kind : str
        ``"fixed"``, ``"normal"``, ``"uniform"``, ``"lognormal"`` or ``"grid"``.
    a, b : float
        fixed: (value, value); normal: (mean, std); uniform: (low, high); lognormal: (median, sigma).
    values : tuple of float
        The grid's values (kind ``"grid"``).
    truncation : tuple of float or None
        ``(low, high)`` the distribution is truncated to, or None.
    """

    kind: str
    a: float = math.nan
    b: float = math.nan
    values: tuple[float, ...] = ()
    truncation: tuple[float, float] | None = None

    @property
    def sampled(self) -> bool:
        """True for a distribution the sampling plan draws (not a fixed value nor a grid)."""
        return self.kind in ("normal", "uniform", "lognormal")

    @property
    def sign(self) -> float:
        return -1.0 if self.kind == "lognormal" and self.a < 0 else 1.0

    def _frozen(self) -> Any:
        """The scipy.stats distribution (of ``sign * X`` for a lognormal of negative median)."""
        return _frozen(self.kind, self.a, self.b)

    def support(self) -> tuple[float, float]:
        """``(low, high)`` of the values the untruncated distribution can take."""
        if self.kind == "normal":
            return -_INF, _INF
        if self.kind == "uniform":
            return self.a, self.b
        if self.kind == "lognormal":
            return (0.0, _INF) if self.sign > 0 else (-_INF, 0.0)
        if self.kind == "grid":
            return min(self.values), max(self.values)
        return self.a, self.a

    def cdf(self, x: np.ndarray | float) -> np.ndarray:
        """The untruncated CDF at ``x``."""
        x = np.asarray(x, dtype=float)
        if self.sign < 0:
            return 1.0 - self._frozen().cdf(-x)
        return np.asarray(self._frozen().cdf(x))

    def ppf(self, u: np.ndarray | float) -> np.ndarray:
        """Values of the (truncated) distribution at the probabilities ``u`` in [0, 1)."""
        u = np.asarray(u, dtype=float)
        if self.kind == FIXED:
            return np.full(u.shape, self.a)
        if self.kind == "grid":
            return np.asarray(self.values)[np.minimum((u * len(self.values)).astype(int), len(self.values) - 1)]
        u = np.clip(u, U_EDGE, 1.0 - U_EDGE)
        if self.truncation is not None:
            lo, hi = self.cdf(self.truncation[0]), self.cdf(self.truncation[1])
            u = lo + u * (hi - lo)
        frozen = self._frozen()
        out = -frozen.ppf(1.0 - u) if self.sign < 0 else frozen.ppf(u)
        out = np.asarray(out, dtype=float)
        if self.truncation is not None:
            # an open end of the range is never reached exactly
            low, high = self.truncation
            out = np.clip(out, np.nextafter(low, _INF), np.nextafter(high, -_INF))
        return out

    def extremes(self) -> tuple[float, float]:
        """The lowest and highest value a run can get: the inverse CDF at ``U_EDGE`` and ``1 - U_EDGE``
        (a grid's smallest and largest value, a fixed value twice)."""
        if self.kind == FIXED:
            return self.a, self.a
        if self.kind == "grid":
            return min(self.values), max(self.values)
        low, high = (float(v) for v in self.ppf(np.array([U_EDGE, 1.0 - U_EDGE])))
        return low, high

    def describe(self) -> str:
        """One line, e.g. ``uniform [-144, -96]`` (SI units)."""
        trunc = "" if self.truncation is None else f", truncated to [{self.truncation[0]:g}, {self.truncation[1]:g}]"
        if self.kind == FIXED:
            return f"{self.a:g}"
        if self.kind == "grid":
            return "grid [" + ", ".join(f"{v:g}" for v in self.values) + "]"
        if self.kind == "normal":
            return f"normal (mean {self.a:g}, std {self.b:g}{trunc})"
        if self.kind == "uniform":
            return f"uniform [{self.a:g}, {self.b:g}]{trunc}"
        return f"lognormal (median {self.a:g}, sigma {self.b:g}{trunc})"


@functools.lru_cache(maxsize=256)
def _frozen(kind: str, a: float, b: float) -> Any:
    """A frozen scipy.stats distribution, built once (building one costs more than evaluating it)."""
    if kind == "normal":
        return stats.norm(loc=a, scale=b)
    if kind == "uniform":
        return stats.uniform(loc=a, scale=b - a)
    return stats.lognorm(s=b, scale=abs(a))


def _relative_base(nominal: float | None, key: str) -> float:
    if nominal is None:
        raise ParameterError(f"The '{key}' key needs a nominal value; this quantity has none: give absolute "
                             "values instead")
    if nominal == 0.0:
        raise ParameterError(f"The '{key}' key is relative to the nominal value, which is 0 here; give "
                             "absolute values instead")
    return nominal


def _positive(table: Mapping[str, Any], name: str, where: str) -> float:
    value = number(table[name], f"{where}.{name}", "a positive number")
    if value <= 0:
        raise ParameterError(f"The '{where}.{name}' key must be a positive number. Got {table[name]!r} instead.")
    return value


def _one_of(table: Mapping[str, Any], names: tuple[str, str], where: str) -> str:
    given = [n for n in names if n in table]
    if len(given) != 1:
        raise ParameterError(f"The '{where}' distribution needs exactly one of '{names[0]}' and '{names[1]}'. "
                             f"Got {'both' if given else 'neither'} instead.")
    return given[0]


def _grid(table: Mapping[str, Any], where: str, nominal: float | None) -> tuple[float, ...]:
    name = _one_of(table, ("values", "relative"), where)
    raw = table[name]
    key = f"{where}.{name}"
    if not isinstance(raw, list) or not raw:
        raise ParameterError(f"The '{key}' key must be a non-empty list of numbers. Got {raw!r} instead.")
    values = [number(v, key, "a list of numbers") for v in raw]
    if name == "relative":
        base = _relative_base(nominal, key)
        values = [base * (1.0 + r) for r in values]
        if not all(math.isfinite(v) for v in values):
            raise ParameterError(f"The '{key}' values overflow the float range: the nominal value {base!r} "
                                 f"times (1 + r) for r in {raw!r}")
    if len(set(values)) != len(values):
        raise ParameterError(f"The '{key}' values must be distinct. Got {raw!r} instead.")
    return tuple(values)


def _build(table: Mapping[str, Any], kind: str, where: str, nominal: float | None) -> Distribution:
    if kind == "grid":
        return Distribution("grid", values=_grid(table, where, nominal))
    dist = _build_drawn(table, kind, where, nominal)
    if not (math.isfinite(dist.a) and math.isfinite(dist.b) and math.isfinite(dist.b - dist.a)):
        given = ", ".join(f"'{k}' = {table[k]!r}" for k in _KEYS[kind] if k in table and k != "truncate")
        raise ParameterError(f"The '{where}' {kind} distribution overflows the float range: {given} with the "
                             f"nominal value {nominal!r} give the parameters {dist.a!r} and {dist.b!r}; narrow it")
    return dist


def _build_drawn(table: Mapping[str, Any], kind: str, where: str, nominal: float | None) -> Distribution:
    if kind == "normal":
        mean = number(table["mean"], f"{where}.mean") if "mean" in table else nominal
        if mean is None:
            raise ParameterError(f"missing key '{where}.mean': this quantity has no nominal value")
        if _one_of(table, ("std", "relative"), where) == "std":
            return Distribution("normal", mean, _positive(table, "std", where))
        return Distribution("normal", mean, _positive(table, "relative", where)
                            * abs(_relative_base(nominal, f"{where}.relative")))
    if kind == "uniform":
        if "relative" in table:
            if "low" in table or "high" in table:
                raise ParameterError(f"The '{where}' distribution takes 'relative' or 'low' and 'high', not both.")
            r = _positive(table, "relative", where)
            base = _relative_base(nominal, f"{where}.relative")
            low, high = sorted((base * (1.0 - r), base * (1.0 + r)))
        else:
            for end in ("low", "high"):
                if end not in table:
                    raise ParameterError(f"missing key '{where}.{end}' (or give 'relative')")
            low, high = number(table["low"], f"{where}.low"), number(table["high"], f"{where}.high")
        if not low < high:
            raise ParameterError(f"The '{where}.low' key must be below '{where}.high'. Got {low:g} and {high:g} "
                                 "instead.")
        return Distribution("uniform", low, high)
    median = number(table["median"], f"{where}.median") if "median" in table else nominal
    if median is None:
        raise ParameterError(f"missing key '{where}.median': this quantity has no nominal value")
    if median == 0.0:
        raise ParameterError(f"The '{where}' lognormal distribution needs a non-zero median. Got 0 instead.")
    if "sigma" not in table:
        raise ParameterError(f"missing key '{where}.sigma' (the standard deviation of the logarithm)")
    return Distribution("lognormal", median, _positive(table, "sigma", where))


def _inside(dist: Distribution, valid: Range) -> bool:
    """True if the support of ``dist`` lies within ``valid`` (a lognormal's end at 0 is open)."""
    low, high = dist.support()
    low_open = dist.kind == "lognormal" and dist.sign > 0
    high_open = dist.kind == "lognormal" and dist.sign < 0
    if low == -_INF:
        low_ok = valid.low == -_INF
    elif low_open:
        low_ok = low >= valid.low
    else:
        low_ok = low > valid.low if valid.low_open else low >= valid.low
    if high == _INF:
        high_ok = valid.high == _INF
    elif high_open:
        high_ok = high <= valid.high
    else:
        high_ok = high < valid.high if valid.high_open else high <= valid.high
    return low_ok and high_ok


def parse_distribution(value: Any, where: str, nominal: float | None, valid: Range) -> Distribution:
    """A quantity's distribution from its TOML value, checked against its valid range.

    Parameters
    ----------
    value : number or table
        A fixed value, or a table as in the module docstring.
    where : str
        The quantity's key in the file (e.g. ``campaign.uncertain.hydrodynamics.KM``), quoted in errors.
    nominal : float or None
        The nominal value (a parameter's value in the base set), or None (a fault: no nominal).
    valid : Range
        The quantity's valid range.

    Raises
    ------
    ParameterError
        Naming the key, what was expected and what was found; in particular for a distribution whose
        support leaves ``valid`` without ``truncate = true``.
    """
    if not isinstance(value, Mapping):
        fixed = number(value, where, f"a number in {valid.text()} or a distribution table")
        if not valid.contains(fixed):
            raise ParameterError(f"The '{where}' value must be in {valid.text()}. Got {value!r} instead.")
        return Distribution(FIXED, fixed, fixed)
    kind = value.get("distribution")
    if kind not in KINDS:
        raise ParameterError(f"The '{where}.distribution' key must be one of {list(KINDS)}. Got {kind!r} instead.")
    check_keys(value, ("distribution", *_KEYS[kind]), where)
    truncate = value.get("truncate", False)
    if not isinstance(truncate, bool):
        raise ParameterError(f"The '{where}.truncate' key must be true or false. Got {truncate!r} instead.")
    dist = _build(value, kind, where, nominal)
    if kind == "grid":
        bad = [v for v in dist.values if not valid.contains(v)]
        if bad:
            raise ParameterError(f"The '{where}' grid value {bad[0]:g} leaves the valid range {valid.text()}.")
        return dist
    low, high = dist.support()
    if _inside(dist, valid):
        return dist
    if not truncate:
        support = Range(low, high, low_open=dist.kind == "lognormal", high_open=dist.kind == "lognormal").text()
        raise ParameterError(f"The '{where}' {dist.describe()} distribution has values in {support}, outside the "
                             f"valid range {valid.text()}; narrow it, or add 'truncate = true' to truncate it to "
                             "the range")
    bounds = (max(low, valid.low), min(high, valid.high))
    share = float(dist.cdf(bounds[1]) - dist.cdf(bounds[0]))
    if not bounds[0] < bounds[1] or not share > 1e-9:
        raise ParameterError(f"The '{where}' {dist.describe()} distribution has no probability within the valid "
                             f"range {valid.text()}; it cannot be truncated to it")
    return Distribution(kind, dist.a, dist.b, truncation=bounds)
