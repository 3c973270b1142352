"""Sampled plants: what a closed loop drives, one sample at a time.

A :class:`Plant` is reset to a state, then advanced one sample at a time with the inputs held
(zero-order hold), and returns its signals by name. :class:`CasadiPlant` is the nonlinear model
on CVODES or on fixed-step RK4; :class:`fmu.cosim.FmuPlant` is the exported FMU through FMPy. The
closed-loop engine (:func:`controller.missions.closed_loop.run_mission`) drives either through this
interface only::

    values = plant.reset(x0, sample_time)     # SignalValues at t = 0
    values = plant.advance(u)                 # after one sample with u held
    values["theta"], values.take(("z", "theta"))
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, Protocol

import casadi as ca
import numpy as np

from plant import interrupts
from plant.errors import ParameterError, PlantStepError
from plant.model import GliderModel, Signal
from plant.simulate.buffered import BufferedFunction
from plant.simulate.steps import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    METHODS,
    compiled_step_map,
    step_function,
    structure_key,
)
from plant.validate import check_positive, check_vector

_FUSED: dict[tuple[str, float, int], ca.Function] = {}
"""The one-sample maps with outputs of the compiled plants, by model structure
(:func:`plant.simulate.steps.structure_key`), sample time and step count."""


class SignalValues(Mapping[str, float]):
    """Values of named signals at one instant: a read-only mapping over one array.

    Parameters
    ----------
    names : tuple of str
        Signal names; a name listed twice (a state that is also an output) keeps its first place.
    values : numpy.ndarray, shape (len(names),)
        Kept as :attr:`array` (``values()`` is the mapping's own method).
    index : dict, optional
        ``{name: position}``, shared between the samples of one plant.
    """

    __slots__ = ("_index", "array", "names")

    def __init__(self, names: tuple[str, ...], values: np.ndarray,
                 index: dict[str, int] | None = None) -> None:
        self.names = names
        self.array = values
        self._index = index if index is not None else signal_index(names)

    def __getitem__(self, name: str) -> float:
        try:
            return float(self.array[self._index[name]])
        except KeyError:
            raise KeyError(f"unknown signal '{name}'; expected one of: {', '.join(self._index)}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)

    def take(self, names: Sequence[str]) -> np.ndarray:
        """The values of ``names``, shape (len(names),)."""
        return self.array[self.positions(names)]

    def positions(self, names: Sequence[str]) -> np.ndarray:
        """Positions of ``names`` in :attr:`array` (to index many samples of one plant at once)."""
        try:
            return np.array([self._index[n] for n in names], dtype=int)
        except KeyError as exc:
            raise KeyError(f"unknown signal {exc}; expected one of: {', '.join(self._index)}") from None


def signal_index(names: Sequence[str]) -> dict[str, int]:
    """``{name: first position}`` of a name sequence."""
    index: dict[str, int] = {}
    for i, name in enumerate(names):
        index.setdefault(name, i)
    return index


class Plant(Protocol):
    """What a closed loop needs of a plant.

    Attributes
    ----------
    states, inputs, outputs : tuple of Signal
        Names, units and descriptions; ``advance`` takes the inputs in this order.
    """

    states: tuple[Signal, ...]
    inputs: tuple[Signal, ...]
    outputs: tuple[Signal, ...]

    def reset(self, x0: np.ndarray | None, sample_time: float) -> SignalValues:
        """Start at the state ``x0`` (default: the plant's own start) at t = 0, to be advanced in
        steps of ``sample_time`` seconds; return the states and outputs there."""
        ...

    def advance(self, u: np.ndarray) -> SignalValues:
        """Advance one sample with the inputs ``u`` held; return the states and outputs after it.

        A plant that cannot advance (its integrator gives up, an FMU's step fails) raises
        :class:`~plant.errors.PlantStepError`, which a closed loop records as the end of the run.
        """
        ...


class CasadiPlant:
    """The nonlinear CasADi model as a sampled plant.

    Parameters
    ----------
    model : GliderModel
    method : {"cvodes", "rk4"}
        Variable-step CVODES (``rtol``, ``atol``), or fixed-step RK4 of ``rk4_step`` seconds.
    rk4_step : float, optional
        Internal RK4 step (s) with ``method="rk4"``; it must divide the sample time. This is the
        integrator of a Co-Simulation FMU built with that step.
    params : array_like, shape (n_params,), optional
        Plant parameter vector (default ``model.p0``); it may differ from a controller's model.
    disturbance : callable, optional
        ``p(t) -> (n_params,)``: a time-varying parameter vector, evaluated at the start of each
        sample; overrides ``params``.
    compiled : bool, default False
        With ``method="rk4"``: compile the RK4 step to machine code with the system C compiler
        (CasADi's JIT; about 0.3 s once per process and step), which makes a sample about five times
        cheaper; the same arithmetic as the interpreted step.
    """

    def __init__(self, model: GliderModel, *, method: str = "cvodes", rk4_step: float | None = None,
                 rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, params: np.ndarray | None = None,
                 disturbance: Callable[[float], np.ndarray] | None = None, compiled: bool = False) -> None:
        if method not in METHODS:
            raise ParameterError(f"The 'method' argument must be one of {', '.join(METHODS)}. "
                                 f"Got {method!r} instead.")
        if method == "rk4":
            if rk4_step is None:
                raise ParameterError("The 'rk4_step' argument is needed with method 'rk4': the internal step "
                                     "in seconds.")
            check_positive("rk4_step", rk4_step, "seconds")
        elif rk4_step is not None:
            raise ParameterError(f"The 'rk4_step' argument applies to method 'rk4'. Got method {method!r}.")
        if compiled and method != "rk4":
            raise ParameterError(f"The 'compiled' argument applies to method 'rk4'. Got method {method!r}.")
        self.compiled = bool(compiled)
        self.model = model
        self.states, self.inputs, self.outputs = model.states, model.inputs, model.outputs
        self.method = method
        self.rk4_step = rk4_step
        self.rtol = check_positive("rtol", rtol)
        self.atol = check_positive("atol", atol)
        self.params = model.p0 if params is None else check_vector("params", params, model.n_params,
                                                                     model.parameter_names)
        self.disturbance = disturbance
        self._names = model.state_names + model.output_names
        self._index = signal_index(self._names)
        self._steps: dict[float, BufferedFunction] = {}
        self._step: BufferedFunction | None = None
        self.sample_time = math.nan
        self.time = 0.0
        self.x = np.zeros(model.nx)
        self.u = np.zeros(model.nu)

    def _substeps(self, Ts: float) -> int:
        """RK4 steps per sample; the RK4 step must divide the sample time."""
        step = float(self.rk4_step) if self.rk4_step is not None else math.nan
        substeps = round(Ts / step) if math.isfinite(step) else 0
        if substeps < 1 or abs(substeps * step - Ts) > 1e-9 * Ts:
            raise ParameterError(f"The 'rk4_step' argument must divide the sample time {Ts!r} s. "
                                 f"Got {self.rk4_step!r} instead.")
        return substeps

    def step_map(self, sample_time: float) -> ca.Function:
        """The one-sample map ``x_next = F(x, u, p)`` of ``sample_time`` seconds."""
        Ts = check_positive("sample_time", sample_time, "seconds")
        if self.rk4_step is not None:
            return step_function(self.model, Ts, method="rk4", substeps=self._substeps(Ts))
        return step_function(self.model, Ts, rtol=self.rtol, atol=self.atol)

    def _sample(self, sample_time: float) -> BufferedFunction:
        """``(x, u, p) -> (x_next, y_next)``: one sample and the outputs after it, in one evaluation on
        bound arrays (built once per sample time)."""
        Ts = float(sample_time)
        if Ts not in self._steps:
            if not self.compiled:
                self._steps[Ts] = BufferedFunction(self._fused(self.step_map(Ts)))
            else:
                # the compiled plant's map depends on the equations, sample time and step only: shared
                key = (structure_key(self.model), Ts, self._substeps(Ts))
                if key not in _FUSED:
                    _FUSED[key] = self._fused(compiled_step_map(self.model, Ts, self._substeps(Ts)))
                self._steps[Ts] = BufferedFunction(_FUSED[key])
        return self._steps[Ts]

    def _fused(self, F: ca.Function) -> ca.Function:
        """``(x, u, p) -> (x_next, y_next)`` from a step map ``F(x, u, p) -> x_next``."""
        sym: Any = ca.SX if self.rk4_step is not None and not self.compiled else ca.MX
        x, u = sym.sym("x", self.model.nx), sym.sym("u", self.model.nu)
        p = sym.sym("p", self.model.n_params)
        x_next = F(x, u, p)
        return ca.Function("sample", [x, u, p], [x_next, self.model.h(x_next, u, p)])

    def reset(self, x0: np.ndarray | None, sample_time: float) -> SignalValues:
        """Start at ``x0`` (shape (nx,), required) at t = 0; see :class:`Plant`."""
        if x0 is None:
            raise ParameterError("The CasADi plant needs a start state x0 (shape (nx,)).")
        self._step = self._sample(check_positive("sample_time", sample_time, "seconds"))
        self.sample_time = float(sample_time)
        self.x = check_vector("x0", x0, self.model.nx, self.model.state_names).copy()
        self.u = np.zeros(self.model.nu)
        self.time = 0.0
        return SignalValues(self._names, np.concatenate([self.x, self.model.output(self.x, self.u)]), self._index)

    def advance(self, u: np.ndarray) -> SignalValues:
        """One sample with ``u`` (shape (nu,)) held; see :class:`Plant`."""
        if self._step is None:
            raise ParameterError("reset the plant before advancing it")
        p = self.disturbance(self.time) if self.disturbance is not None else self.params
        self.u = np.asarray(u, dtype=float)
        try:
            with interrupts.deferred():  # Ctrl-C is raised after the step, not inside CasADi's callback
                x_next, y_next = self._step(self.x, self.u, p)
        except RuntimeError as exc:
            interrupts.check()  # CasADi fails the step when Ctrl-C lands in its callback: stop, not a failure
            raise PlantStepError(f"plant integration failed at t = {self.time:g} s: {exc}") from None
        self.x = x_next.copy()
        self.time += self.sample_time
        return SignalValues(self._names, np.concatenate([x_next, y_next]), self._index)

