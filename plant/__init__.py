"""The HTAUV glide plant: parameters, CasADi model, hydrodynamics, trim, simulation, linearisation."""

from plant.errors import (
                          DataError,
                          FMUError,
                          HtauvError,
                          LinearizationError,
                          OutputError,
                          ParameterError,
                          SolverError,
                          TrimError,
)
from plant.model import GliderModel, Signal
from plant.params import HtauvParams, SlocumParams, load_params

__all__ = [
    "DataError", "FMUError", "GliderModel", "HtauvError", "HtauvParams", "LinearizationError", "OutputError",
    "ParameterError", "Signal", "SlocumParams", "SolverError", "TrimError", "load_params",
]
