"""Parameter sets of the vehicles, loaded from and saved to TOML files.

Two kinds of vehicle are supported, each a frozen dataclass:

* :class:`HtauvParams` -- the hybrid twin AUV: a piston buoyancy engine in each
  hull (synchronised, so one piston of the two hulls' mass) whose displacement
  ``d_p`` both sets the net buoyancy and moves the piston mass, plus a pair of
  tail elevators.
* :class:`SlocumParams` -- the Slocum-like reference glider of the
  Leonard-Graver papers: a sliding battery mass and a separate ballast pump,
  no elevator. It exists to validate the model against published equilibria.

Each vehicle is one entry of :data:`~plant.params.vehicles.VEHICLES`, which declares its
capabilities (buoyancy state and input, elevator, thrusters, ...): the rest of the toolkit asks those,
never the kind.

A TOML file has a top-level ``kind`` (``"htauv"`` or ``"slocum"``), a ``name``
and one table per section (:mod:`plant.params.sections`). Every value is in SI units (angles in
rad). Unknown keys, missing required keys, wrong types, non-finite values and values outside the
documented range raise :class:`~plant.errors.ParameterError` naming the key; keys added after the
first files (the water column, the large-angle hydrodynamics, the structural options) are optional
with documented defaults. :func:`save_params` writes a set back, exactly.

Presets ship with the package and are selected by name: ``load_params("htauv")``
or ``load_params("slocum")``; any other string is taken as a file path.
"""

from plant.params.fields import ROLE_COEFFICIENT
from plant.params.load import PRESETS, load_params, params_from_dict, params_to_dict, replace_params, with_values
from plant.params.save import params_to_toml, save_params
from plant.params.sections import (
    DAMPING_FORMS,
    DRAG_FORMS,
    FORMS,
    Ballast,
    Body,
    Elevator,
    Energy,
    Environment,
    HtauvParams,
    Hydrodynamics,
    Params,
    Piston,
    SlidingMass,
    SlocumParams,
    Thruster,
)
from plant.params.specs import ParameterSpec, coefficient_unit, field_of, options, parameter_specs, section_classes
from plant.params.vehicles import (
    KINDS,
    VEHICLES,
    Vehicle,
    elevator_drag_form,
    present_sections,
    vehicle,
    vehicle_of,
)

__all__ = [
    "DAMPING_FORMS", "DRAG_FORMS", "FORMS", "KINDS", "PRESETS", "ROLE_COEFFICIENT", "VEHICLES", "Ballast", "Body",
    "Elevator", "Energy", "Environment", "HtauvParams", "Hydrodynamics", "ParameterSpec", "Params", "Piston",
    "SlidingMass", "SlocumParams", "Thruster", "Vehicle", "coefficient_unit", "elevator_drag_form", "field_of",
    "load_params", "options", "parameter_specs", "params_from_dict", "params_to_dict", "params_to_toml",
    "present_sections", "replace_params", "save_params", "section_classes", "vehicle", "vehicle_of", "with_values",
]
