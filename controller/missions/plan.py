"""Mission plans: a start and a list of legs, read from TOML (SI units, angles in rad).

::

    name = "survey"

    [start]
    depth = 0.0          # m
    rest = true          # suspended at rest, neutral buoyancy (false: in the first leg's steady glide)

    [envelope]
    top = 0.0            # m: the shallowest depth the vehicle may reach (soft; the surface or below)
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
kinds or keys, wrong types and out-of-range values naming the leg and key, more than :data:`MAX_LEGS`
legs, and a start or a leg depth outside the envelope; what needs the vehicle (reachable speeds and
glides, the water column over the envelope, the steps the legs' timeouts add up to) is checked when
the plan is flown (:class:`controller.missions.plan_flight.PlanMission`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from controller.modes.legs import LEG_KINDS, MAX_DEPTH
from controller.modes.mode import PlanKey
from plant.errors import ParameterError
from plant.toml_files import read_toml
from plant.validate import Field, Wording, check_keys, check_mapping, check_table, check_value

TIMEOUT_MARGIN = 2.0
"""A leg's default timeout is this many times its expected duration, plus :data:`TIMEOUT_SLACK`."""
TIMEOUT_SLACK = 300.0
"""s added to every default timeout (settling, turns)."""
MAX_LEGS = 200
"""Most legs of one plan: each leg's phases get their own trims and QPs, built before the run (about
0.3 s a phase), so a plan of thousands of legs would build for minutes before its first step."""

_COMMON = (PlanKey("timeout", float, 0.0, 1e6, True, "s", False, None),)
"""The keys every leg takes besides its kind's (:attr:`controller.modes.mode.LegKind.keys`)."""

WORDS = Wording(bare=True, choices="plain")
"""How a plan's messages name a key: ``legs[2] (inspect): 'speed' must be in (0.0, 10.0] m/s. Got 5.0
instead.``; a wrong type names the full key (``The 'legs[2].speed' key must be a number ...``)."""

_PLAN_KEYS = ("name", "start", "envelope", "legs")
_NAME = Field("name", str)
_START = (Field("depth", float, 0.0, MAX_DEPTH, False, "m", False, 0.0),
          Field("rest", bool, required=False, default=True))
_TOP = Field("top", float, 0.0, MAX_DEPTH, unit="m", required=False, default=0.0)
"""The envelope's shallowest depth (m): the surface or below (the vehicle cannot fly above the water)."""
_BOTTOM = Field("bottom", float, 0.0, MAX_DEPTH, low_open=True, unit="m", required=False)
"""The envelope's deepest depth (m); by default 10 m below the plan's deepest depth."""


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


def _leg(index: int, table: Any) -> Leg:
    where = f"legs[{index}]"
    table = check_mapping(table, where)
    kind = check_value(Field("kind", str, choices=tuple(LEG_KINDS)), table.get("kind"), f"{where}.kind", WORDS,
                       place=where)
    label = f"{where} ({kind})"
    fields = tuple(Field(*key) for key in LEG_KINDS[kind].keys + _COMMON)
    article = "an" if kind[0] in "aeiou" else "a"
    takes = f"; {article} {kind} leg takes: {', '.join(f.name for f in fields)}"
    values = check_table({k: v for k, v in table.items() if k != "kind"}, fields, where, WORDS, place=label,
                         expected=takes)
    for upper, lower in LEG_KINDS[kind].ordered:
        if not values[upper] < values[lower]:
            raise ParameterError(f"{label}: '{upper}' must be below '{lower}'. Got "
                                 f"{values[upper]!r} and {values[lower]!r} m (reversed).")
    return Leg(index, kind, values)


def plan_from_dict(data: Any, source: str = "<dict>") -> MissionPlan:
    """Validate a parsed plan (see the module docstring for the layout).

    Raises
    ------
    ParameterError
        Naming the leg and key of anything unknown, missing, of the wrong type or out of range.
    """
    try:
        plan = _plan(data, source)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
    top, bottom = plan.envelope
    if not top <= plan.start_depth <= bottom:
        raise ParameterError(f"{source}: 'start.depth' {plan.start_depth:g} m lies outside the depth envelope "
                             f"[{top:g}, {bottom:g}] m")
    for leg in plan.legs:
        for key in ("depth", "shallow_depth", "deep_depth"):
            value = leg.get(key)
            if value is not None and not top <= value <= bottom:
                raise plan.error(leg, key, f"{value:g} m lies outside the depth envelope [{top:g}, {bottom:g}] m")
    return plan


def _plan(data: Any, source: str) -> MissionPlan:
    """The plan's start, envelope and legs checked key by key (messages without the source)."""
    if not isinstance(data, dict):
        raise ParameterError(f"a mission plan must be a table. Got {type(data).__name__} instead.")
    check_keys(data, _PLAN_KEYS, "", WORDS, expected=f"; a plan takes: {', '.join(_PLAN_KEYS)}")
    name = check_value(_NAME, data.get("name", Path(source).stem), "name", WORDS)
    start = check_table(check_mapping(data.get("start", {}), "start"), _START, "start", WORDS,
                        expected="; [start] takes: depth, rest")
    envelope = check_mapping(data.get("envelope", {}), "envelope")
    check_keys(envelope, ("top", "bottom"), "envelope", WORDS, expected="; [envelope] takes: top, bottom")
    legs_data = data.get("legs")
    if not isinstance(legs_data, list) or not legs_data:
        raise ParameterError(f"'legs' must be a non-empty array of tables ([[legs]]). Got {legs_data!r} instead.")
    if len(legs_data) > MAX_LEGS:
        raise ParameterError(f"'legs' may hold at most {MAX_LEGS} legs (each leg's phases are trimmed and get "
                             f"their own QP before the run). Got {len(legs_data)} instead.")
    legs = tuple(_leg(i, t) for i, t in enumerate(legs_data))
    deepest = max([leg.get("depth") or leg.get("deep_depth") or 0.0 for leg in legs] + [start["depth"]])
    top = check_value(_TOP, envelope["top"], "envelope.top", WORDS) if "top" in envelope else _TOP.default
    bottom = (check_value(_BOTTOM, envelope["bottom"], "envelope.bottom", WORDS) if "bottom" in envelope
              else deepest + 10.0)
    if not 0.0 <= top < bottom <= MAX_DEPTH:
        raise ParameterError(f"the envelope must satisfy 0 <= 'envelope.top' < 'envelope.bottom' <= "
                             f"{MAX_DEPTH:g} m. Got top {top!r}, bottom {bottom!r} instead.")
    return MissionPlan(name, source, start["depth"], start["rest"], (top, bottom), legs)


def load_plan(path: str | Path) -> MissionPlan:
    """Read and validate a mission plan file.

    Raises
    ------
    ParameterError
        If the file is missing, unreadable, not TOML, or any leg or key is invalid.
    """
    return plan_from_dict(read_toml(path, "mission plan"), str(path))
