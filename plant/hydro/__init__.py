"""Hydrodynamic model of the vehicle (seed eqs 54-58, extended to every angle) and its fit from tables.

:func:`force_coefficients` (in :mod:`plant.hydro.forces`) is written once and evaluated both on
CasADi symbols (inside :class:`~plant.model.GliderModel`) and on NumPy arrays (fitting, trim,
plots). Up to the stall angle it is eqs 56-58::

    L = (KL0 + KL alpha + KL_delta delta) V^2
    D = (KD0 + KD alpha^2 + KD_delta |delta|) V^2        (or KD_delta delta^2: elevator.drag_form)
    M = (KM0 + KM alpha + KM_delta delta) V^2

beyond it the coefficients blend into a cross-flow model defined at every angle (see
:mod:`plant.hydro.forces`). The pitch damping is :func:`damping_moment` (``Kq q V^2``, or
``Kq q V damping_speed``). Lift acts perpendicular to the flow (up for positive alpha), drag
against it; :func:`body_force` turns them into body-frame components (eqs 54-55).
"""

from __future__ import annotations

import dataclasses

from plant.hydro.forces import (
    DAMPING_SPEED_FLOOR,
    at_rest_zero,
    body_force,
    damping_moment,
    elevator_drag,
    fitted_range_text,
    force_coefficients,
    lift_drag_moment,
    separation,
)
from plant.params import ROLE_COEFFICIENT, Elevator, Hydrodynamics


def _coefficient_fields() -> tuple[dataclasses.Field, ...]:
    return tuple(f for cls in (Hydrodynamics, Elevator) for f in dataclasses.fields(cls)
                 if f.metadata.get("role") == ROLE_COEFFICIENT)


COEFFICIENTS: tuple[str, ...] = tuple(f.name for f in _coefficient_fields())
"""Names of the hydrodynamic coefficients, as in the parameter files (from the parameter metadata)."""

COEFFICIENT_UNITS: dict[str, str] = {f.name: f.metadata["unit"] for f in _coefficient_fields()}
"""SI unit of each coefficient in the dimensional form with the elevator drag on ``|delta|``
(:func:`plant.params.parameter_specs` gives the unit of a set's own forms)."""

FORCES: tuple[str, ...] = ("L", "D", "M")
"""Lift, drag and pitching moment, in the order :func:`lift_drag_moment` returns them."""

FORCE_COEFFICIENTS: dict[str, tuple[str, ...]] = {
    force: tuple(f.name for f in _coefficient_fields() if f.metadata["force"] == force and f.metadata["fitted"])
    for force in FORCES}
"""The coefficients a steady-flow table identifies, per force they scale (``"L"``, ``"D"``, ``"M"``)."""

SHAPE_KEYS: tuple[str, ...] = ("stall_angle", "stall_width", "damping_speed")
"""Parameters of ``[hydrodynamics]`` besides the coefficients that :func:`force_coefficients` and
:func:`damping_moment` read from their mapping."""

__all__ = ["COEFFICIENTS", "COEFFICIENT_UNITS", "DAMPING_SPEED_FLOOR", "FORCES", "FORCE_COEFFICIENTS",
           "SHAPE_KEYS", "at_rest_zero", "body_force", "damping_moment", "elevator_drag", "fitted_range_text",
           "force_coefficients", "lift_drag_moment", "separation"]
