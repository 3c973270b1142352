"""Metadata of the parameter dataclass fields: numbers, options and tables.

Every field of a parameter section carries its metadata (unit, range, description, role); the
loader, the validation messages, :func:`~plant.params.parameter_specs`, the FMU variables and
:func:`~plant.params.save_params` read it from there. Three kinds of field exist:

* a **number** (:func:`number`, :func:`coefficient`): one entry of the CasADi parameter vector
  ``p``; required in a file unless it has a default;
* an **option** (:func:`option`): a string among fixed choices that selects equations when the
  model is built (structural: not in ``p``);
* a **table** (:func:`table`): rows of numbers (e.g. depth and density); each cell is one entry of
  ``p``, named ``section.key[row].column``.

A default is either a constant or ``derived``: a function of the other values of the same section,
applied when the key is missing (documented beside the field).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

INF = math.inf

NUMBER, OPTION, TABLE = "number", "option", "table"
"""Kinds of parameter field."""

ROLE_COEFFICIENT = "coefficient"
"""Metadata role of a hydrodynamic coefficient (seed eqs 56-58, the pitch damping and the large-angle terms)."""

REQUIRED = object()
"""Marks a field without a default: a file must give it."""


def number(unit: str, low: float = -INF, high: float = INF, *, low_open: bool = False, doc: str = "",
           role: str = "", force: str = "", fitted: bool = False, tunable: bool = False,
           default: Any = REQUIRED, derived: Callable[[Mapping[str, Any]], float] | None = None,
           unit_by: Mapping[str, Mapping[str, str]] | None = None, not_fitted: str = "") -> Any:
    """A numeric dataclass field carrying its metadata.

    Parameters
    ----------
    unit : str
        SI unit of the value (:mod:`plant.units`).
    low, high : float
        Allowed range ``[low, high]`` (``(low, high]`` with ``low_open``).
    doc : str
        One-line description, quoted in messages, FMU variable descriptions and saved files.
    role : str
        :data:`ROLE_COEFFICIENT` for a hydrodynamic coefficient, ``""`` otherwise.
    force : {"L", "D", "M", ""}
        The force or moment a coefficient scales (lift, drag, pitching moment).
    fitted : bool
        Whether a steady-flow table identifies the coefficient (:mod:`plant.hydro.fit`).
    tunable : bool
        Whether the value may change after initialisation (FMU variability "tunable").
    default : float, optional
        Value of a missing key; without one (and without ``derived``) the key is required.
    derived : callable, optional
        ``derived(section_values) -> float``: the value of a missing key from the section's other values.
    unit_by : mapping, optional
        ``{"section.option": {choice: unit}}``: the unit when an option takes a choice (for example
        the elevator drag per rad squared with ``elevator.drag_form = "square"``).
    not_fitted : str
        Why a steady-flow table cannot identify a coefficient that is not fitted (said in fit output).
    """
    if default is REQUIRED and derived is None:
        kwargs: dict[str, Any] = {}
    else:
        kwargs = {"default": math.nan if derived is not None else float(default)}
    return field(metadata={"kind": NUMBER, "unit": unit, "low": low, "high": high, "low_open": low_open,
                           "doc": doc, "role": role, "force": force, "fitted": fitted, "tunable": tunable,
                           "optional": bool(kwargs), "derived": derived, "unit_by": dict(unit_by or {}),
                           "not_fitted": not_fitted}, **kwargs)


def coefficient(unit: str, low: float = -INF, high: float = INF, *, low_open: bool = False, doc: str, force: str,
                fitted: bool = True, **kwargs: Any) -> Any:
    """A hydrodynamic coefficient: tunable, scaling ``force``, fitted from tables unless said otherwise."""
    return number(unit, low, high, low_open=low_open, doc=doc, role=ROLE_COEFFICIENT, force=force,
                  fitted=fitted, tunable=True, **kwargs)


def option(choices: tuple[str, ...], default: str, *, doc: str) -> Any:
    """A structural option: one of ``choices`` (the first line of ``doc`` says what each selects)."""
    return field(default=default, metadata={"kind": OPTION, "choices": tuple(choices), "doc": doc,
                                            "optional": True, "tunable": False})


@dataclass(frozen=True)
class Column:
    """One column of a :func:`table` field."""

    name: str
    unit: str
    low: float = -INF
    high: float = INF
    low_open: bool = False
    tunable: bool = False
    doc: str = ""


def table(columns: tuple[Column, ...], *, doc: str, max_rows: int = 100) -> Any:
    """A table of numbers, one row per entry (``[[a, b], [c, d]]`` in TOML); empty by default."""
    return field(default=(), metadata={"kind": TABLE, "columns": tuple(columns), "doc": doc, "optional": True,
                                       "max_rows": max_rows, "tunable": False})


def kind_of(f: dataclasses.Field) -> str:
    """The kind of a parameter field (:data:`NUMBER`, :data:`OPTION` or :data:`TABLE`)."""
    return str(f.metadata["kind"])


def unit_of(f: dataclasses.Field, options: Mapping[str, str]) -> str:
    """The unit of a number field given the set's option values (``{"section.key": choice}``)."""
    unit = str(f.metadata["unit"])
    for name, by_choice in f.metadata.get("unit_by", {}).items():
        if options.get(name) in by_choice:
            unit = by_choice[options[name]]
    return unit
