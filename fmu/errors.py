"""The errors of the FMU layer: building, loading and stepping FMUs."""

from __future__ import annotations

from plant.errors import HtauvError, PlantStepError


class FMUError(HtauvError, RuntimeError):
    """Building, loading or stepping an FMU failed."""


class FMUStepError(FMUError, PlantStepError):
    """An FMU's doStep failed: the sampled plant could not advance (a closed loop ends the run there)."""
