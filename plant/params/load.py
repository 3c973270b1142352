"""Building and validating parameter sets from TOML documents and nested mappings."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from plant.errors import ParameterError
from plant.params.fields import NUMBER, OPTION, kind_of
from plant.params.sections import OPTIONAL_SECTIONS, Ballast, Params, Piston, SlidingMass
from plant.params.vehicles import KINDS, present_sections, vehicle, vehicle_of
from plant.toml_files import read_toml, tomllib
from plant.validate import Field, Wording, check_keys, check_mapping, check_value

PRESETS: tuple[str, ...] = KINDS
"""Names of the parameter sets shipped with the package: one per vehicle, named by its kind."""


WORDS = Wording(noun="parameter", option="option", describe=True, choices="quoted")
"""How a parameter file's messages name a key: ``The 'body.moving_mass' parameter (moving mass) must be in ...``."""

_NAME = Field("name", str)


def _number(key: str, value: Any, meta: Mapping[str, Any]) -> float:
    """``value`` as a float within the range of a number's (or a column's) metadata; ParameterError naming ``key``."""
    check = Field(key.rpartition(".")[2], float, meta["low"], meta["high"], meta["low_open"], str(meta["unit"]),
                  doc=meta["doc"])
    return float(check_value(check, value, key, WORDS))


def _table(key: str, value: Any, meta: Mapping[str, Any]) -> tuple[tuple[float, ...], ...]:
    columns = meta["columns"]
    shape = "[" + ", ".join(c.name for c in columns) + "]"
    if not isinstance(value, (list, tuple)):
        raise ParameterError(f"The '{key}' parameter must be a list of rows {shape}. "
                             f"Got {value!r} ({type(value).__name__}) instead.")
    if len(value) > meta["max_rows"]:
        raise ParameterError(f"The '{key}' parameter may have at most {meta['max_rows']} rows. "
                             f"Got {len(value)} instead.")
    rows = []
    for i, row in enumerate(value, start=1):
        if not isinstance(row, (list, tuple)) or len(row) != len(columns):
            raise ParameterError(f"Row {i} of the '{key}' parameter must be {shape} ({len(columns)} numbers). "
                                 f"Got {row!r} instead.")
        cells = []
        for c, cell in zip(columns, row):
            meta_c = {"low": c.low, "high": c.high, "low_open": c.low_open, "unit": c.unit, "doc": c.doc}
            cells.append(_number(f"{key}[{i}].{c.name}", cell, meta_c))
        rows.append(tuple(cells))
    return tuple(rows)


def _build_section(cls: type, table: Any, section: str) -> Any:
    table = check_mapping(table, section)
    fields = dataclasses.fields(cls)
    check_keys(table, [f.name for f in fields], section, WORDS,
               required=[f.name for f in fields if not f.metadata["optional"]])
    values: dict[str, Any] = {}
    derived = []
    for f in fields:
        key = f"{section}.{f.name}"
        kind = kind_of(f)
        if f.name not in table:
            if f.metadata.get("derived") is not None:
                derived.append(f)
            else:
                values[f.name] = f.default
            continue
        value = table[f.name]
        if kind == NUMBER:
            values[f.name] = _number(key, value, f.metadata)
        elif kind == OPTION:
            values[f.name] = check_value(Field(f.name, str, choices=f.metadata["choices"]), value, key, WORDS)
        else:
            values[f.name] = _table(key, value, f.metadata)
    for f in derived:  # in field order, so a derived value may use one derived before it
        try:
            value = f.metadata["derived"](values)
        except (ArithmeticError, KeyError):
            value = math.nan
        values[f.name] = _number(f"{section}.{f.name}", value, f.metadata | {
            "doc": f"{f.metadata['doc']}, derived from the section's other values when the key is missing; "
                   "give it explicitly"})
    return cls(**values)


def _ordered(low_key: str, low: float, high_key: str, high: float) -> None:
    if not low < high:
        raise ParameterError(f"The '{low_key}' parameter must be below '{high_key}'. "
                             f"Got {low_key} = {low!r}, {high_key} = {high!r} (limits reversed).")


def _check_consistency(p: Params) -> None:
    """Cross-field checks that one key's range cannot express."""
    h, env = p.hydrodynamics, p.environment
    _ordered("hydrodynamics.fit_speed_min", h.fit_speed_min, "hydrodynamics.fit_speed_max", h.fit_speed_max)
    if h.stall_angle + h.stall_width > math.pi / 2:
        raise ParameterError(f"The 'hydrodynamics.stall_angle' plus 'hydrodynamics.stall_width' must be at most "
                             f"pi/2 rad (the flow has separated by 90 deg). Got {h.stall_angle!r} + "
                             f"{h.stall_width!r} instead.")
    if h.fit_alpha_max > h.stall_angle:
        raise ParameterError(f"The 'hydrodynamics.fit_alpha_max' parameter must be at most "
                             f"'hydrodynamics.stall_angle' (eqs 56-58 hold over the fitted range). "
                             f"Got fit_alpha_max = {h.fit_alpha_max!r}, stall_angle = {h.stall_angle!r} instead.")
    if env.density_table:
        if env.density_gradient != 0.0:
            raise ParameterError("Give 'environment.density_table' or 'environment.density_gradient', not both. "
                                 f"Got a table of {len(env.density_table)} rows and a gradient of "
                                 f"{env.density_gradient!r} kg/m^4.")
        depths = [row[0] for row in env.density_table]
        for i in range(1, len(depths)):
            if not depths[i - 1] < depths[i]:
                raise ParameterError(f"The depths of 'environment.density_table' must increase. Got "
                                     f"{depths[i - 1]!r} m in row {i} then {depths[i]!r} m in row {i + 1}.")
    for sec in present_sections(p):
        section = getattr(p, sec)
        if isinstance(section, Piston):
            _ordered("piston.stroke_min", section.stroke_min, "piston.stroke_max", section.stroke_max)
            if not section.stroke_min <= 0.0 <= section.stroke_max:
                raise ParameterError("The piston stroke from 'piston.stroke_min' to 'piston.stroke_max' must "
                                     f"contain d_p = 0. Got [{section.stroke_min!r}, {section.stroke_max!r}] "
                                     "instead.")
        elif isinstance(section, SlidingMass):
            _ordered("sliding_mass.position_min", section.position_min,
                     "sliding_mass.position_max", section.position_max)
        elif isinstance(section, Ballast):
            _ordered("ballast.mass_min", section.mass_min, "ballast.mass_max", section.mass_max)


def params_from_dict(data: dict[str, Any], source: str = "<dict>") -> Params:
    """Build and validate a parameter set from a nested mapping (a parsed TOML document).

    Parameters
    ----------
    data : dict
        ``{"kind": ..., "name": ..., section: {key: value}}``, values in SI units. Keys with a
        default (:mod:`plant.params.sections`) may be left out.
    source : str
        Where the data came from, quoted in error messages.

    Returns
    -------
    HtauvParams or SlocumParams

    Raises
    ------
    ParameterError
        Naming the offending key, the expected range and the value found.
    """
    try:
        if not isinstance(data, dict):
            raise ParameterError(f"a parameter set must be a table, got {type(data).__name__}")
        entry = vehicle(data.get("kind"))
        sections = entry.sections
        names = ["kind", "name", *sections]
        check_keys(data, names, "", WORDS, required=[n for n in names if n not in OPTIONAL_SECTIONS])
        name = check_value(_NAME, data["name"], "name")
        built = {sec: _build_section(cls, data[sec], sec) for sec, cls in sections.items() if sec in data}
        params = entry.params_class(name=name, **built)
        _check_consistency(params)
        return params
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None


def load_params(name_or_path: str | Path) -> Params:
    """Load a preset by name (``"htauv"``, ``"slocum"``) or a TOML parameter file by path.

    Raises
    ------
    ParameterError
        If the preset is unknown, the file is missing or unreadable, is not valid TOML, or any
        value is invalid.
    """
    if isinstance(name_or_path, str) and name_or_path in PRESETS:
        source = f"preset '{name_or_path}'"
        text = resources.files("plant").joinpath("presets").joinpath(f"{name_or_path}.toml").read_text("utf-8")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:  # a shipped preset: never, unless the package is damaged
            raise ParameterError(f"{source}: not valid TOML: {exc}") from None
        return params_from_dict(data, source)
    if not Path(name_or_path).is_file():
        raise ParameterError(f"unknown parameter set '{name_or_path}': not a preset "
                             f"({', '.join(PRESETS)}) and no such file")
    return params_from_dict(read_toml(name_or_path, "parameter file"), str(name_or_path))


def params_to_dict(params: Params) -> dict[str, Any]:
    """The parameter set as the nested mapping :func:`params_from_dict` accepts (every key given)."""
    out: dict[str, Any] = {"kind": params.kind, "name": params.name}
    for sec in present_sections(params):
        out[sec] = dataclasses.asdict(getattr(params, sec))
    return out


def with_values(params: Params, values: Mapping[str, float]) -> Params:
    """A copy with numeric parameters changed by name, checked as a file's values are.

    Parameters
    ----------
    params : Params
    values : mapping of str to float
        New values by name: ``"hydrodynamics.KM"``, or a table cell ``"environment.density_table[2].density"``.

    Raises
    ------
    ParameterError
        For a name the set does not have, a value outside its field's range, or values that break a
        cross-field rule (a reversed stroke, a stall angle inside the fitted range, ...). The checks of
        :func:`replace_params` without rebuilding the set (a few tens of microseconds, not a millisecond).
    """
    sections: dict[str, dict[str, Any]] = {}
    try:
        for name, value in values.items():
            section, _, key = name.partition(".")
            base, bracket, cell = key.partition("[")
            if section not in present_sections(params):
                raise ParameterError(f"unknown parameter '{name}': the '{params.name}' set has no section '{section}'")
            fields = {f.name: f for f in dataclasses.fields(getattr(params, section))}
            f = fields.get(base)
            if f is None or kind_of(f) == OPTION or (kind_of(f) == NUMBER) == bool(bracket):
                raise ParameterError(f"unknown parameter '{name}' of the '{params.name}' set")
            changes = sections.setdefault(section, {})
            if kind_of(f) == NUMBER:
                changes[base] = _number(name, value, f.metadata)
                continue
            row_text, _, column = cell.partition("].")
            rows = [list(r) for r in changes.get(base, getattr(getattr(params, section), base))]
            columns = [c.name for c in f.metadata["columns"]]
            row = int(row_text) - 1 if row_text.isdigit() else -1
            if not 0 <= row < len(rows) or column not in columns:
                raise ParameterError(f"unknown parameter '{name}' of the '{params.name}' set")
            c = f.metadata["columns"][columns.index(column)]
            rows[row][columns.index(column)] = _number(name, value, {"low": c.low, "high": c.high,
                                                                     "low_open": c.low_open, "unit": c.unit,
                                                                     "doc": c.doc})
            changes[base] = tuple(tuple(r) for r in rows)
        out = dataclasses.replace(params, **{sec: dataclasses.replace(getattr(params, sec), **changes)
                                             for sec, changes in sections.items()})
        _check_consistency(out)
        return out
    except ParameterError as exc:
        raise ParameterError(f"modified '{params.name}': {exc}") from None


def replace_params(params: Params, **changes: dict[str, Any] | None) -> Params:
    """A copy with some values changed, validated again.

    Example: ``replace_params(p, body={"cg_z": 0.03})``. An optional section (``thruster``) absent
    from ``params`` is added from the values given; ``thruster=None`` removes it.
    """
    data = params_to_dict(params)
    sections = vehicle_of(params).sections
    for sec, values in changes.items():
        if sec not in sections:
            raise ParameterError(f"unknown section '{sec}'; expected one of: {', '.join(sections)}")
        if values is None:
            if sec not in OPTIONAL_SECTIONS:
                raise ParameterError(f"The section '{sec}' cannot be removed: only {sorted(OPTIONAL_SECTIONS)} "
                                     "are optional.")
            data.pop(sec, None)
            continue
        data.setdefault(sec, {}).update(values)
    return params_from_dict(data, f"modified '{params.name}'")
