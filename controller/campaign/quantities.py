"""The quantities a campaign sets or samples, by name.

- Plant parameters, by their names in the parameter set (``hydrodynamics.KM``, ``elevator.KM_delta``,
  ...: :func:`plant.params.parameter_specs`), with the parameter's valid range; any parameter the set
  has is sampleable, so new ones (currents, a density gradient) need no code here. By default a
  parameter is a model error: the plant gets the sampled value, the controllers keep the base set's.
  With ``known_to_controller = true`` it is a design change: the controllers' model has it too.
- Faults and disturbances (:data:`FAULTS`), named ``faults.<name>`` or ``faults.<group>.<name>``:
  measurement-noise scale, sensor dropouts, a pitch-moment burst, an elevator stuck at an angle from a
  time on, a piston slowed to a fraction of its speed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from controller.campaign.distributions import Distribution, Range, parse_distribution
from plant.errors import ParameterError
from plant.params import Params, parameter_specs
from plant.validate import Field, check_keys, check_value

_INF = math.inf

FAULT_PREFIX = "faults"
"""First part of the name of every fault quantity."""


@dataclass(frozen=True)
class FaultSpec:
    """One fault quantity: its unit, valid range and meaning."""

    unit: str
    valid: Range
    doc: str


FAULTS: dict[str, dict[str, FaultSpec]] = {
    "": {
        "noise_scale": FaultSpec("-", Range(0.0), "factor on the noise standard deviation of every measured "
                                                        "output (the controller's filter keeps its own)"),
        "dropout": FaultSpec("-", Range(0.0, 1.0, high_open=True), "probability that a measured value is missing "
                                                                   "at a step (a sensor dropout)"),
    },
    "pitch_burst": {
        "start": FaultSpec("s", Range(0.0), "start of the pitch-moment burst"),
        "duration": FaultSpec("s", Range(0.0, low_open=True), "length of the burst"),
        "moment_coefficient": FaultSpec("kg", Range(), "added to hydrodynamics.KM0 during the burst: a pitch "
                                                       "moment of this times V^2 (N m)"),
    },
    "stuck_elevator": {
        "time": FaultSpec("s", Range(0.0), "from this time on the elevator command is stuck"),
        "angle": FaultSpec("rad", Range(), "the angle it is stuck at (within the elevator's angle limit)"),
    },
    "slow_piston": {
        "time": FaultSpec("s", Range(0.0), "from this time on the piston drive is slowed"),
        "fraction": FaultSpec("-", Range(0.0, 1.0), "share of the commanded piston speed it then delivers"),
    },
}
"""Fault quantities by group (``""``: ungrouped) and name: a group's quantities are given together."""


@dataclass(frozen=True)
class Quantity:
    """A quantity the campaign sets (fixed) or samples.

    Attributes
    ----------
    name : str
        Its name and row column: a parameter name (``hydrodynamics.KM``) or ``faults.<...>``.
    key : str
        Its key in the campaign file, quoted in errors (``campaign.uncertain.hydrodynamics.KM``).
    unit : str
        SI unit.
    distribution : Distribution
    nominal : float or None
        The base parameter set's value (None for a fault).
    known_to_controller : bool
        A parameter the controllers' model has too (a design change, not a model error).
    """

    name: str
    key: str
    unit: str
    distribution: Distribution
    nominal: float | None = None
    known_to_controller: bool = False

    @property
    def is_parameter(self) -> bool:
        return not self.name.startswith(FAULT_PREFIX + ".")

    @property
    def varies(self) -> bool:
        """True if the value differs between runs (a distribution or a grid)."""
        return self.distribution.kind != "fixed"


_KNOWN = Field("known_to_controller", bool, required=False, default=False)


def _known(table: Any, where: str) -> tuple[Any, bool]:
    """Split ``known_to_controller`` off a quantity table."""
    if not isinstance(table, Mapping) or "known_to_controller" not in table:
        return table, False
    known = check_value(_KNOWN, table["known_to_controller"], f"{where}.known_to_controller")
    return {k: v for k, v in table.items() if k != "known_to_controller"}, known


def parameter_quantities(table: Any, params: Params, where: str = "campaign.uncertain") -> list[Quantity]:
    """The ``[uncertain]`` table: ``{section: {key: number or distribution}}`` (or ``{"section.key": ...}``).

    Raises
    ------
    ParameterError
        For a name the base parameter set does not have, a parameter named twice (quoted and in its
        section's table), or a bad distribution.
    """
    if not isinstance(table, Mapping):
        raise ParameterError(f"The '{where}' key must be a table of parameter sections. Got {table!r} instead.")
    specs = {s.name: s for s in parameter_specs(params)}
    sections = sorted({s.section for s in specs.values()})
    entries: list[tuple[str, Any]] = []
    places: dict[str, str] = {}  # each parameter's place in the file, to name both of one given twice

    def add(name: str, value: Any, place: str) -> None:
        if name in places:
            raise ParameterError(f"The parameter '{name}' is given twice: as {places[name]} and as {place}; "
                                 "give it once")
        places[name] = place
        entries.append((name, value))

    for section, body in table.items():
        if section in specs:  # a quoted "section.key"
            add(section, body, f"'{where}.\"{section}\"'")
            continue
        if section not in sections:
            raise ParameterError(f"unknown parameter section '{where}.{section}' of the '{params.name}' set; "
                                 f"expected one of: {', '.join(sections)}")
        if not isinstance(body, Mapping):
            raise ParameterError(f"The '{where}.{section}' key must be a table of parameters. Got {body!r} instead.")
        for key, value in body.items():
            add(f"{section}.{key}", value, f"'{key}' in [{where}.{section}]")
    out = []
    for name, value in entries:
        key = f"{where}.{name}"
        if name not in specs:
            section = name.partition(".")[0]
            known = [s.key for s in specs.values() if s.section == section]
            raise ParameterError(f"unknown parameter '{key}': the '{params.name}' set has no '{name}'; "
                                 f"'{section}' has: {', '.join(known)}")
        spec = specs[name]
        value, known_flag = _known(value, key)
        valid = Range(spec.low, spec.high, spec.low_open, False, spec.unit)
        out.append(Quantity(name, key, spec.unit, parse_distribution(value, key, spec.value, valid), spec.value,
                            known_flag))
    return out


def fault_quantities(table: Any, params: Params, where: str = "campaign.faults") -> list[Quantity]:
    """The ``[faults]`` table: ungrouped faults and fault groups (see :data:`FAULTS`).

    Raises
    ------
    ParameterError
        For an unknown fault, a group with a missing quantity, or a bad distribution.
    """
    if not isinstance(table, Mapping):
        raise ParameterError(f"The '{where}' key must be a table. Got {table!r} instead.")
    allowed = (*FAULTS[""], *(g for g in FAULTS if g))
    check_keys(table, allowed, where)
    out = []
    for name, value in table.items():
        if name in FAULTS[""]:
            out.append(_fault(name, FAULTS[""][name], value, f"{where}.{name}"))
            continue
        group = FAULTS[name]
        key = f"{where}.{name}"
        if not isinstance(value, Mapping):
            raise ParameterError(f"The '{key}' key must be a table of {', '.join(group)}. Got {value!r} instead.")
        check_keys(value, tuple(group), key)
        for member, spec in group.items():
            if member not in value:
                raise ParameterError(f"missing key '{key}.{member}' ({spec.doc}, {spec.unit})")
            if name == "stuck_elevator" and member == "angle":
                limit = params.elevator.max_angle if params.elevator is not None else 0.0
                spec = FaultSpec(spec.unit, Range(-limit, limit, unit="rad"), spec.doc)
            out.append(_fault(f"{name}.{member}", spec, value[member], f"{key}.{member}"))
    if "stuck_elevator" in table and params.elevator is None:
        raise ParameterError(f"The '{where}.stuck_elevator' fault needs a vehicle with an elevator. "
                             f"Got a {params.kind} parameter set (no elevator) instead.")
    return out


def _fault(name: str, spec: FaultSpec, value: Any, key: str) -> Quantity:
    valid = Range(spec.valid.low, spec.valid.high, spec.valid.low_open, spec.valid.high_open, spec.unit)
    if isinstance(value, Mapping) and "known_to_controller" in value:
        raise ParameterError(f"unknown key '{key}.known_to_controller': faults are never known to the controller")
    return Quantity(f"{FAULT_PREFIX}.{name}", key, spec.unit, parse_distribution(value, key, None, valid))
