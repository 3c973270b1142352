"""The geometry file: a vehicle's hulls, wing plate, elevators, thrusters and masses (TOML, SI units).

::

    name = "htauv"

    [flow]
    rho = 1025.0          # kg/m^3
    viscosity = 1.19e-6   # m^2/s, kinematic
    speed = 0.6           # m/s: the design speed (Reynolds number, the 'qV' pitch damping)

    [hulls]               # Myring bodies of revolution, side by side, nose tips at one station
    count = 2
    spacing = 0.6         # m, axis to axis
    length = 1.6
    diameter = 0.19
    nose_length = 0.3     # Myring a
    nose_shape = 2.0      # Myring n
    tail_length = 0.5     # Myring c
    tail_angle = 0.4      # rad, Myring theta (the tail's half angle where it meets the midbody)

    [wing]                # a flat plate: span, chord, thickness; x = leading edge station
    [elevators]           # count, span (each), chord, x (leading edge), hinge (station), z
    [thrusters]           # count, diameter, x, z (optional table)
    [masses.fixed]        # mass, x, z, gyration (radius of gyration about its own centroid, pitch)
    [masses.pistons]      # optional: mass (all pistons), x, z (at mid-stroke), radius, stroke (+-)
    [masses.batteries]    # optional, as fixed

Every x is a station: the distance aft of the hulls' nose tips (m); every z is below the hull axes (m).
Keys are checked by :mod:`plant.validate`: unknown, missing, negative or non-finite values are
refused naming the key (``The 'wing.chord' key must be in (0.0, 20.0] m. Got -0.1 instead.``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from plant.errors import ParameterError
from plant.toml_files import read_toml
from plant.validate import Field, check_keys, check_mapping, check_table

_STATION = Field("x", float, -50.0, 50.0, unit="m", doc="station aft of the nose tips")
_HEIGHT = Field("z", float, -10.0, 10.0, unit="m", required=False, default=0.0, doc="below the hull axes")


def _length(name: str, high: float = 50.0, *, positive: bool = True, default: float | None = None) -> Field:
    """A length (m) in (0, high], or [0, high] when not ``positive``; optional when it has a default."""
    return Field(name, float, 0.0, high, positive, "m", default is None, default)


_FLOW = (Field("rho", float, 500.0, 2000.0, unit="kg/m^3", required=False, default=1025.0),
         Field("viscosity", float, 0.0, 1e-3, True, "m^2/s", False, 1.19e-6),
         Field("speed", float, 0.0, 20.0, True, "m/s"))
_HULLS = (Field("count", int, 1, 4), _length("spacing", positive=False, default=0.0),
          _length("length"), _length("diameter", 5.0), _length("nose_length"),
          Field("nose_shape", float, 0.5, 10.0), _length("tail_length"),
          Field("tail_angle", float, 0.0, math.pi / 2, unit="rad"),
          _length("nose_offset", positive=False, default=0.0),
          _length("tail_offset", positive=False, default=0.0))
_WING = (_length("span", 20.0), _length("chord", 20.0), _length("thickness", 1.0), _STATION, _HEIGHT)
_ELEVATORS = (Field("count", int, 1, 8), _length("span", 5.0), _length("chord", 5.0), _STATION,
              Field("hinge", float, -50.0, 50.0, unit="m", doc="hinge station"), _HEIGHT)
_THRUSTERS = (Field("count", int, 1, 8), _length("diameter", 2.0), _STATION, _HEIGHT)
_MASS = (Field("mass", float, 0.0, 1e5, True, "kg"), _STATION, _HEIGHT,
         _length("gyration", 20.0, positive=False, default=0.0))
_PISTONS = (Field("mass", float, 0.0, 1e4, True, "kg"), _STATION, _HEIGHT,
            _length("radius", 1.0), _length("stroke", 1.0))
_TOP = ("name", "flow", "hulls", "wing", "elevators", "thrusters", "masses")
_MASSES = ("fixed", "pistons", "batteries")


@dataclass(frozen=True)
class Flow:
    """Water density (kg/m^3), kinematic viscosity (m^2/s) and design speed (m/s)."""

    rho: float
    viscosity: float
    speed: float


@dataclass(frozen=True)
class Hulls:
    """Identical Myring hulls (Myring 1976): nose ``a``, midbody ``b``, tail ``c``; the body spans the
    Myring profile from ``nose_offset`` to ``a + b + c - tail_offset`` (blunted ends), ``length`` in all."""

    count: int
    spacing: float
    length: float
    diameter: float
    nose_length: float
    nose_shape: float
    tail_length: float
    tail_angle: float
    nose_offset: float
    tail_offset: float

    @property
    def midbody_length(self) -> float:
        """Myring ``b`` (m): what the length leaves between nose and tail."""
        return self.length + self.nose_offset + self.tail_offset - self.nose_length - self.tail_length


@dataclass(frozen=True)
class Plate:
    """A flat plate: span, chord and thickness (m); ``x`` the leading-edge station, ``z`` below the axes."""

    span: float
    chord: float
    thickness: float
    x: float
    z: float


@dataclass(frozen=True)
class Elevators:
    """All-moving elevators, ``count`` of them (each ``span`` x ``chord``, m), leading edge at station
    ``x``, hinged at station ``hinge``, mounted on the hulls."""

    count: int
    span: float
    chord: float
    x: float
    hinge: float
    z: float


@dataclass(frozen=True)
class Thrusters:
    """``count`` propellers of ``diameter`` (m) at station ``x``, ``z`` below the axes."""

    count: int
    diameter: float
    x: float
    z: float


@dataclass(frozen=True)
class Mass:
    """A mass (kg) at station ``x``, ``z`` below the axes (m), radius of gyration ``gyration`` (m)."""

    mass: float
    x: float
    z: float
    gyration: float = 0.0


@dataclass(frozen=True)
class Pistons:
    """The pistons together: mass (kg), station and height at mid-stroke (m), bore radius and stroke
    (m, each way from mid-stroke)."""

    mass: float
    x: float
    z: float
    radius: float
    stroke: float


@dataclass(frozen=True)
class Geometry:
    """A vehicle's geometry file, checked."""

    name: str
    source: str
    flow: Flow
    hulls: Hulls
    wing: Plate | None
    elevators: Elevators | None
    thrusters: Thrusters | None
    fixed: Mass
    pistons: Pistons | None
    batteries: Mass | None


def _section(data: Mapping[str, Any], key: str, fields: tuple[Field, ...], required: bool = True) -> Any:
    if key not in data:
        if required:
            raise ParameterError(f"missing key '{key}'")
        return None
    return check_table(check_mapping(data[key], key), fields, key)


def _check_layout(g: Geometry) -> None:
    h = g.hulls
    if h.midbody_length < 0.0:
        raise ParameterError(f"'hulls.length' must be at least nose_length + tail_length - the offsets = "
                             f"{h.length - h.midbody_length!r} m. Got {h.length!r} instead.")
    if h.count > 1 and h.spacing < h.diameter:
        raise ParameterError(f"'hulls.spacing' must be at least 'hulls.diameter' ({h.diameter!r} m) with "
                             f"{h.count} hulls. Got {h.spacing!r} instead.")
    e = g.elevators
    if e is not None and not e.x <= e.hinge <= e.x + e.chord:
        raise ParameterError(f"'elevators.hinge' must be in [{e.x!r}, {e.x + e.chord!r}] m (on the chord). "
                             f"Got {e.hinge!r} instead.")
    if g.pistons is not None and g.pistons.stroke > h.length:
        raise ParameterError(f"'masses.pistons.stroke' must be at most 'hulls.length' ({h.length!r} m). "
                             f"Got {g.pistons.stroke!r} instead.")


def geometry_from_dict(data: Mapping[str, Any], source: str = "geometry") -> Geometry:
    """A :class:`Geometry` from the parsed TOML of a geometry file.

    Raises
    ------
    ParameterError
        ``<source>: <message>`` naming the first unknown, missing or invalid key.
    """
    try:
        check_keys(data, _TOP, required=("flow", "hulls", "masses"))
        name = data.get("name", Path(source).stem)
        if not isinstance(name, str) or not name:
            raise ParameterError(f"The 'name' key must be a non-empty string. Got {name!r} instead.")
        masses = check_mapping(data["masses"], "masses")
        check_keys(masses, _MASSES, "masses", required=("fixed",))
        wing = _section(data, "wing", _WING, required=False)
        elevators = _section(data, "elevators", _ELEVATORS, required=False)
        thrusters = _section(data, "thrusters", _THRUSTERS, required=False)
        batteries = _section(masses, "batteries", _MASS, required=False)
        pistons = _section(masses, "pistons", _PISTONS, required=False)
        geometry = Geometry(
            name=name, source=source, flow=Flow(**_section(data, "flow", _FLOW)),
            hulls=Hulls(**_section(data, "hulls", _HULLS)),
            wing=Plate(**wing) if wing else None, elevators=Elevators(**elevators) if elevators else None,
            thrusters=Thrusters(**thrusters) if thrusters else None,
            fixed=Mass(**check_table(check_mapping(masses["fixed"], "masses.fixed"), _MASS, "masses.fixed")),
            pistons=Pistons(**pistons) if pistons else None,
            batteries=Mass(**batteries) if batteries else None)
        _check_layout(geometry)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
    return geometry


def load_geometry(path: str | Path) -> Geometry:
    """Read and check a geometry file (see the module docstring for its keys).

    Raises
    ------
    ParameterError
        If the file is missing, not TOML, or a key is unknown, missing or out of range (one line
        naming the file and the key).
    """
    return geometry_from_dict(read_toml(path, "geometry file"), str(path))
