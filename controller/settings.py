"""Settings of the MPC, its estimator and the mission, loaded from TOML.

The defaults ship as ``controller/presets/mpc.toml``. A user file may give any
subset of its keys; unknown keys, wrong types and out-of-range values raise
:class:`~plant.errors.ParameterError` naming the key, e.g. ``The 'mpc.horizon'
setting must be an integer in [1, 250]. Got 0 instead.`` SI units, angles in rad. What a setting
costs is bounded before anything is built: the horizon by :data:`MAX_HORIZON`, the steps of a mission
by :data:`MAX_MISSION_STEPS`.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from controller.disturbances import DISTURBANCES
from plant.errors import ParameterError
from plant.model import known_signals
from plant.signals import PATH_STATES
from plant.toml_files import read_toml, tomllib
from plant.units import inverse_square_unit
from plant.validate import Field, Wording, check_keys, check_mapping, check_value

_INF = math.inf

DEFAULT_SETTINGS_FILE = Path(__file__).resolve().parent / "presets" / "mpc.toml"
"""The shipped defaults."""

WORDS = Wording(noun="setting", missing="setting")
"""How settings messages name a key: ``The 'mpc.horizon' setting must be in [1, 250]. Got 0 instead.``"""

MAX_HORIZON = 250
"""Longest MPC horizon (steps): the condensed QP's prediction matrices grow with its square (about
0.8 GB and a minute to build for the phases of a sawtooth at 400 steps; 125 s of prediction at the
default 0.5 s sample time)."""

MAX_MISSION_STEPS = 1_000_000
"""Most steps of one mission (its longest duration over the sample time)."""

COMPUTATIONAL_DELAYS = {"none": 0, "one_step": 1}
"""``mpc.computational_delay``: the samples between the measurement a command is computed from and the
sample at which it takes effect.

- ``"none"`` (0): the command computed from ``y_k`` at ``t_k`` is applied over ``[t_k, t_{k+1})``, as if the
  computation took no time.
- ``"one_step"`` (1): the command computed from ``y_k`` is applied over ``[t_{k+1}, t_{k+2})``; over
  ``[t_k, t_{k+1})`` the one committed at ``t_{k-1}`` stays applied (before the first step's takes effect,
  the first phase's trim input). This is how a fixed-step Jacobi master with a communication step of one
  sample time exchanges the command, and how a vehicle computer that sends each command at the next tick
  runs. The MPC then filters ``y_k``, predicts ``x_{k+1|k}`` with the applied command and optimises
  from that prediction (:mod:`controller.mpc.controller`).

Every mission controller declares its delay as ``command_delay`` (samples); the closed loop follows it
(:func:`controller.missions.closed_loop.run_mission`).
"""


def _checked(check: Field, **metadata: Any) -> Any:
    """A dataclass field whose value :func:`plant.validate.check_value` checks against ``check``."""
    return field(metadata={"check": check, **metadata})


def _num(low: float = -_INF, high: float = _INF, *, low_open: bool = False, unit: str = "") -> Any:
    return _checked(Field("", float, low, high, low_open, unit))


def _int(low: int, high: int) -> Any:
    return _checked(Field("", int, low, high))


def _choice(*choices: str) -> Any:
    return _checked(Field("", str, choices=choices))


def _bool() -> Any:
    return _checked(Field("", bool))


def _mapping(names: str, low: float, high: float = _INF, *, low_open: bool = False) -> Any:
    """A table whose keys are signal names (``names``: which signals, see :func:`signal_unit`) and
    whose values are numbers in ``[low, high]`` (``(low, high]`` with ``low_open``), in each signal's unit."""
    return _checked(Field("", float, low, high, low_open), names=names)


NOISE_RANGE = (1e-12, 1e6)
"""Range of a noise standard deviation (SI units): its square must be a positive normal number."""


MOVE_SUFFIX = "_move"
"""A weight named ``<input>_move`` penalises that input's change from one step to the next."""

MODE_TRACKED = ("z",)
"""Path states the level and hover weights may weigh: they hold the depth."""


def signal_unit(names: str, key: str) -> str | None:
    """The SI unit of the value of ``key`` in a table of ``names``, or None if ``key`` names nothing there.

    ``names`` is ``"weights"`` (states but the path states, inputs and ``<input>_move``: the unit
    of a weight on the square of the signal), ``"mode_weights"`` (the same and the depth, which level
    flight and hover hold), ``"measurements"`` (outputs: the unit of a noise
    standard deviation) or ``"process_noise"`` (states but ``x``, and the disturbances of
    :mod:`controller.disturbances`).
    """
    states, inputs, outputs = known_signals("states"), known_signals("inputs"), known_signals("outputs")
    if names in ("weights", "mode_weights"):
        base = key[:-len(MOVE_SUFFIX)] if key.endswith(MOVE_SUFFIX) and key[:-len(MOVE_SUFFIX)] in inputs else key
        held = () if names == "weights" else MODE_TRACKED
        sig = inputs.get(base) or (states.get(key) if key not in PATH_STATES or key in held else None)
        return None if sig is None else inverse_square_unit(sig.unit)
    if names == "measurements":
        sig = outputs.get(key)
        return None if sig is None else sig.unit
    disturbances = {d.name: d for d in DISTURBANCES}
    sig = disturbances.get(key) or (states.get(key) if key != "x" else None)
    return None if sig is None else sig.unit


_EXPECTED_NAMES = {
    "weights": "a state other than x and z (Q), an input (R) or an input followed by '_move' (S)",
    "mode_weights": "a state other than x (Q), an input (R) or an input followed by '_move' (S)",
    "measurements": "a model output",
    "process_noise": "a state other than x, or a disturbance (" + ", ".join(d.name for d in DISTURBANCES) + ")",
}


@dataclass(frozen=True)
class Envelope:
    """Soft pitch envelope and the exact penalties of the envelope slacks."""

    pitch_min: float = _num(-math.pi / 2, math.pi / 2, unit="rad")
    pitch_max: float = _num(-math.pi / 2, math.pi / 2, unit="rad")
    pitch_penalty: float = _num(0.0, low_open=True, unit="1/rad")
    depth_penalty: float = _num(0.0, low_open=True, unit="1/m")
    slack_weight: float = _num(0.0, low_open=True)


@dataclass(frozen=True)
class OsqpSettings:
    """OSQP settings passed to ``OSQP.setup`` (names as OSQP spells them)."""

    eps_abs: float = _num(0.0, 1.0, low_open=True)
    eps_rel: float = _num(0.0, 1.0)
    rho: float = _num(0.0, 1e6, low_open=True)
    max_iter: int = _int(1, 10_000_000)
    time_limit: float = _num(0.0, 1e3, low_open=True, unit="s")
    polishing: bool = _bool()
    polish_refine_iter: int = _int(0, 100)
    """Iterative-refinement steps of the polished solution."""
    scaling: int = _int(0, 100)
    check_termination: int = _int(0, 100000)
    adaptive_rho_interval: int = _int(0, 100000)
    """Iterations between updates of rho (0: OSQP's choice, 4 x ``check_termination``)."""
    adaptive_rho_tolerance: float = _num(1.0, 1e6)
    """rho is updated when the new value differs from the present one by more than this factor."""


@dataclass(frozen=True)
class DaqpSettings:
    """DAQP settings (names as DAQP spells them)."""

    iter_limit: int = _int(1, 10_000_000)
    """Active-set changes of one solve at most: what bounds its time (DAQP has no time limit here)."""


@dataclass(frozen=True)
class LevelSettings:
    """Level flight on the thrusters: the elevator's sign and the weights that differ from ``mpc.weights``."""

    elevator: str = _choice("either", "positive", "negative")
    """The elevator's sign in level flight (``"either"``: both, the default)."""
    weights: dict[str, float] = _mapping("mode_weights", 0.0, low_open=False)
    process_noise: dict[str, float] = _mapping("process_noise", *NOISE_RANGE)
    """Process-noise levels of the level phase's filter that differ from ``estimator.process_noise``."""


@dataclass(frozen=True)
class HoverSettings:
    """Hover (depth hold by the piston): the weights and filter noise levels that differ."""

    weights: dict[str, float] = _mapping("mode_weights", 0.0, low_open=False)
    process_noise: dict[str, float] = _mapping("process_noise", *NOISE_RANGE)


@dataclass(frozen=True)
class MpcSettings:
    """Horizon, sample time, move blocking, mode, weights, envelope and solver settings."""

    sample_time: float = _num(0.0, 60.0, low_open=True, unit="s")
    horizon: int = _int(1, MAX_HORIZON)
    blocks: int = _int(1, MAX_HORIZON)
    soft_stride: int = _int(1, MAX_HORIZON)
    mode: str = _choice("lti", "ltv")
    solver: str = _choice("osqp", "daqp")
    """The QP backend (:mod:`controller.mpc.backends`)."""
    backend: str = _choice("python", "c")
    """Who runs the steps: ``"python"`` (NumPy and the solver's Python interface) or ``"c"`` (the generated C
    core, :mod:`controller.mpc.export`, compiled with the system compiler and called through ctypes)."""
    computational_delay: str = _choice(*COMPUTATIONAL_DELAYS)
    """When a step's command takes effect (:data:`COMPUTATIONAL_DELAYS`): ``"none"``, at once; ``"one_step"``,
    one sample later (the MPC optimises from its one-step prediction; the loop applies every controller's
    command one sample late)."""
    weights: dict[str, float] = _mapping("weights", 0.0, low_open=False)
    """Stage-cost weights by signal name (SI units): Q on states, R on inputs, S on ``<input>_move``."""
    envelope: Envelope = None  # type: ignore[assignment]
    osqp: OsqpSettings = None  # type: ignore[assignment]
    daqp: DaqpSettings = None  # type: ignore[assignment]
    level: LevelSettings = None  # type: ignore[assignment]
    hover: HoverSettings = None  # type: ignore[assignment]


@dataclass(frozen=True)
class EstimatorSettings:
    """Time-update model, measurement set and noise levels of the steady-state Kalman filter.

    Attributes
    ----------
    prediction : {"linear", "nonlinear"}
    measurements : dict of str to float
        The measured outputs, in the order the controller receives them, and the standard
        deviation of each one's noise (SI units); also the closed loop's noise generator.
    process_noise : dict of str to float
        Per-sample standard deviation of the noise on each predicted state and disturbance.
    """

    prediction: str = _choice("linear", "nonlinear")
    measurements: dict[str, float] = _mapping("measurements", *NOISE_RANGE)
    process_noise: dict[str, float] = _mapping("process_noise", *NOISE_RANGE)


@dataclass(frozen=True)
class MissionSettings:
    """The sawtooth mission: cycles, glide angle, turning depths, piston set points."""

    cycles: int = _int(1, 1000)
    glide_angle: float = _num(0.0, math.pi / 2, low_open=True, unit="rad")
    shallow_depth: float = _num(0.0, 11000.0, unit="m")
    deep_depth: float = _num(0.0, 11000.0, low_open=True, unit="m")
    surface_depth: float = _num(0.0, 11000.0, unit="m")
    piston_dive: float = _num(0.0, 1.0, low_open=True, unit="m")
    piston_climb: float = _num(-1.0, 0.0, unit="m")
    turn_lead_time: float = _num(0.0, 600.0, unit="s")
    max_duration: float = _num(0.0, 1e6, low_open=True, unit="s")


@dataclass(frozen=True)
class Settings:
    """Everything :mod:`controller.mpc.controller` and :mod:`controller.modes` need."""

    mpc: MpcSettings
    estimator: EstimatorSettings
    mission: MissionSettings


_NESTED = {"envelope": Envelope, "osqp": OsqpSettings, "daqp": DaqpSettings, "level": LevelSettings,
           "hover": HoverSettings}

_RENAMED = {f"estimator.std_{n}": f"estimator.measurements.{n}" for n in ("z", "theta", "q", "d_p", "delta")}
_RENAMED.update({"estimator.std_velocity": "estimator.process_noise.v1 and .v3",
                 "estimator.std_pitch_rate": "estimator.process_noise.q",
                 "estimator.std_pitch_moment": "estimator.process_noise.pitch_acceleration",
                 "estimator.std_buoyancy": "estimator.process_noise.buoyancy_offset"})
"""Keys of earlier settings files and where their values live now (named in the error)."""


def _build_mapping(f: dataclasses.Field, table: Any, where: str) -> dict[str, float]:
    """A table of numbers by signal name (see :func:`_mapping`), each checked against its unit's range."""
    names = f.metadata["names"]
    table = check_mapping(table, where)
    units = {key: signal_unit(names, key) for key in table}
    check_keys(table, [key for key, unit in units.items() if unit is not None], where, WORDS,
               expected=f": expected {_EXPECTED_NAMES[names]}")
    check = f.metadata["check"]
    return {key: check_value(dataclasses.replace(check, name=key, unit=units[key]), value, f"{where}.{key}", WORDS)
            for key, value in table.items()}


def _build(cls: type, table: Any, where: str) -> Any:
    table = check_mapping(table, where)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    check_keys(table, list(fields), where, WORDS, required=list(fields), renamed=_RENAMED)
    values = {}
    for name, f in fields.items():
        key = f"{where}.{name}"
        if name in _NESTED:
            values[name] = _build(_NESTED[name], table[name], key)
        elif "names" in f.metadata:
            values[name] = _build_mapping(f, table[name], key)
        else:
            values[name] = check_value(dataclasses.replace(f.metadata["check"], name=name), table[name], key, WORDS)
    return cls(**values)


_OPEN_TABLES = ("mpc.weights", "mpc.level.weights", "mpc.hover.weights", "mpc.level.process_noise",
                "mpc.hover.process_noise", "estimator.measurements", "estimator.process_noise")
"""Tables keyed by signal name: a user file may add keys to them (checked when they are built)."""


def _merge(base: dict[str, Any], update: Mapping[str, Any], where: str = "") -> dict[str, Any]:
    out = copy.deepcopy(base)
    if where.rstrip(".") not in _OPEN_TABLES:
        check_keys(update, list(out), where.rstrip("."), WORDS, renamed=_RENAMED)
    for key, value in update.items():
        name = f"{where}{key}"
        if key not in out:  # a signal name added to an open table
            out[key] = value
            continue
        if isinstance(out[key], dict):
            out[key] = _merge(out[key], check_mapping(value, name), f"{name}.")
        else:
            out[key] = value
    return out


def default_settings_dict() -> dict[str, Any]:
    """The shipped defaults as a nested mapping (a parsed ``mpc.toml``)."""
    # Read beside this module: works for wheels and editable installs alike.
    return tomllib.loads(DEFAULT_SETTINGS_FILE.read_text("utf-8"))


def settings_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Settings:
    """Validate a complete nested mapping; see :func:`load_settings` for partial files."""
    try:
        if not isinstance(data, Mapping):
            raise ParameterError(f"settings must be a table. Got {type(data).__name__} instead.")
        sections = [f.name for f in dataclasses.fields(Settings)]
        check_keys(data, sections, "", WORDS, required=sections)
        settings = Settings(mpc=_build(MpcSettings, data["mpc"], "mpc"),
                            estimator=_build(EstimatorSettings, data["estimator"], "estimator"),
                            mission=_build(MissionSettings, data["mission"], "mission"))
        _check_consistency(settings)
        return settings
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None


def _check_consistency(s: Settings) -> None:
    m, e, w = s.mpc, s.mission, s.mpc.weights
    if m.blocks > m.horizon:
        raise ParameterError(f"The 'mpc.blocks' setting must be at most 'mpc.horizon' = {m.horizon}. "
                             f"Got {m.blocks} instead.")
    if m.soft_stride > m.horizon:
        raise ParameterError(f"The 'mpc.soft_stride' setting must be at most 'mpc.horizon' = {m.horizon}. "
                             f"Got {m.soft_stride} instead.")
    if e.max_duration < m.sample_time:
        raise ParameterError(f"The 'mission.max_duration' setting must be at least one sample time "
                             f"('mpc.sample_time' = {m.sample_time:g} s). Got {e.max_duration!r} instead.")
    if e.max_duration / m.sample_time > MAX_MISSION_STEPS:
        raise ParameterError(f"The 'mission.max_duration' setting must be at most {MAX_MISSION_STEPS} steps of "
                             f"'mpc.sample_time' = {m.sample_time:g} s ({MAX_MISSION_STEPS * m.sample_time:g} s). "
                             f"Got {e.max_duration!r} instead.")
    if not m.envelope.pitch_min < m.envelope.pitch_max:
        raise ParameterError("The 'mpc.envelope.pitch_min' setting must be below 'mpc.envelope.pitch_max'. "
                             f"Got {m.envelope.pitch_min!r} and {m.envelope.pitch_max!r} (reversed).")
    for name in w:
        if name in known_signals("inputs") and w[name] + w.get(name + MOVE_SUFFIX, 0.0) <= 0:
            raise ParameterError(f"each input needs a positive weight: 'mpc.weights.{name}' or "
                                 f"'mpc.weights.{name}{MOVE_SUFFIX}'. Got both zero for '{name}'.")
    if not e.surface_depth <= e.shallow_depth < e.deep_depth:
        raise ParameterError("The depth range must satisfy mission.surface_depth <= mission.shallow_depth < "
                             f"mission.deep_depth. Got {e.surface_depth!r}, {e.shallow_depth!r}, "
                             f"{e.deep_depth!r} m instead (range reversed?).")


def load_settings(path: str | Path | None = None, **overrides: Mapping[str, Any]) -> Settings:
    """Load the defaults, merge a user TOML file on top, then keyword overrides.

    Parameters
    ----------
    path : str or Path, optional
        A TOML file with any subset of the keys of ``controller/presets/mpc.toml``.
    **overrides : mapping
        Per section, e.g. ``mission={"cycles": 1}, mpc={"horizon": 20}``.

    Returns
    -------
    Settings

    Raises
    ------
    ParameterError
        If the file is missing or not TOML, or any key is unknown or any value invalid.
    """
    data = default_settings_dict()
    source = "settings"
    if path is not None:
        source = str(Path(path))
        user = read_toml(path, "settings file")
        try:
            data = _merge(data, user)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None
    try:
        data = _merge(data, overrides)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
    return settings_from_dict(data, source)


def replace_settings(settings: Settings, **changes: Mapping[str, Any]) -> Settings:
    """A copy with some values changed (nested mappings per section), validated again.

    Example: ``replace_settings(s, mpc={"horizon": 20, "weights": {"theta": 1e3}})``.
    """
    data = {"mpc": _asdict(settings.mpc), "estimator": _asdict(settings.estimator),
            "mission": _asdict(settings.mission)}
    return settings_from_dict(_merge(data, changes), "modified settings")


def _asdict(obj: Any) -> dict[str, Any]:
    return dataclasses.asdict(obj)
