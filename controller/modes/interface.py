"""What every mission controller shares: settings and mission defaults, the measurement set,
projection onto the actuator limits, and the per-step log.

The interface a closed-loop master drives (:func:`controller.missions.closed_loop.run_mission`, any FMI
master)::

    ctrl.sample_time                    # s: hold each input this long
    ctrl.measured                       # names of the measured outputs, the order of y
    ctrl.noise_std                      # their noise standard deviations (the closed loop's noise)
    ctrl.reset()                        # restart mission, estimator and log
    u = ctrl.step(t, y)                 # y over `measured` (array), the plant outputs, or a mapping
    ctrl.done                           # True once the mission is over
    ctrl.command_delay                  # samples until u takes effect: 0, or 1 (`mpc.computational_delay`)
    ctrl.initial_command                # after reset(): what acts until the first u does (delay 1)
    ctrl.log(), ctrl.log_columns        # per-step arrays and their (name, unit)

With ``command_delay`` 0 the ``u`` of ``step(t_k, y_k)`` acts over ``[t_k, t_{k+1})``; with 1 over
``[t_{k+1}, t_{k+2})``, the previous one (at first ``initial_command``) acting until then
(:data:`controller.settings.COMPUTATIONAL_DELAYS`). Every controller built on settings declares their
delay; the MPC compensates it by prediction, the baselines (no model) do not: their command is simply
applied one sample late, as any controller's is by a master that delays it.

``u`` is over the model's inputs, in their order (htauv: ``delta_cmd [rad]``,
``piston_speed_cmd [m/s]``, ``thrust_cmd [N]``). A phase holds some inputs (``low == high`` in its
bounds: the thrust while gliding, elevator and thrust in a hover) and moves the others.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence

import numpy as np

from controller.modes.phases import Mission, Phase, PhaseSpec
from controller.modes.sawtooth import SawtoothMission
from controller.settings import COMPUTATIONAL_DELAYS, Settings, load_settings
from plant.errors import ParameterError
from plant.model import POSITION, RATE, GliderModel

Measurement = np.ndarray | Sequence[float] | Mapping[str, float]
"""A measurement: an array over the measured names, the plant's full output vector, or a mapping."""


class MissionController:
    """Base of the MPC and the baselines.

    Parameters
    ----------
    model : GliderModel
        The controller's model (the plant may differ).
    settings : Settings, optional
        Defaults to :func:`controller.settings.load_settings`.
    mission : SawtoothMission or PlanMission, optional
        The mission (:class:`controller.modes.phases.Mission`); a sawtooth built from ``settings.mission`` if
        not given.

    Raises
    ------
    ParameterError
        If the settings' measurement set names an output the model does not have.
    """

    name = "controller"

    def __init__(self, model: GliderModel, settings: Settings | None = None,
                 mission: Mission | None = None) -> None:
        self.model = model
        self.settings = settings if settings is not None else load_settings()
        self.mission: Mission = mission if mission is not None else SawtoothMission(model, self.settings.mission)
        self.sample_time = self.settings.mpc.sample_time
        self.command_delay = COMPUTATIONAL_DELAYS[self.settings.mpc.computational_delay]
        """Samples between a step's measurement and the sample its command takes effect at (0 or 1)."""
        measurements = self.settings.estimator.measurements
        for name in measurements:
            if name not in model.output_names:
                raise ParameterError(f"The 'estimator.measurements.{name}' setting names no output of the "
                                     f"'{model.params.name}' model; expected one of: {', '.join(model.output_names)}")
        self.measured: tuple[str, ...] = tuple(measurements)
        self.noise_std = np.array([measurements[n] for n in self.measured])
        self.actuators = model.actuators
        self._output_rows = [model.output_index(n) for n in self.measured]
        self._rows: list[list[float]] = []
        self._dropouts = 0
        self._step_dropouts = 0

    # ------------------------------------------------------------------ state
    @property
    def phase(self) -> Phase:
        """The current phase's mode (dive, climb, level, hover)."""
        return self.mission.spec.phase

    @property
    def done(self) -> bool:
        """True once the mission is over: its last leg (or climb) completed, or a leg could not."""
        return self.mission.done

    @property
    def status(self) -> str:
        """How the mission ended (``"completed"``, or why a leg could not complete); ``""`` while it runs."""
        return getattr(self.mission, "status", "")

    @property
    def initial_command(self) -> np.ndarray:
        """The command that acts before the first step's does (after :meth:`reset`, with ``command_delay``
        1): the first phase's trim input, shape (nu,)."""
        return np.array(self.mission.spec.trim.u, dtype=float)

    @functools.cached_property
    def setpoint_names(self) -> tuple[str, ...]:
        """The states any phase of the mission holds, each logged as ``<name>_ref``."""
        return tuple(dict.fromkeys(n for spec in self.mission.phases.values() for n in spec.setpoints))

    @property
    def log_columns(self) -> tuple[tuple[str, str], ...]:
        """``(name, unit)`` of the per-step log, units from the model's tables."""
        return ()

    def log(self) -> dict[str, np.ndarray]:
        """The per-step log as ``{column: array (n_steps,)}``, columns :attr:`log_columns`.

        Row ``k`` is at ``t_k``. With ``command_delay`` 1 its inputs, phase, leg, references and elevator bounds
        are those acting over ``[t_k, t_{k+1})``, which the previous step computed (the first row's: the
        :attr:`initial_command` and the first phase), so that they match the inputs the plant received; the
        other columns are step ``k``'s own (its measurement, estimate, prediction and QP).
        """
        cols = self.log_columns
        data = np.array(self._rows, dtype=float).reshape(-1, len(cols))
        if self.command_delay and len(data):
            first = self._first_acting
            acting = [i for i, (name, _) in enumerate(cols) if name in first]
            data[1:, acting] = data[:-1, acting]
            data[0, acting] = [first[cols[i][0]] for i in acting]
        return {name: data[:, i] for i, (name, _) in enumerate(cols)}

    def _note_first_acting(self) -> None:
        """Before the first step's phase logic: what acts until its command does (:meth:`log`)."""
        spec = self.mission.spec
        low, high = spec.elevator_bounds
        first = {"phase": float(spec.phase), "elevator_low": low, "elevator_high": high}
        if self._legs:
            first["leg"] = spec.leg
        first.update({f"{n}_ref": spec.setpoints.get(n, math.nan) for n in self.setpoint_names})
        first.update(zip(self.model.input_names, self.initial_command.tolist()))
        self._first_acting: dict[str, float] = first

    def _reference_columns(self) -> list[tuple[str, str]]:
        """Log columns shared by every controller: time, phase, references, the inputs applied."""
        m = self.model
        cols = [("t", "s"), ("phase", "-")] + ([("leg", "-")] if self._legs else []) + [("dropouts", "-")]
        cols += [(f"{n}_ref", m.signal(n).unit) for n in self.setpoint_names]
        cols += [(s.name, s.unit) for s in m.inputs]
        return cols

    def _reference_row(self, t: float, spec: PhaseSpec, u: np.ndarray) -> list[float]:
        refs = [spec.setpoints.get(n, math.nan) for n in self.setpoint_names]
        return [t, int(spec.phase), *([spec.leg] if self._legs else []), self._step_dropouts, *refs, *u]

    @functools.cached_property
    def _legs(self) -> bool:
        """Whether the mission is a plan of legs (its logs then carry the leg)."""
        return hasattr(self.mission, "legs")

    # ------------------------------------------------------------------ measurement
    def measurement(self, y: Measurement) -> np.ndarray:
        """The measurement vector over :attr:`measured` from any accepted form of ``y``.

        A non-finite value, or a name a mapping lacks, is a sensor dropout: it stays NaN in the
        vector (the estimator then predicts that signal) and counts in :attr:`dropouts`.

        Raises
        ------
        ParameterError
            If an array has neither the measurement's size nor the plant's output size.
        """
        if isinstance(y, Mapping):
            v = np.array([float(y[n]) if n in y else math.nan for n in self.measured])
        else:
            arr = np.asarray(y, dtype=float).ravel()
            if arr.size == len(self.measured):
                v = arr.copy()
            elif arr.size == self.model.ny:
                v = arr[self._output_rows]
            else:
                raise ParameterError(f"the measurement must have {len(self.measured)} entries "
                                     f"({', '.join(self.measured)}) or {self.model.ny} (the plant outputs). "
                                     f"Got {arr.size} instead.")
        if self.command_delay and not self._rows:
            self._note_first_acting()
        missing = ~np.isfinite(v)
        self._step_dropouts = int(np.count_nonzero(missing))
        if self._step_dropouts:
            v[missing] = math.nan
        self._dropouts += self._step_dropouts
        return v

    @property
    def dropouts(self) -> int:
        """Measurements missing (non-finite) since the last reset (sensor dropouts)."""
        return self._dropouts

    # ------------------------------------------------------------------ limits
    def previous_in_bounds(self, u_prev: np.ndarray, spec: PhaseSpec) -> np.ndarray:
        """The previous command inside the phase's input bounds: across a phase change the
        command-rate limit counts from the new bound (the servo's own rate limit carries the
        actual elevator through zero)."""
        lo, hi = spec.box
        return np.minimum(np.maximum(np.asarray(u_prev, dtype=float), lo), hi)

    def project(self, u: np.ndarray, u_prev: np.ndarray, states: Mapping[str, float], spec: PhaseSpec) -> np.ndarray:
        """Projection onto the hard limits: each input within the phase's bounds, a rate-limited
        command within one sample's rate of ``u_prev``, and a rate-driven actuator within the travel
        its state (``states[actuator.state]``) can reach in one sample. Boxes, so clipping is the
        exact projection; shape (nu,)."""
        dt = self.sample_time
        out = np.empty(len(self.actuators))
        for j, a in enumerate(self.actuators):
            lo, hi = spec.bounds(a)
            if a.kind == POSITION and a.rate_limit is not None:
                lo = max(lo, u_prev[j] - a.rate_limit * dt)
                hi = min(hi, u_prev[j] + a.rate_limit * dt)
            elif a.kind == RATE:
                s = states[a.state]
                lo = max(lo, (a.travel[0] - s) / dt)
                hi = min(hi, (a.travel[1] - s) / dt)
            out[j] = min(max(float(u[j]), lo), hi)
        return out

    def clipped_travel(self, name: str, value: float) -> float:
        """An actuator state clipped to its travel (a noisy estimate may lie past an end stop)."""
        lo, hi = self.model.actuator(name).travel
        return min(max(value, lo), hi)
