"""The hydrodynamic force model, written once for CasADi symbols and NumPy arrays.

Attached flow (seed eqs 56-58), used up to the stall angle ``alpha_s``::

    CL_a = KL0 + KL alpha + KL_delta delta
    CD_a = KD0 + KD alpha^2 + KD_delta |delta|        (drag_form "abs"; "square": KD_delta delta^2)
    CM_a = KM0 + KM alpha + KM_delta delta

Separated flow (cross-flow model, every angle): in body axes a normal force ``KD90 V^2 sin(a)|sin(a)|``
and an axial force ``KD0 V^2 cos(a)|cos(a)|`` -- the cross-flow drag of a slender body at incidence
(Allen & Perkins, NACA Report 1048, 1951; the normal force of a flat plate, Hoerner, *Fluid-Dynamic
Drag*, 1965, ch. 3) -- so at 90 deg the heave force is ``-KD90 v3|v3|``, and a moment
``KM90 V^2 sin(a)|sin(a)|`` of that normal force about the CB, plus ``KMsep V^2 sin(a) cos(a)``, the share
of the Munk moment ``(m_f3 - m_f1) v1 v3`` (which the equations of motion carry at every angle) that
separated flow does not develop::

    CL_s = sin(a) cos(a) (KD90 |sin(a)| - KD0 |cos(a)|)
    CD_s = KD90 |sin(a)|^3 + KD0 |cos(a)|^3
    CM_s = KM90 sin(a) |sin(a)| + KMsep sin(a) cos(a)

A stalled plate's pressure centre moves to its mid-chord, where its normal force is part of ``KM90``, so
its potential moment is gone; a body of revolution keeps its slender-body moment only ahead of the
station where its after-body separates (Hopkins), as in attached flow. ``KMsep = 0`` keeps the whole
Munk moment past the stall (files that do not give it).

Between ``alpha_s`` and ``alpha_s + width`` the coefficients blend from the attached to the separated
values with the quintic smooth step ``s(t) = 10 t^3 - 15 t^4 + 6 t^5`` (continuous to the second
derivative), as post-stall models for wings do (Viterna & Janetzke, NASA TM-82944, 1982). So the
forces are eqs 56-58 exactly for ``|alpha| <= alpha_s``, bounded for every angle in (-180, 180] deg,
and backwards flight meets the axial drag ``KD0``. Past stall the forms do not fall off: the
cross-flow lift ``CL_s`` grows with the angle to its maximum between about 45 and 55 deg (at
``tan^2(a) = 2`` for ``KD0 = 0``: 54.7 deg) and falls to zero at 90 deg, where the drag is ``KD90``;
the cross-flow moment grows steadily to ``KM90`` at 90 deg, where the Munk moment and its correction vanish.

The pitch damping (:func:`damping_moment`) is ``Kq q V^2`` (or the strip theory's ``Kq q V V_d``),
which vanishes at rest, plus ``Kqq q |q|``: the cross-flow drag of the hull sections swept by a pitch
rate, the damping that remains at rest (continuously differentiable, zero Jacobian at ``q = 0``).

Without ``stall_angle`` in the coefficient mapping (a fit's own coefficients) the forces are eqs 56-58
at every angle: the model the least-squares fit identifies.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

DAMPING_SPEED_FLOOR = 1e-3
"""Speed (m/s) added in quadrature to V in the 'qV' pitch damping, ``q sqrt(V^2 + floor^2)``: smooth at
rest, and 2e-6 of the damping at 0.5 m/s."""

ABS_DRAG, SQUARE_DRAG = "abs", "square"
"""Forms of the elevator drag (``elevator.drag_form``)."""


def _symbolic(*values: Any) -> bool:
    return any(isinstance(v, (ca.SX, ca.MX, ca.DM)) for v in values)


def _abs(value: Any) -> Any:
    return ca.fabs(value) if _symbolic(value) else np.abs(value)


def _sin(value: Any) -> Any:
    return ca.sin(value) if _symbolic(value) else np.sin(value)


def _cos(value: Any) -> Any:
    return ca.cos(value) if _symbolic(value) else np.cos(value)


def _clip01(value: Any) -> Any:
    return ca.fmin(ca.fmax(value, 0.0), 1.0) if _symbolic(value) else np.clip(value, 0.0, 1.0)


def _blend(w: Any, attached: Any, separated: Any) -> Any:
    """``(1 - w) attached + w separated``, exactly ``separated`` where ``w = 1`` (the attached polynomials,
    unbounded in alpha, never enter there: no ``inf - inf`` far outside their range)."""
    mixed = attached + w * (separated - attached)
    if _symbolic(w, attached, separated):
        return ca.if_else(w < 1.0, mixed, separated)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.where(w < 1.0, mixed, separated)


def separation(alpha: Any, stall_angle: Any, width: Any) -> Any:
    """Weight of the separated-flow coefficients at ``alpha`` (rad): 0 up to the stall angle, 1 from
    ``stall_angle + width`` on, the quintic smooth step between."""
    t = _clip01((_abs(alpha) - stall_angle) / width)
    return t ** 3 * (10.0 - 15.0 * t + 6.0 * t ** 2)


def elevator_drag(delta: Any, k: Mapping[str, Any], drag_form: str = ABS_DRAG, abs_delta: Any = None) -> Any:
    """Drag coefficient of the elevator (kg/m): ``KD_delta |delta|`` or ``KD_delta delta^2``.

    ``abs_delta`` replaces ``|delta|`` in the "abs" form: ``side * delta`` (``side`` = +1 or -1) is the
    branch of ``|delta|`` on that side of zero, whose derivative at ``delta = 0`` is the one-sided one.
    """
    kd = k.get("KD_delta", 0.0)
    if drag_form == SQUARE_DRAG:
        return kd * delta ** 2
    return kd * (_abs(delta) if abs_delta is None else abs_delta)


def force_coefficients(alpha: Any, delta: Any, q: Any, k: Mapping[str, Any], *, drag_form: str = ABS_DRAG,
                       abs_delta: Any = None) -> tuple[Any, Any, Any]:
    """``(CL, CD, CM)`` such that ``L = CL V^2``, ``D = CD V^2``, ``M = CM V^2``.

    Parameters
    ----------
    alpha : angle of attack (rad), any value
    delta : elevator angle (rad), positive trailing edge down
    q : pitch rate (rad/s), for the ``Kq q`` term of the 'qV2' pitch damping (pass 0 otherwise)
    k : mapping of the coefficients (:data:`plant.hydro.COEFFICIENTS`; missing elevator terms count as
        zero) and, for the large-angle model, ``stall_angle`` and ``stall_width`` (rad)
    drag_form : {"abs", "square"}
        The elevator drag's form (``elevator.drag_form``).
    abs_delta : optional
        For "abs": what stands for ``|delta|`` (see :func:`elevator_drag`).
    """
    CL = k["KL0"] + k["KL"] * alpha + k.get("KL_delta", 0.0) * delta
    CD = k["KD0"] + k["KD"] * alpha ** 2 + elevator_drag(delta, k, drag_form, abs_delta)
    CM = k["KM0"] + k["KM"] * alpha + k.get("KM_delta", 0.0) * delta
    if "stall_angle" in k:
        s, c = _sin(alpha), _cos(alpha)
        sa, ca_ = _abs(s), _abs(c)
        CL_s = s * c * (k["KD90"] * sa - k["KD0"] * ca_)
        CD_s = k["KD90"] * sa ** 3 + k["KD0"] * ca_ ** 3
        CM_s = k["KM90"] * s * sa + k.get("KMsep", 0.0) * s * c
        w = separation(alpha, k["stall_angle"], k["stall_width"])
        CL, CD, CM = (_blend(w, a, b) for a, b in ((CL, CL_s), (CD, CD_s), (CM, CM_s)))
    return CL, CD, CM + k.get("Kq", 0.0) * q


def damping_moment(q: Any, V2: Any, k: Mapping[str, Any], damping_form: str = "qV2") -> Any:
    """Pitch-damping moment (N m) at pitch rate ``q`` (rad/s) and squared speed ``V2`` (m^2/s^2).

    ``"qV2"``: ``Kq q V^2``; ``"qV"`` (strip theory): ``Kq q V damping_speed`` with
    ``V = sqrt(V2 + DAMPING_SPEED_FLOOR^2)``, equal to the 'qV2' form at ``V = damping_speed``. Both add
    the damping at rest ``Kqq q |q|`` (``Kqq`` missing from ``k`` counts as zero).
    """
    at_rest = k.get("Kqq", 0.0) * q * _abs(q)
    if damping_form == "qV":
        root = ca.sqrt if _symbolic(V2) else np.sqrt
        return k["Kq"] * q * k["damping_speed"] * root(V2 + DAMPING_SPEED_FLOOR ** 2) + at_rest
    return k["Kq"] * q * V2 + at_rest


def lift_drag_moment(V: Any, alpha: Any, delta: Any, k: Mapping[str, Any], q: Any = 0.0, *,
                     drag_form: str = ABS_DRAG) -> tuple[Any, Any, Any]:
    """Lift L (N), drag D (N) and pitching moment M (N m) at speed V (m/s); eqs 56-58 (see the module)."""
    CL, CD, CM = force_coefficients(alpha, delta, q, k, drag_form=drag_form)
    V2 = V ** 2
    return CL * V2, CD * V2, CM * V2


def at_rest_zero(value: Any, V2: Any) -> Any:
    """``value`` where the speed is not zero and 0 at rest (CasADi symbols; NumPy values pass through).

    The forces are ``V^2`` times bounded functions of the flow direction, so both they and their
    Jacobian vanish at rest; automatic differentiation through ``atan2`` and ``sqrt`` gives NaN there
    (0 times infinity), which this removes without touching any other point.
    """
    if _symbolic(value, V2):
        return ca.if_else(V2 > 0, value, 0.0)
    return value


def body_force(v1: Any, v3: Any, CL: Any, CD: Any) -> tuple[Any, Any]:
    """Body-frame hydrodynamic force ``(F1, F3)`` (N) from the coefficients of lift and drag.

    ``F1 = L sin(alpha) - D cos(alpha)``, ``F3 = -L cos(alpha) - D sin(alpha)`` with
    ``sin(alpha) = v3/V``, ``cos(alpha) = v1/V`` and ``L = CL V^2``, ``D = CD V^2``, written so that
    only one square root appears; zero at rest (:func:`at_rest_zero`).
    """
    V2 = v1 ** 2 + v3 ** 2
    V = V2 ** 0.5
    return at_rest_zero((CL * v3 - CD * v1) * V, V2), at_rest_zero((-CL * v1 - CD * v3) * V, V2)


def fitted_range_text(alpha_max: float, speed_min: float, speed_max: float) -> str:
    """``"|alpha| <= 12 deg, 0.25..1.5 m/s"``: a fitted range as text."""
    return f"|alpha| <= {math.degrees(alpha_max):.4g} deg, {speed_min:.4g}..{speed_max:.4g} m/s"
