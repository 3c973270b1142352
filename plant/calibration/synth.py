"""Synthetic flight logs: a yo of steady dives and climbs simulated with the model, with sensor noise.

A log of known truth to validate a calibration on (:func:`synthetic_log`). The vehicle flies a list of
*holds*: its actuators move at their rate limits to the hold's positions and stay there for
``hold_time`` seconds. The log records what a glider logs, with noise drawn from ``seed``:

* white noise on the depth, the pitch and the speed through the water (sensor noise, :class:`LogNoise`);
* a vertical water velocity drawn once per hold (internal waves, upwelling), which moves the vehicle with
  the water: its depth drifts by it over the hold. It is the part of the noise a steady fit sees.

The buoyancy state and the elevator are logged without noise (encoders).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

import numpy as np

from plant.errors import ParameterError
from plant.model import GliderModel
from plant.params import Params
from plant.signals import POSITION
from plant.simulate import simulate
from plant.tables import write_columns_csv
from plant.trim import steady_glide


@dataclass(frozen=True)
class LogNoise:
    """Standard deviations of the noise of a synthetic log (SI units).

    Attributes
    ----------
    depth : float
        Depth sensor, each sample (m).
    pitch : float
        Pitch sensor, each sample (rad).
    speed : float
        Speed through the water (DVL), each sample (m/s).
    water_velocity : float
        Vertical water velocity, one draw per hold (m/s).
    """

    depth: float = 0.05
    pitch: float = math.radians(0.2)
    speed: float = 0.01
    water_velocity: float = 0.003


def yo_holds(model: GliderModel, levels: Sequence[float], pitch_actuator: Sequence[float] | None = None
             ) -> list[dict[str, float]]:
    """Holds of a yo: a dive and the mirrored climb at each buoyancy-state level.

    Parameters
    ----------
    model : GliderModel
    levels : sequence of float
        Buoyancy-state offsets from neutral at the surface (the state's unit: m of piston travel, kg of
        ballast), each > 0: a dive at ``neutral + level`` then a climb at ``neutral - level``.
    pitch_actuator : sequence of float, optional
        The pitch actuator's position of each dive (the climb takes the opposite), default 0.

    Returns
    -------
    list of dict
        ``{actuator state: position}`` of each hold, in flight order.
    """
    neutral = model.buoyancy_actuator(0.0, 0.0)
    pitch = [0.0] * len(levels) if pitch_actuator is None else list(pitch_actuator)
    if len(pitch) != len(levels):
        raise ParameterError(f"The 'pitch_actuator' argument must give one position per level. Got {len(pitch)} "
                             f"for {len(levels)} levels instead.")
    holds = []
    for level, position in zip(levels, pitch):
        for sign in (1.0, -1.0):
            holds.append({model.buoyancy_state: neutral + sign * level, model.pitch_state: sign * position})
    return holds


def _inputs(model: GliderModel, holds: Sequence[Mapping[str, float]], start: np.ndarray, hold_time: float,
            dt: float) -> tuple[np.ndarray, list[int]]:
    """The input of every sample interval, shape (n, nu), and the first sample of each hold.

    A rate-driven actuator is commanded at its speed limit towards the hold's position (the last sample of
    the move at the speed that ends there); a position-driven one is commanded to it at once.
    """
    rows: list[np.ndarray] = []
    starts: list[int] = []
    position = {a.state: float(start[model.state_index(a.state)]) for a in model.actuators}
    for hold in holds:
        target = {}
        for a in model.actuators:
            value = float(hold.get(a.state, position[a.state]))
            lo, hi = a.travel
            if not lo <= value <= hi:
                raise ParameterError(f"A hold's '{a.state}' must be within its travel [{lo}, {hi}]. "
                                     f"Got {value!r} instead.")
            target[a.state] = value
        steady = np.zeros(model.nu)
        for a in model.actuators:
            if a.kind == POSITION:
                steady[model.input_index(a.input)] = target[a.state]
        while any(a.kind != POSITION and abs(target[a.state] - position[a.state]) > 1e-12 for a in model.actuators):
            row = steady.copy()
            for a in model.actuators:
                if a.kind != POSITION:
                    speed = float(np.clip((target[a.state] - position[a.state]) / dt, a.low, a.high))
                    row[model.input_index(a.input)] = speed
                    position[a.state] += speed * dt
            rows.append(row)
        position.update(target)
        starts.append(len(rows))
        rows.extend([steady] * round(hold_time / dt))
    return np.array(rows), starts


def synthetic_log(params: Params, holds: Sequence[Mapping[str, float]], path: str | Path, *,
                  hold_time: float = 600.0, depth: float = 100.0, dt: float = 1.0,
                  noise: LogNoise = LogNoise(), seed: int = 0) -> Path:
    """Simulate a yo and write its log as a CSV file that :func:`plant.calibration.read_log` reads.

    Parameters
    ----------
    params : HtauvParams or SlocumParams
        The truth: the vehicle that flies.
    holds : sequence of mapping of str to float
        Actuator-state positions of each hold (SI units), e.g. from :func:`yo_holds`; a state a hold does not
        name keeps its position.
    path : str or Path
        The CSV file written.
    hold_time : float, default 600
        Duration of each hold after its move (s).
    depth : float, default 100
        Depth at the start (m); the vehicle starts in the steady glide of the first hold.
    dt : float, default 1
        Sample interval of the log (s).
    noise : LogNoise
        The noise added; ``LogNoise(0, 0, 0, 0)`` logs the simulation as it is.
    seed : int, default 0
        Seed of the noise.

    Returns
    -------
    Path
        The log: ``t [s]``, ``z [m]``, ``theta [rad]``, the buoyancy state, the elevator (a vehicle with one)
        and ``u_water [m/s]``.

    Raises
    ------
    ParameterError
        If a hold's position is beyond its actuator's travel, the first hold has no steady glide or the vehicle
        leaves the water.
    """
    model = GliderModel(params)
    first = holds[0]
    m0 = model.net_buoyancy(first[model.buoyancy_state], depth)
    knob = model.vehicle.glide_knob(model.buoyancy_state)
    fixed = {knob: first[model.buoyancy_state]} if knob else {"net_buoyancy": m0}
    pitch_knob = model.vehicle.glide_knob(model.pitch_state)
    if pitch_knob is not None:
        fixed[pitch_knob] = first.get(model.pitch_state, 0.0)
    x0 = steady_glide(model, climb=m0 < 0, depth=depth, **fixed).x
    U, starts = _inputs(model, holds, x0, hold_time, dt)
    t = dt * np.arange(U.shape[0] + 1)
    run = simulate(model, x0, t, U, stop_at_surface=False)
    if np.any(run["z"] < 0.0):
        k = int(np.argmax(run["z"] < 0.0))
        raise ParameterError(f"The yo leaves the water at t = {run.t[k]:g} s (hold {np.searchsorted(starts, k)} of "
                             f"{len(holds)}): start deeper than {depth:g} m or balance its dives and climbs "
                             "(yo_holds of the flying parameter set mirrors them about its neutral buoyancy)")
    rng = np.random.default_rng(seed)
    n = run.t.size
    drift = np.zeros(n)
    bounds = [*starts, n]
    for k0, k1 in pairwise(bounds):
        drift[k0:] += rng.normal(0.0, noise.water_velocity) * np.clip(run.t[k0:] - run.t[k0], 0.0,
                                                                       run.t[min(k1, n - 1)] - run.t[k0])
    columns = {
        "t": run.t,
        "z": run["z"] + drift + rng.normal(0.0, noise.depth, n),
        "theta": run["theta"] + rng.normal(0.0, noise.pitch, n),
        model.buoyancy_state: run[model.buoyancy_state],
        "u_water": run["V"] + rng.normal(0.0, noise.speed, n),
    }
    if model.has_elevator:
        columns["delta"] = run["delta"]
    units = {"t": "s", "z": "m", "theta": "rad", "u_water": "m/s", "delta": "rad",
             model.buoyancy_state: model.signal(model.buoyancy_state).unit}
    comment = (f"synthetic log of '{params.name}': {len(holds)} holds of {hold_time:g} s from {depth:g} m, "
               f"seed {seed}\n"
               f"noise: depth {noise.depth:g} m, pitch {noise.pitch:g} rad, speed {noise.speed:g} m/s, "
               f"vertical water velocity {noise.water_velocity:g} m/s per hold")
    return write_columns_csv(path, [(name, units[name]) for name in columns], columns.__getitem__, comment)
