"""Checks of user input: each raises ParameterError naming the key or argument, what was expected
and what was found.

* The one validator of the toolkit's TOML files (parameter sets, settings, mission plans, campaigns):
  a table's keys are described by :class:`Field` entries (type, range, unit, default), and
  :func:`check_keys` (unknown and missing keys), :func:`check_value` (types, ranges, choices, with the
  hint that angles are in rad) and :func:`check_table` (both, for a table of plain values) check a
  table against them. Each kind of file keeps the words its users know (:class:`Wording`):
  ``The 'mpc.horizon' setting must be in [1, 1000]. Got 0 instead.``
* Argument checks of the public API: :func:`check_finite`, :func:`check_positive`, :func:`check_vector`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from plant.errors import ParameterError

HUGE_DIGITS = 30
"""An integer of more than this many digits is named by its length in messages, not printed."""

ANGLE_HINT = " (angles are in rad, not degrees)"
"""Added to the range error of a value in rad: 25.0 for a glide angle was meant in degrees."""


def range_text(low: float, high: float, low_open: bool, unit: str) -> str:
    """An allowed range as messages write it: ``"(0.0, inf] m"``, ``"[1, 1000]"``."""
    low_text = "-inf" if low == -math.inf else repr(low)
    high_text = "inf" if high == math.inf else repr(high)
    return f"{'(' if low_open else '['}{low_text}, {high_text}]" + (f" {unit}" if unit else "")


@dataclass(frozen=True)
class Field:
    """One key of a TOML table and what its value must be.

    Attributes
    ----------
    name : str
        The key within its table.
    kind : type
        ``float`` (a number; a TOML integer is taken as a float), ``int``, ``bool``, or ``str``: one
        of ``choices``, or any non-empty string when there are none.
    low, high : float
        Allowed range ``[low, high]`` of a number (``(low, high]`` with ``low_open``); the value must
        also be finite.
    unit : str
        SI unit of a number, named in messages. A unit in rad (``"rad"``, ``"rad/s"``) marks an
        angle: its range error adds :data:`ANGLE_HINT`.
    required : bool
        Whether a table must give the key; ``default`` stands in for a missing optional one.
    default : Any
    choices : tuple of str
    doc : str
        One-line description, named in range errors where the file's :class:`Wording` says so.
    """

    name: str
    kind: type = float
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    unit: str = ""
    required: bool = True
    default: Any = None
    choices: tuple[str, ...] = ()
    doc: str = ""

    @property
    def allowed(self) -> str:
        """The range as messages write it (:func:`range_text`)."""
        return range_text(self.low, self.high, self.low_open, self.unit)

    @property
    def angle(self) -> bool:
        """Whether the value is an angle in rad (or a rate of one)."""
        return self.unit.startswith("rad")


@dataclass(frozen=True)
class Wording:
    """The words one kind of file uses in its messages.

    Attributes
    ----------
    noun : str
        What a key is called after its quoted name: ``"parameter"``, ``"setting"`` or ``"key"``
        (``The 'mpc.horizon' setting must be ...``).
    missing : str
        The same in ``unknown key '...'`` and ``missing key '...'``.
    option : str
        The noun of a key with choices, when it differs (parameter files: ``"option"``).
    describe : bool
        Range errors name the field's ``doc`` after the noun (parameter files).
    whole : bool
        An integer is "a whole number", and its range errors say so (campaign files).
    choices : {"list", "quoted", "plain"}
        How the allowed choices are written: ``['a', 'b']``, ``'a', 'b'`` or ``a, b``.
    bare : bool
        Range, choice and true-or-false errors name the key alone (``'start.rest' must be ...``),
        after the place the caller names, if any; type errors keep the full subject (mission plans).
    """

    noun: str = "key"
    missing: str = "key"
    option: str = ""
    describe: bool = False
    whole: bool = False
    choices: str = "list"
    bare: bool = False

    def choice_list(self, choices: Sequence[str]) -> str:
        """``choices`` as this wording writes them."""
        if self.choices == "quoted":
            return ", ".join(repr(c) for c in choices)
        if self.choices == "plain":
            return ", ".join(choices)
        return repr(list(choices))


KEYS = Wording()
"""The plain wording: ``The 'campaign.runs' key must be ...``."""


def _shown(value: Any) -> str:
    """``repr(value)``, or the length of a huge integer."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10 ** HUGE_DIGITS:
        return f"an integer of {len(str(abs(value)))} digits"
    return repr(value)


def _join(where: str, name: str) -> str:
    return f"{where}.{name}" if where else name


def check_value(field: Field, value: Any, key: str, words: Wording = KEYS, *, place: str = "") -> Any:
    """``value`` checked against ``field``: a float, int, bool or str as ``field.kind`` says.

    Parameters
    ----------
    field : Field
    value : Any
        The value a TOML table gives for the key.
    key : str
        The full key, as messages name it (``"mpc.horizon"``, ``"legs[2].speed"``).
    words : Wording
        The file's words.
    place : str
        Where the key sits, for a bare wording (``"legs[2] (inspect)"``): its range, choice and
        true-or-false errors then read ``legs[2] (inspect): 'speed' must be ...``.

    Raises
    ------
    ParameterError
        ``The '<key>' <noun> must be <what>. Got <value> instead.``, the range with its unit, and
        :data:`ANGLE_HINT` for an angle out of range.
    """
    subject = f"The '{key}' {words.noun}"
    said = (f"{place}: '{field.name}'" if place else f"'{key}'") if words.bare else subject
    if field.kind is bool:
        if not isinstance(value, bool):
            raise ParameterError(f"{said} must be true or false. Got {value!r} instead.")
        return value
    if field.kind is str:
        if field.choices:
            if not isinstance(value, str) or value not in field.choices:
                chosen = said if words.bare or not words.option else f"The '{key}' {words.option}"
                raise ParameterError(f"{chosen} must be one of {words.choice_list(field.choices)}. "
                                     f"Got {value!r} instead.")
        elif not isinstance(value, str) or not value:
            raise ParameterError(f"{said} must be a non-empty string. Got {value!r} instead.")
        return value
    integer = field.kind is int
    kind = ("a whole number" if words.whole else "an integer") if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
        raise ParameterError(f"{subject} must be {kind} in {field.allowed}. "
                             f"Got {value!r} ({type(value).__name__}) instead.")
    try:
        number = int(value) if integer else float(value)
    except OverflowError:
        raise ParameterError(f"{subject} must be {kind} in {field.allowed}. Got an integer too large for a "
                             f"float ({len(str(abs(value)))} digits) instead.") from None
    too_low = number <= field.low if field.low_open else number < field.low
    if (not integer and not math.isfinite(number)) or too_low or number > field.high:
        doc = f" ({field.doc})" if words.describe and field.doc else ""
        whole = f"{kind} " if integer and words.whole else ""
        hint = ANGLE_HINT if field.angle else ""
        raise ParameterError(f"{said}{doc} must be {whole}in {field.allowed}{hint}. Got {_shown(value)} instead.")
    return number


def check_keys(table: Mapping[str, Any], names: Sequence[str], where: str = "", words: Wording = KEYS, *,
               required: Sequence[str] = (), place: str = "", expected: str | None = None,
               renamed: Mapping[str, str] | None = None) -> None:
    """Refuse an unknown key of ``table`` (the first in sorted order), then a missing required one.

    Parameters
    ----------
    table : mapping
    names : sequence of str
        The keys the table may hold, in the order messages list them.
    where : str
        The table's own key (``"mpc.osqp"``; ``""`` at the top of a file): keys are named ``where.key``.
    words : Wording
    required : sequence of str
        The keys the table must hold, checked in this order.
    place : str
        Where the table sits (``"legs[2] (inspect)"``): messages then start with it and name the key alone.
    expected : str, optional
        What follows an unknown key in its message; by default ``"; expected one of: <names>"``.
    renamed : mapping of str to str, optional
        Keys of earlier files (full keys) and where their values live now, named in the message.
    """
    lead = f"{place}: " if place else ""
    unknown = sorted(set(table) - set(names))
    if unknown:
        key = _join(where, unknown[0])
        moved = f" (now '{renamed[key]}')" if renamed and key in renamed else ""
        tail = f"; expected one of: {', '.join(names)}" if expected is None else expected
        raise ParameterError(f"{lead}unknown {words.missing} '{unknown[0] if place else key}'{moved}{tail}")
    for name in required:
        if name not in table:
            raise ParameterError(f"{lead}missing {words.missing} '{name if place else _join(where, name)}'")


def check_table(table: Mapping[str, Any], fields: Sequence[Field], where: str = "", words: Wording = KEYS, *,
                place: str = "", expected: str | None = None) -> dict[str, Any]:
    """The values of a table of plain keys (numbers, booleans, strings): unknown and missing keys
    refused (:func:`check_keys`), each value checked (:func:`check_value`), defaults filled in.

    Returns
    -------
    dict
        Every field's value by name, in ``fields`` order.
    """
    check_keys(table, [f.name for f in fields], where, words, required=[f.name for f in fields if f.required],
               place=place, expected=expected)
    return {f.name: check_value(f, table[f.name], _join(where, f.name), words, place=place)
            if f.name in table else f.default for f in fields}


def check_mapping(value: Any, key: str) -> Mapping[str, Any]:
    """``value`` if it is a table (a TOML table or inline table); ParameterError naming ``key`` otherwise."""
    if not isinstance(value, Mapping):
        raise ParameterError(f"'{key}' must be a table, got {type(value).__name__}")
    return value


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
