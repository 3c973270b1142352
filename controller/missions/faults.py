"""Actuator faults and disturbance bursts for closed-loop runs.

Faults of the vehicle's actuators are small :class:`plant.simulate.Plant` wrappers: they change the
input a plant receives, addressed by the input's name, from a time on, and pass everything else
through, so they work on any plant (:class:`plant.simulate.CasadiPlant`, :class:`fmu.cosim.FmuPlant`)
and stack::

    plant = SlowedActuator(StuckActuator(CasadiPlant(model), "delta_cmd", time=300.0, value=0.1),
                           "piston_speed_cmd", time=0.0, fraction=0.5)

- :class:`StuckActuator` -- an input held at a value from a time on (an elevator stuck at an angle:
  the servo moves the elevator there at its rate limit and it stays);
- :class:`SlowedActuator` -- an input scaled by a fraction from a time on (a piston drive slowed to a
  fraction of its speed);
- :func:`parameter_burst` -- a time-varying parameter vector ``p(t)`` with one parameter raised over
  an interval (a pitch-moment burst: ``hydrodynamics.KM0`` raised, a moment of the raise times V^2),
  for the ``disturbance`` argument of :class:`~plant.simulate.CasadiPlant`.

The controller sees none of this: it measures the plant's outputs as before.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable

import numpy as np

from plant.errors import ParameterError
from plant.model import GliderModel
from plant.simulate import Plant, SignalValues, signal_index
from plant.validate import check_finite

TIME_TOL = 1e-9
"""s: a fault whose time is within this of a sample time acts from that sample on."""


class _InputFault(abc.ABC):
    """A plant wrapper that changes one input, by name, from ``time`` on (shared by the faults)."""

    def __init__(self, plant: Plant, input_name: str, time: float) -> None:
        names = tuple(s.name for s in plant.inputs)
        if input_name not in names:
            raise ParameterError(f"the plant has no input '{input_name}' to fault; it has: {', '.join(names)}")
        self.inner = plant
        self.states, self.inputs, self.outputs = plant.states, plant.inputs, plant.outputs
        self.input_name = input_name
        self.time = check_finite("time", time)
        if self.time < 0:
            raise ParameterError(f"The 'time' argument must be >= 0 s. Got {time!r} instead.")
        self._position = signal_index(names)[input_name]
        self._t = 0.0
        self._sample_time = math.nan

    def reset(self, x0: np.ndarray | None, sample_time: float) -> SignalValues:
        """Start the inner plant at ``x0``; the fault's clock starts at 0 (see :class:`Plant`)."""
        self._t = 0.0
        self._sample_time = float(sample_time)
        return self.inner.reset(x0, sample_time)

    def advance(self, u: np.ndarray) -> SignalValues:
        """One sample with ``u`` held, the faulted input changed once the fault is active."""
        applied = np.array(u, dtype=float)
        if self.active:
            applied[self._position] = self._faulted(float(applied[self._position]))
        self._t += self._sample_time
        return self.inner.advance(applied)

    @property
    def active(self) -> bool:
        """True once the fault acts (from the sample at or after its time)."""
        return self._t >= self.time - TIME_TOL

    @abc.abstractmethod
    def _faulted(self, value: float) -> float:
        """The value the plant receives instead of the commanded ``value``."""


class StuckActuator(_InputFault):
    """An input held at ``value`` from ``time`` on, whatever the controller commands.

    Parameters
    ----------
    plant : Plant
        The plant to wrap.
    input_name : str
        The input that sticks, e.g. ``"delta_cmd"`` (the elevator command, rad).
    time : float
        When it sticks (s from the start of the run), >= 0.
    value : float
        The value it sticks at (the input's unit).
    """

    def __init__(self, plant: Plant, input_name: str, *, time: float, value: float) -> None:
        super().__init__(plant, input_name, time)
        self.value = check_finite("value", value)

    def _faulted(self, value: float) -> float:
        return self.value


class SlowedActuator(_InputFault):
    """An input scaled by ``fraction`` from ``time`` on (a drive slowed to a fraction of its speed).

    Parameters
    ----------
    plant : Plant
        The plant to wrap.
    input_name : str
        The input that is slowed, e.g. ``"piston_speed_cmd"`` (m/s).
    time : float
        When it slows (s from the start of the run), >= 0.
    fraction : float
        Share of the commanded value the plant receives, in [0, 1].
    """

    def __init__(self, plant: Plant, input_name: str, *, time: float, fraction: float) -> None:
        super().__init__(plant, input_name, time)
        self.fraction = check_finite("fraction", fraction)
        if not 0.0 <= self.fraction <= 1.0:
            raise ParameterError(f"The 'fraction' argument must be in [0, 1]. Got {fraction!r} instead.")

    def _faulted(self, value: float) -> float:
        return self.fraction * value


def parameter_burst(model: GliderModel, params: np.ndarray, name: str, *, start: float, duration: float,
                    increase: float) -> Callable[[float], np.ndarray]:
    """``p(t)``: the parameter vector ``params`` with ``name`` raised by ``increase`` during
    ``[start, start + duration)`` (s).

    Parameters
    ----------
    model : GliderModel
        The plant's model (its parameter names give the position of ``name``).
    params : numpy.ndarray, shape (n_params,)
        The plant's parameter vector outside the burst.
    name : str
        A parameter name, e.g. ``"hydrodynamics.KM0"`` (kg: a pitch moment of ``increase * V^2`` N m).
    start, duration : float
        Start (>= 0) and length (> 0) of the burst (s).
    increase : float
        Added to the parameter during the burst (its unit).

    Returns
    -------
    callable
        ``p(t) -> numpy.ndarray`` of shape (n_params,), for ``CasadiPlant(disturbance=...)``.
    """
    if name not in model.parameter_names:
        raise ParameterError(f"unknown parameter '{name}'; expected one of: {', '.join(model.parameter_names)}")
    start = check_finite("start", start)
    duration = check_finite("duration", duration)
    if start < 0 or duration <= 0:
        raise ParameterError(f"A burst needs start >= 0 s and duration > 0 s. Got start {start!r}, "
                             f"duration {duration!r} instead.")
    base = np.array(params, dtype=float)
    raised = base.copy()
    raised[model.parameter_index(name)] += check_finite("increase", increase)
    end = start + duration

    def p(t: float) -> np.ndarray:
        return raised if start - TIME_TOL <= t < end - TIME_TOL else base

    return p
