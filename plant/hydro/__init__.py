"""Hydrodynamic model of the vehicle (seed eqs 54-58) and its least-squares fit from tables.

:func:`lift_drag_moment` is written once and evaluated both on CasADi symbols
(inside :class:`~plant.model.GliderModel`) and on NumPy arrays (fitting,
plots)::

    L = (KL0 + KL alpha + KL_delta delta) V^2
    D = (KD0 + KD alpha^2 + KD_delta |delta|) V^2
    M = (KM0 + KM alpha + KM_delta delta) V^2 + Kq q V^2

Lift acts perpendicular to the flow (up for positive alpha), drag against
it; :func:`body_force` turns them into body-frame components (eqs 54-55).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import casadi as ca

from plant.params import ROLE_COEFFICIENT, Elevator, Hydrodynamics


def _coefficient_fields() -> tuple[dataclasses.Field, ...]:
    return tuple(f for cls in (Hydrodynamics, Elevator) for f in dataclasses.fields(cls)
                 if f.metadata["role"] == ROLE_COEFFICIENT)


COEFFICIENTS: tuple[str, ...] = tuple(f.name for f in _coefficient_fields())
"""Names of the hydrodynamic coefficients, as in the parameter files (from the parameter metadata)."""

COEFFICIENT_UNITS: dict[str, str] = {f.name: f.metadata["unit"] for f in _coefficient_fields()}
"""SI unit of each coefficient."""

FORCES: tuple[str, ...] = ("L", "D", "M")
"""Lift, drag and pitching moment, in the order :func:`lift_drag_moment` returns them."""

FORCE_COEFFICIENTS: dict[str, tuple[str, ...]] = {
    force: tuple(f.name for f in _coefficient_fields() if f.metadata["force"] == force and f.metadata["fitted"])
    for force in FORCES}
"""The coefficients a steady-flow table identifies, per force they scale (``"L"``, ``"D"``, ``"M"``)."""


def _abs(value: Any) -> Any:
    return ca.fabs(value) if isinstance(value, (ca.SX, ca.MX, ca.DM)) else abs(value)


def force_coefficients(alpha: Any, delta: Any, q: Any, k: Mapping[str, Any]) -> tuple[Any, Any, Any]:
    """``(CL, CD, CM)`` such that ``L = CL V^2``, ``D = CD V^2``, ``M = CM V^2``.

    Parameters
    ----------
    alpha : angle of attack (rad)
    delta : elevator angle (rad), positive trailing edge down
    q : pitch rate (rad/s)
    k : mapping of :data:`COEFFICIENTS` to values (missing elevator terms count as zero)
    """
    CL = k["KL0"] + k["KL"] * alpha + k.get("KL_delta", 0.0) * delta
    CD = k["KD0"] + k["KD"] * alpha ** 2 + k.get("KD_delta", 0.0) * _abs(delta)
    CM = k["KM0"] + k["KM"] * alpha + k.get("KM_delta", 0.0) * delta + k.get("Kq", 0.0) * q
    return CL, CD, CM


def lift_drag_moment(V: Any, alpha: Any, delta: Any, k: Mapping[str, Any], q: Any = 0.0) -> tuple[Any, Any, Any]:
    """Lift L (N), drag D (N) and pitching moment M (N m) at speed V (m/s); eqs 56-58."""
    CL, CD, CM = force_coefficients(alpha, delta, q, k)
    V2 = V ** 2
    return CL * V2, CD * V2, CM * V2


def body_force(v1: Any, v3: Any, CL: Any, CD: Any) -> tuple[Any, Any]:
    """Body-frame hydrodynamic force ``(F1, F3)`` (N) from the coefficients of lift and drag.

    ``F1 = L sin(alpha) - D cos(alpha)``, ``F3 = -L cos(alpha) - D sin(alpha)`` with
    ``sin(alpha) = v3/V``, ``cos(alpha) = v1/V`` and ``L = CL V^2``, ``D = CD V^2``, written so that
    only one square root appears.
    """
    V = (v1 ** 2 + v3 ** 2) ** 0.5
    return (CL * v3 - CD * v1) * V, (-CL * v1 - CD * v3) * V
