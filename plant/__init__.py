"""The HTAUV glide plant: parameters, CasADi model, hydrodynamics, trim, simulation, linearisation."""

from plant.errors import (
                          DataError,
                          HtauvError,
                          LinearizationError,
                          OutputError,
                          ParameterError,
                          PlantStepError,
                          SolverError,
                          TrimError,
)
from plant.model import GliderModel, Signal
from plant.params import HtauvParams, SlocumParams, load_params

__all__ = [
    "DataError", "GliderModel", "HtauvError", "HtauvParams", "LinearizationError", "OutputError",
    "ParameterError", "PlantStepError", "Signal", "SlocumParams", "SolverError", "TrimError", "load_params",
]
