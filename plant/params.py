"""Parameter sets of the vehicles, loaded from TOML files.

Two kinds of vehicle are supported, each a frozen dataclass:

* :class:`HtauvParams` -- the hybrid twin AUV: a piston buoyancy engine in each
  hull (synchronised, so one piston of the two hulls' mass) whose displacement
  ``d_p`` both sets the net buoyancy and moves the piston mass, plus a pair of
  tail elevators.
* :class:`SlocumParams` -- the Slocum-like reference glider of the
  Leonard-Graver papers: a sliding battery mass and a separate ballast pump,
  no elevator. It exists to validate the model against published equilibria.

A TOML file has a top-level ``kind`` (``"htauv"`` or ``"slocum"``), a ``name``
and one table per section below. Every value is in SI units (angles in rad).
Unknown or missing keys, wrong types, non-finite values and values outside the
documented range raise :class:`~plant.errors.ParameterError` naming the key.

Presets ship with the package and are selected by name: ``load_params("htauv")``
or ``load_params("slocum")``; any other string is taken as a file path.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib  # type: ignore[import-not-found, unused-ignore]  # 3.10 backport, absent on 3.11+

from plant.errors import ParameterError
from plant.validate import range_text, toml_number

PRESETS: tuple[str, ...] = ("htauv", "slocum")
"""Names of the parameter sets shipped with the package."""

_INF = math.inf


ROLE_COEFFICIENT = "coefficient"
"""Metadata role of a hydrodynamic coefficient (seed eqs 56-58 and the pitch damping)."""


def _spec(unit: str, low: float = -_INF, high: float = _INF, *, low_open: bool = False,
          doc: str = "", role: str = "", force: str = "", fitted: bool = False, tunable: bool = False) -> Any:
    """A dataclass field carrying its metadata.

    Parameters
    ----------
    unit : str
        SI unit of the value.
    low, high : float
        Allowed range ``[low, high]`` (``(low, high]`` with ``low_open``).
    doc : str
        One-line description, quoted in messages and FMU variable descriptions.
    role : str
        What the value is to the rest of the toolkit: :data:`ROLE_COEFFICIENT` for a hydrodynamic
        coefficient, ``""`` for a physical constant, mass, geometry or actuator limit.
    force : {"L", "D", "M", ""}
        The force or moment a coefficient scales (lift, drag, pitching moment).
    fitted : bool
        Whether a steady-flow table identifies the coefficient (:mod:`plant.hydro.fit`).
    tunable : bool
        Whether the value may change after initialisation (FMU variability "tunable"): what a user
        fits and re-fits during a run. Masses, geometry, limits and time constants set the structure.
    """
    return field(metadata={"unit": unit, "low": low, "high": high, "low_open": low_open, "doc": doc,
                           "role": role, "force": force, "fitted": fitted, "tunable": tunable})


def _coefficient(unit: str, low: float = -_INF, high: float = _INF, *, low_open: bool = False, doc: str,
                 force: str, fitted: bool = True) -> Any:
    """A hydrodynamic coefficient: tunable, scaling ``force``, fitted from tables unless said otherwise."""
    return _spec(unit, low, high, low_open=low_open, doc=doc, role=ROLE_COEFFICIENT, force=force,
                 fitted=fitted, tunable=True)


@dataclass(frozen=True)
class Environment:
    """Gravity and sea water."""

    g: float = _spec("m/s^2", 0.0, 100.0, low_open=True, doc="gravitational acceleration")
    rho: float = _spec("kg/m^3", 0.0, 2000.0, low_open=True, doc="water density")


@dataclass(frozen=True)
class Body:
    """Rigid-body and added-mass properties in the body frame (origin at the centre of buoyancy,
    x forward, z down)."""

    displaced_mass: float = _spec("kg", 0.0, low_open=True, doc="mass of the displaced water")
    static_mass: float = _spec("kg", 0.0, low_open=True,
                               doc="hull and fixed equipment, excluding moving mass and ballast")
    cg_x: float = _spec("m", -1.0, 1.0, doc="static-mass centre of gravity, x (forward of the CB)")
    cg_z: float = _spec("m", -1.0, 1.0, doc="static-mass centre of gravity, z (below the CB)")
    moving_mass: float = _spec("kg", 0.0, low_open=True,
                               doc="internal moving mass (piston pair, or sliding battery)")
    moving_mass_z: float = _spec("m", -1.0, 1.0, doc="moving-mass z position (below the CB)")
    added_mass_x: float = _spec("kg", 0.0, doc="surge added mass m_f1")
    added_mass_z: float = _spec("kg", 0.0, doc="heave added mass m_f3")
    pitch_inertia: float = _spec("kg m^2", 0.0, low_open=True,
                                 doc="J2: static-mass pitch inertia about the CB plus added inertia")


@dataclass(frozen=True)
class Hydrodynamics:
    """Lift, drag and moment of the body (seed eqs 56-58 without the elevator terms).

    ``L = (KL0 + KL*alpha) V^2``, ``D = (KD0 + KD*alpha^2) V^2``,
    ``M = (KM0 + KM*alpha) V^2 + Kq*q*V^2``.
    """

    KL0: float = _coefficient("kg/m", doc="lift at zero angle of attack", force="L")
    KL: float = _coefficient("kg/m/rad", 0.0, low_open=True, doc="lift slope", force="L")
    KD0: float = _coefficient("kg/m", 0.0, low_open=True, doc="drag at zero angle of attack", force="D")
    KD: float = _coefficient("kg/m/rad^2", 0.0, doc="induced-drag coefficient", force="D")
    KM0: float = _coefficient("kg", doc="moment at zero angle of attack", force="M")
    KM: float = _coefficient("kg/rad", doc="moment slope (negative: nose-down for positive alpha)", force="M")
    Kq: float = _coefficient("kg s/rad", -_INF, 0.0, doc="pitch damping (times V^2), <= 0", force="M",
                            fitted=False)


@dataclass(frozen=True)
class Elevator:
    """Tail elevator pair: effectiveness (seed eqs 56-58) and servo."""

    KL_delta: float = _coefficient("kg/m/rad", doc="lift per elevator angle", force="L")
    KD_delta: float = _coefficient("kg/m/rad", 0.0, doc="drag per |elevator angle|", force="D")
    KM_delta: float = _coefficient("kg/rad", doc="moment per elevator angle (negative: trailing edge down "
                                                 "pitches nose down)", force="M")
    max_angle: float = _spec("rad", 0.0, math.pi / 2, low_open=True, doc="angle limit |delta|")
    max_rate: float = _spec("rad/s", 0.0, 10.0, low_open=True, doc="rate limit |d delta/dt|")
    time_constant: float = _spec("s", 0.0, 10.0, low_open=True, doc="first-order servo lag")


@dataclass(frozen=True)
class Piston:
    """Synchronised piston buoyancy engines (both hulls as one)."""

    radius: float = _spec("m", 0.0, 1.0, low_open=True, doc="piston radius r (seed: 0.05 m)")
    rest_position_x: float = _spec("m", -1.0, 1.0, doc="r_pi1, piston x position at d_p = 0")
    stroke_min: float = _spec("m", -1.0, 1.0, doc="lowest displacement d_p (buoyant end)")
    stroke_max: float = _spec("m", -1.0, 1.0, doc="highest displacement d_p (heavy end)")
    max_speed: float = _spec("m/s", 0.0, 1.0, low_open=True, doc="piston speed limit |d d_p/dt|")


@dataclass(frozen=True)
class SlidingMass:
    """Sliding battery mass of the Slocum-like glider (moves along x)."""

    position_min: float = _spec("m", -1.0, 1.0, doc="lowest r_p1")
    position_max: float = _spec("m", -1.0, 1.0, doc="highest r_p1")
    max_speed: float = _spec("m/s", 0.0, 1.0, low_open=True, doc="speed limit |d r_p1/dt|")


@dataclass(frozen=True)
class Ballast:
    """Ballast pump of the Slocum-like glider (water mass at the CB)."""

    mass_min: float = _spec("kg", 0.0, doc="least ballast mass m_b")
    mass_max: float = _spec("kg", 0.0, doc="largest ballast mass m_b")
    max_rate: float = _spec("kg/s", 0.0, 1.0, low_open=True, doc="pump rate limit |d m_b/dt|")


class _BuoyancyOffset:
    body: Body

    @property
    def net_buoyancy_offset(self) -> float:
        """Static + moving - displaced mass (kg): the net buoyancy at d_p = 0 (HTAUV) or with no
        ballast (Slocum)."""
        b = self.body
        return b.static_mass + b.moving_mass - b.displaced_mass


@dataclass(frozen=True)
class HtauvParams(_BuoyancyOffset):
    """Hybrid twin AUV: coupled piston buoyancy engine and tail elevators."""

    name: str
    environment: Environment
    body: Body
    hydrodynamics: Hydrodynamics
    piston: Piston
    elevator: Elevator
    kind: str = "htauv"

    @property
    def piston_buoyancy_gain(self) -> float:
        """Net buoyancy per piston displacement, ``2*rho*pi*r^2`` (kg/m), seed eqs 3-4."""
        return 2.0 * self.environment.rho * math.pi * self.piston.radius ** 2


@dataclass(frozen=True)
class SlocumParams(_BuoyancyOffset):
    """Slocum-like reference glider: sliding mass and ballast pump, no elevator."""

    name: str
    environment: Environment
    body: Body
    hydrodynamics: Hydrodynamics
    sliding_mass: SlidingMass
    ballast: Ballast
    kind: str = "slocum"


Params = HtauvParams | SlocumParams

_SECTIONS: dict[str, dict[str, type]] = {
    "htauv": {"environment": Environment, "body": Body, "hydrodynamics": Hydrodynamics,
              "piston": Piston, "elevator": Elevator},
    "slocum": {"environment": Environment, "body": Body, "hydrodynamics": Hydrodynamics,
               "sliding_mass": SlidingMass, "ballast": Ballast},
}
_CLASSES: dict[str, type] = {"htauv": HtauvParams, "slocum": SlocumParams}

KINDS: tuple[str, ...] = tuple(_SECTIONS)
"""The vehicle kinds (the ``kind`` key of a parameter file)."""


def _range_text(meta: Mapping[str, Any]) -> str:
    return range_text(meta["low"], meta["high"], meta["low_open"], meta["unit"])


def _check_keys(table: dict[str, Any], expected: list[str], where: str) -> None:
    unknown = sorted(set(table) - set(expected))
    missing = [k for k in expected if k not in table]
    if unknown:
        raise ParameterError(f"unknown key '{where}{unknown[0]}'; expected one of: {', '.join(expected)}")
    if missing:
        raise ParameterError(f"missing key '{where}{missing[0]}'")


def _build_section(cls: type, table: Any, section: str) -> Any:
    if not isinstance(table, dict):
        raise ParameterError(f"'{section}' must be a table, got {type(table).__name__}")
    fields = dataclasses.fields(cls)
    _check_keys(table, [f.name for f in fields], f"{section}.")
    values = {}
    for f in fields:
        key = f"{section}.{f.name}"
        value = table[f.name]
        value = toml_number(value, key, "parameter", _range_text(f.metadata))
        meta = f.metadata
        too_low = value <= meta["low"] if meta["low_open"] else value < meta["low"]
        if not math.isfinite(value) or too_low or value > meta["high"]:
            hint = " (angles are in rad, not degrees)" if meta["unit"].startswith("rad") else ""
            raise ParameterError(f"The '{key}' parameter ({meta['doc']}) must be in "
                                 f"{_range_text(meta)}{hint}. Got {value!r} instead.")
        values[f.name] = value
    return cls(**values)


def _check_consistency(p: Params) -> None:
    """Cross-field checks that one key's range cannot express."""
    def ordered(low_key: str, low: float, high_key: str, high: float) -> None:
        if not low < high:
            raise ParameterError(f"The '{low_key}' parameter must be below '{high_key}'. "
                                 f"Got {low_key} = {low!r}, {high_key} = {high!r} (limits reversed).")

    if isinstance(p, HtauvParams):
        ordered("piston.stroke_min", p.piston.stroke_min, "piston.stroke_max", p.piston.stroke_max)
        if not p.piston.stroke_min <= 0.0 <= p.piston.stroke_max:
            raise ParameterError("The piston stroke from 'piston.stroke_min' to 'piston.stroke_max' must "
                                 f"contain d_p = 0. Got [{p.piston.stroke_min!r}, {p.piston.stroke_max!r}] instead.")
    else:
        ordered("sliding_mass.position_min", p.sliding_mass.position_min,
                "sliding_mass.position_max", p.sliding_mass.position_max)
        ordered("ballast.mass_min", p.ballast.mass_min, "ballast.mass_max", p.ballast.mass_max)


def params_from_dict(data: dict[str, Any], source: str = "<dict>") -> Params:
    """Build and validate a parameter set from a nested mapping (a parsed TOML document).

    Parameters
    ----------
    data : dict
        ``{"kind": ..., "name": ..., section: {key: value}}``, values in SI units.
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
        kind = data.get("kind")
        if not isinstance(kind, str) or kind not in _SECTIONS:
            raise ParameterError(f"The 'kind' key must be one of {sorted(_SECTIONS)}. Got {kind!r} instead.")
        sections = _SECTIONS[kind]
        _check_keys(data, ["kind", "name", *sections], "")
        name = data["name"]
        if not isinstance(name, str) or not name:
            raise ParameterError(f"The 'name' key must be a non-empty string. Got {name!r} instead.")
        built = {sec: _build_section(cls, data[sec], sec) for sec, cls in sections.items()}
        params = _CLASSES[kind](name=name, **built)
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
    text: str
    source = str(name_or_path)
    if isinstance(name_or_path, str) and name_or_path in PRESETS:
        text = resources.files("plant").joinpath("presets").joinpath(f"{name_or_path}.toml").read_text("utf-8")
        source = f"preset '{name_or_path}'"
    else:
        path = Path(name_or_path)
        if not path.is_file():
            raise ParameterError(f"unknown parameter set '{name_or_path}': not a preset "
                                 f"({', '.join(PRESETS)}) and no such file")
        try:
            text = path.read_text("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError(f"{path}: cannot read parameter file: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{source}: not valid TOML: {exc}") from None
    return params_from_dict(data, source)


@dataclass(frozen=True)
class ParameterSpec:
    """One numeric parameter of a set, with the metadata of its dataclass field.

    Attributes
    ----------
    name : str
        ``"section.key"``, as in the TOML file.
    value : float
        Its value in the set (SI units).
    unit, description : str
    low, high : float
        Allowed range; ``low_open`` excludes ``low``.
    role, force : str
        See :func:`_spec` (``role == ROLE_COEFFICIENT`` for hydrodynamic coefficients).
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


def parameter_specs(params: Params) -> tuple[ParameterSpec, ...]:
    """Every numeric parameter of a set with its metadata, in section and field order."""
    out = []
    for sec in _SECTIONS[params.kind]:
        section = getattr(params, sec)
        for f in dataclasses.fields(section):
            m = f.metadata
            out.append(ParameterSpec(f"{sec}.{f.name}", float(getattr(section, f.name)), m["unit"], m["doc"],
                                     m["low"], m["high"], m["low_open"], m["role"], m["force"], m["fitted"],
                                     m["tunable"]))
    return tuple(out)


def section_classes(kind: str) -> dict[str, type]:
    """The section dataclasses of a vehicle kind, ``{section name: class}``, in file order."""
    if kind not in _SECTIONS:
        raise ParameterError(f"The 'kind' key must be one of {sorted(_SECTIONS)}. Got {kind!r} instead.")
    return dict(_SECTIONS[kind])


def params_to_dict(params: Params) -> dict[str, Any]:
    """The parameter set as the nested mapping :func:`params_from_dict` accepts."""
    out: dict[str, Any] = {"kind": params.kind, "name": params.name}
    for sec in _SECTIONS[params.kind]:
        out[sec] = dataclasses.asdict(getattr(params, sec))
    return out


def replace_params(params: Params, **changes: dict[str, float]) -> Params:
    """A copy with some values changed, validated again.

    Example: ``replace_params(p, body={"cg_z": 0.03})``.
    """
    data = params_to_dict(params)
    for sec, values in changes.items():
        if sec not in data or not isinstance(data[sec], dict):
            raise ParameterError(f"unknown section '{sec}'; expected one of: "
                                 f"{', '.join(k for k in data if isinstance(data[k], dict))}")
        data[sec].update(values)
    return params_from_dict(data, f"modified '{params.name}'")
