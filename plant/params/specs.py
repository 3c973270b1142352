"""The numeric parameters of a set with their metadata, in the order of the CasADi parameter vector."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from plant.errors import ParameterError
from plant.params.fields import NUMBER, OPTION, TABLE, kind_of, unit_of
from plant.params.sections import Params
from plant.params.vehicles import VEHICLES, present_sections, vehicle

COEFFICIENT_FORM_UNITS = {"L": "kg/m", "D": "kg/m", "M": "kg"}
"""The dimensional factor of each force's coefficients that ``hydrodynamics.form = "coefficients"``
replaces by ``rho/2 * reference_area`` (``* reference_length`` for the moment)."""


@dataclass(frozen=True)
class ParameterSpec:
    """One numeric parameter of a set, with the metadata of its dataclass field.

    Attributes
    ----------
    name : str
        ``"section.key"``, as in the TOML file; a table cell is ``"section.key[row].column"`` (rows from 1).
    value : float
        Its value in the set (SI units).
    unit, description : str
        The unit follows the set's options (e.g. dimensionless coefficients with
        ``hydrodynamics.form = "coefficients"``).
    low, high : float
        Allowed range; ``low_open`` excludes ``low``.
    role, force : str
        See :func:`plant.params.fields.number` (``role == ROLE_COEFFICIENT`` for hydrodynamic coefficients).
    fitted, tunable : bool
    """

    name: str
    value: float
    unit: str
    description: str
    low: float
    high: float
    low_open: bool
    role: str
    force: str
    fitted: bool
    tunable: bool

    @property
    def section(self) -> str:
        return self.name.partition(".")[0]

    @property
    def key(self) -> str:
        return self.name.partition(".")[2]


def options(params: Params) -> dict[str, str]:
    """The structural options of a set, ``{"section.key": choice}``."""
    out = {}
    for sec in present_sections(params):
        section = getattr(params, sec)
        for f in dataclasses.fields(section):
            if kind_of(f) == OPTION:
                out[f"{sec}.{f.name}"] = str(getattr(section, f.name))
    return out


def coefficient_unit(unit: str, force: str, form: str) -> str:
    """The unit of a coefficient of ``force`` in ``form``: the dimensional unit, or with ``"coefficients"``
    the same with the force's dimensional factor (kg/m, kg) taken out (``"kg/m/rad"`` -> ``"1/rad"``)."""
    if form != "coefficients" or force not in COEFFICIENT_FORM_UNITS:
        return unit
    factor = COEFFICIENT_FORM_UNITS[force]
    rest = unit[len(factor):] if unit.startswith(factor) else unit.replace("kg", "", 1)
    rest = rest.strip()
    if not rest:
        return ""
    return "1" + rest if rest.startswith("/") else rest


def parameter_specs(params: Params) -> tuple[ParameterSpec, ...]:
    """Every numeric parameter of a set with its metadata, in section and field order (tables row by row)."""
    opts = options(params)
    form = opts.get("hydrodynamics.form", "dimensional")
    out = []
    for sec in present_sections(params):
        section = getattr(params, sec)
        for f in dataclasses.fields(section):
            m = f.metadata
            kind = kind_of(f)
            if kind == NUMBER:
                unit = unit_of(f, opts)
                if m["role"]:
                    unit = coefficient_unit(unit, m["force"], form)
                out.append(ParameterSpec(f"{sec}.{f.name}", float(getattr(section, f.name)), unit, m["doc"],
                                         m["low"], m["high"], m["low_open"], m["role"], m["force"], m["fitted"],
                                         m["tunable"]))
            elif kind == TABLE:
                for i, row in enumerate(getattr(section, f.name), start=1):
                    for c, value in zip(m["columns"], row):
                        out.append(ParameterSpec(f"{sec}.{f.name}[{i}].{c.name}", float(value), c.unit,
                                                 f"{c.doc} (row {i} of {f.name})", c.low, c.high, c.low_open,
                                                 "", "", False, c.tunable))
    return tuple(out)


def section_classes(kind: str) -> dict[str, type]:
    """The section dataclasses of a vehicle kind, ``{section name: class}``, in file order."""
    return dict(vehicle(kind).sections)


def field_of(name: str) -> tuple[type, dataclasses.Field, Any]:
    """The section class, field and (for a table cell) column of a parameter name of any kind.

    Raises
    ------
    ParameterError
        If no vehicle kind has a parameter of that name.
    """
    section, _, key = str(name).partition(".")
    classes = {sec: cls for v in VEHICLES.values() for sec, cls in v.sections.items()}
    if section not in classes:
        raise ParameterError(f"unknown parameter {name!r}: expected 'section.key' with a section among "
                             f"{', '.join(classes)}")
    base, bracket, cell = key.partition("[")
    fields = {f.name: f for f in dataclasses.fields(classes[section]) if kind_of(f) != OPTION}
    if base not in fields:
        raise ParameterError(f"unknown parameter {name!r}: section '{section}' has the keys {', '.join(fields)}")
    f = fields[base]
    if kind_of(f) == TABLE:
        column = cell.partition("].")[2] if bracket else ""
        by_name = {c.name: c for c in f.metadata["columns"]}
        if column not in by_name:
            raise ParameterError(f"unknown parameter {name!r}: a cell of the table '{section}.{base}' is named "
                                 f"'{section}.{base}[row].column' with a column among {', '.join(by_name)}")
        return classes[section], f, by_name[column]
    if bracket:
        raise ParameterError(f"unknown parameter {name!r}: '{section}.{base}' is a number, not a table")
    return classes[section], f, None
