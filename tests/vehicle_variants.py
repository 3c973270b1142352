"""A variant of the htauv preset that pitches over into its glides from rest, for the checks whose subject is
not the preset's deep stall (README, "A finding of the geometry: a deep stall").

The preset from its geometry, released slowly (from rest, or from a hover), settles into a steady descent at
48 deg of incidence where the elevator has no authority. Checks of the solvers' agreement over a whole
mission or of a gliding leg's energy per km fly this variant, whose glides start as the earlier preset's did.
"""

from __future__ import annotations

from plant.model import GliderModel
from plant.params import replace_params

PITCHING_OVER = {"body": {"added_mass_x": 4.0, "added_mass_z": 75.0}, "hydrodynamics": {"KM90": -188.0}}
"""The htauv with the earlier preset's added masses (a Munk moment of 71 instead of 130 kg) and cross-flow centre
(0.55 m aft of the CB instead of 0.17 m)."""


def pitching_over(model: GliderModel) -> GliderModel:
    """``model`` with :data:`PITCHING_OVER`'s values."""
    return model.with_params(replace_params(model.params, **PITCHING_OVER))
