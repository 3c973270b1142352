"""Simulation of the glide model: open-loop runs, one-sample maps and sampled plants.

* :func:`simulate` -- an open-loop run over a time grid (:mod:`plant.simulate.run`), returning a
  :class:`SimulationResult` (:mod:`plant.simulate.result`), which reports its excursion outside the
  hydrodynamics' fitted range (:mod:`plant.simulate.excursion`);
* :func:`rk4_step`, :func:`step_function` -- the RK4 step written once and the one-sample maps
  (:mod:`plant.simulate.steps`);
* :class:`Plant`, :class:`CasadiPlant`, :class:`SignalValues` -- what a closed loop drives
  (:mod:`plant.simulate.sampled`).
"""

from plant.simulate.excursion import FittedRangeExcursion, fitted_range_excursion
from plant.simulate.result import SimulationResult, signal_columns, signal_history, unknown_signal
from plant.simulate.run import LEVEL_GLIDE_SPEED, MAX_SAMPLES, InputSpec, level_glide_state, simulate
from plant.simulate.sampled import CasadiPlant, Plant, SignalValues, signal_index
from plant.simulate.steps import DEFAULT_ATOL, DEFAULT_RTOL, METHODS, integrator, rk4_step, step_function

__all__ = [
    "DEFAULT_ATOL", "DEFAULT_RTOL", "LEVEL_GLIDE_SPEED", "MAX_SAMPLES", "METHODS", "CasadiPlant",
    "FittedRangeExcursion", "InputSpec", "Plant", "SignalValues", "SimulationResult", "fitted_range_excursion",
    "integrator", "level_glide_state", "rk4_step", "signal_columns", "signal_history", "signal_index", "simulate",
    "step_function", "unknown_signal",
]
