"""Mission plans: a start and a list of legs, read from TOML (SI units, angles in rad).

::

    name = "survey"

    [start]
    depth = 0.0          # m
    rest = true          # suspended at rest, neutral buoyancy (false: in the first leg's steady glide)

    [envelope]
    top = 0.0            # m: the shallowest depth the vehicle may reach (soft)
    bottom = 60.0        # m: the deepest

    [[legs]]
    kind = "glide"       # dive/climb cycles between two depths, elevator sign scheduled
    cycles = 2
    shallow_depth = 5.0
    deep_depth = 50.0
    glide_angle = 0.4363

    [[legs]]
    kind = "descend"     # a dive to a depth
    depth = 30.0

    [[legs]]
    kind = "inspect"     # level flight on the thrusters: depth, speed, distance, optional pitch
    depth = 30.0
    speed = 1.0
    distance = 200.0

    [[legs]]
    kind = "hover"       # depth hold by the piston for a duration, timed once settled
    depth = 30.0
    duration = 120.0

    [[legs]]
    kind = "surface"     # a climb to the top of the envelope

Every leg may set ``timeout`` (s); by default it is derived from the leg (see :data:`TIMEOUT_MARGIN`).
A leg that cannot complete ends the mission with a clear status. :func:`load_plan` refuses unknown
kinds or keys, wrong types and out-of-range values naming the leg and key; what needs the vehicle
(depths within the envelope, reachable speeds and glides) is checked when the plan is flown
(:class:`controller.missions.plan_flight.PlanMission`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from controller.modes.legs import LEG_KINDS, MAX_DEPTH
from controller.modes.mode import PlanKey
from plant.errors import ParameterError
from plant.toml_files import read_toml
from plant.validate import range_text, toml_number

TIMEOUT_MARGIN = 2.0
"""A leg's default timeout is this many times its expected duration, plus :data:`TIMEOUT_SLACK`."""
TIMEOUT_SLACK = 300.0
"""s added to every default timeout (settling, turns)."""

_COMMON = (PlanKey("timeout", float, 0.0, 1e6, True, "s", False, None),)
"""The keys every leg takes besides its kind's (:attr:`controller.modes.mode.LegKind.keys`)."""


@dataclass(frozen=True)
class Leg:
    """One leg of a plan.

    Attributes
    ----------
    index : int
        Position in the plan (0-based), as messages and logs name it (``legs[index]``).
    kind : str
        One of :data:`controller.modes.legs.LEG_KINDS`.
    values : dict of str to float
        The leg's keys (SI units), defaults filled in; ``timeout`` is None until derived.
    """

    index: int
    kind: str
    values: dict[str, Any]

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    def get(self, key: str, default: Any = None) -> Any:
        return self.values.get(key, default)

    @property
    def label(self) -> str:
        """``legs[2] (inspect)``: how messages name the leg."""
        return f"legs[{self.index}] ({self.kind})"


@dataclass(frozen=True)
class MissionPlan:
    """A start, an envelope and legs.

    Attributes
    ----------
    name : str
    source : str
        Where the plan came from, quoted in messages.
    start_depth : float
        m.
    start_at_rest : bool
        Start suspended at rest with neutral buoyancy (else in the first leg's steady glide).
    envelope : tuple of float
        ``(top, bottom)`` depths (m) of the soft depth envelope.
    legs : tuple of Leg
    """

    name: str
    source: str
    start_depth: float
    start_at_rest: bool
    envelope: tuple[float, float]
    legs: tuple[Leg, ...] = field(default_factory=tuple)

    def error(self, leg: Leg | None, key: str, message: str) -> ParameterError:
        """A :class:`ParameterError` naming the plan, the leg and the key."""
        where = f"{leg.label}: " if leg is not None else ""
        return ParameterError(f"{self.source}: {where}'{key}' {message}")


def _table(value: Any, where: str, source: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ParameterError(f"{source}: '{where}' must be a table. Got {type(value).__name__} instead.")
    return value


def _leg(index: int, table: dict[str, Any], source: str) -> Leg:
    where = f"legs[{index}]"
    kind = table.get("kind")
    if not isinstance(kind, str) or kind not in LEG_KINDS:
        raise ParameterError(f"{source}: {where}: 'kind' must be one of {', '.join(LEG_KINDS)}. Got {kind!r} instead.")
    label = f"{where} ({kind})"
    spec = LEG_KINDS[kind].keys + _COMMON
    names = [s[0] for s in spec]
    unknown = sorted(set(table) - set(names) - {"kind"})
    if unknown:
        article = "an" if kind[0] in "aeiou" else "a"
        raise ParameterError(f"{source}: {label}: unknown key '{unknown[0]}'; {article} {kind} leg takes: "
                             f"{', '.join(names)}")
    values: dict[str, Any] = {}
    for name, kind_, low, high, low_open, unit, required, default in spec:
        if name not in table:
            if required:
                raise ParameterError(f"{source}: {label}: missing key '{name}'")
            values[name] = default
            continue
        allowed = range_text(low, high, low_open, unit)
        number = toml_number(table[name], f"{where}.{name}", "key", allowed, integer=kind_ is int)
        too_low = number <= low if low_open else number < low
        if (isinstance(number, float) and not math.isfinite(number)) or too_low or number > high:
            hint = " (angles are in rad, not degrees)" if unit == "rad" else ""
            raise ParameterError(f"{source}: {label}: '{name}' must be in {allowed}{hint}. "
                                 f"Got {table[name]!r} instead.")
        values[name] = number
    for upper, lower in LEG_KINDS[kind].ordered:
        if not values[upper] < values[lower]:
            raise ParameterError(f"{source}: {label}: '{upper}' must be below '{lower}'. Got "
                                 f"{values[upper]!r} and {values[lower]!r} m (reversed).")
    return Leg(index, kind, values)


def plan_from_dict(data: Any, source: str = "<dict>") -> MissionPlan:
    """Validate a parsed plan (see the module docstring for the layout).

    Raises
    ------
    ParameterError
        Naming the leg and key of anything unknown, missing, of the wrong type or out of range.
    """
    if not isinstance(data, dict):
        raise ParameterError(f"{source}: a mission plan must be a table. Got {type(data).__name__} instead.")
    unknown = sorted(set(data) - {"name", "start", "envelope", "legs"})
    if unknown:
        raise ParameterError(f"{source}: unknown key '{unknown[0]}'; a plan takes: name, start, envelope, legs")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise ParameterError(f"{source}: 'name' must be a non-empty string. Got {name!r} instead.")
    start = _table(data.get("start", {}), "start", source)
    bad = sorted(set(start) - {"depth", "rest"})
    if bad:
        raise ParameterError(f"{source}: unknown key 'start.{bad[0]}'; [start] takes: depth, rest")
    depth = toml_number(start.get("depth", 0.0), "start.depth", "key", range_text(0.0, MAX_DEPTH, False, "m"))
    if not 0.0 <= depth <= MAX_DEPTH:
        raise ParameterError(f"{source}: 'start.depth' must be in {range_text(0.0, MAX_DEPTH, False, 'm')}. "
                             f"Got {depth!r} instead.")
    rest = start.get("rest", True)
    if not isinstance(rest, bool):
        raise ParameterError(f"{source}: 'start.rest' must be true or false. Got {rest!r} instead.")
    envelope = _table(data.get("envelope", {}), "envelope", source)
    bad = sorted(set(envelope) - {"top", "bottom"})
    if bad:
        raise ParameterError(f"{source}: unknown key 'envelope.{bad[0]}'; [envelope] takes: top, bottom")
    legs_data = data.get("legs")
    if not isinstance(legs_data, list) or not legs_data:
        raise ParameterError(f"{source}: 'legs' must be a non-empty array of tables ([[legs]]). "
                             f"Got {legs_data!r} instead.")
    legs = tuple(_leg(i, _table(t, f"legs[{i}]", source), source) for i, t in enumerate(legs_data))
    deepest = max([leg.get("depth") or leg.get("deep_depth") or 0.0 for leg in legs] + [depth])
    limits = range_text(-10.0, MAX_DEPTH, False, "m")
    top = toml_number(envelope.get("top", 0.0), "envelope.top", "key", limits)
    bottom = toml_number(envelope.get("bottom", deepest + 10.0), "envelope.bottom", "key", limits)
    if not -10.0 <= top < bottom <= MAX_DEPTH:
        raise ParameterError(f"{source}: the envelope must satisfy -10 <= 'envelope.top' < 'envelope.bottom' <= "
                             f"{MAX_DEPTH:g} m. Got top {top!r}, bottom {bottom!r} instead.")
    plan = MissionPlan(name, source, float(depth), rest, (float(top), float(bottom)), legs)
    for leg in legs:
        for key in ("depth", "shallow_depth", "deep_depth"):
            value = leg.get(key)
            if value is not None and not top <= value <= bottom:
                raise plan.error(leg, key, f"{value:g} m lies outside the depth envelope [{top:g}, {bottom:g}] m")
    return plan


def load_plan(path: str | Path) -> MissionPlan:
    """Read and validate a mission plan file.

    Raises
    ------
    ParameterError
        If the file is missing, unreadable, not TOML, or any leg or key is invalid.
    """
    return plan_from_dict(read_toml(path, "mission plan"), str(path))
