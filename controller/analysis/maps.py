"""The stability map and the zero-deflection glide family.

:func:`stability_map`, :func:`zero_deflection_glides` -- the least-damped eigenvalue over a
grid of steady glides, or along the glides with the pitch actuator at zero; only the
:func:`~controller.analysis.dynamic_states` block counts.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from plant.errors import LinearizationError, ParameterError, TrimError
from plant.linearize import linearize_trim
from plant.model import GliderModel
from plant.trim import steady_glide

from .eigenmodes import least_damped


# -------------------------------------------------------------- stability map
@dataclass(frozen=True)
class StabilityMap:
    """Least-damped eigenvalue over a grid of steady glides (glide angle x speed).

    Attributes
    ----------
    glide_angles : numpy.ndarray, shape (na,)
        Glide-angle magnitudes (rad).
    speeds : numpy.ndarray, shape (nv,)
        Glide speeds (m/s).
    climb : bool
    eigenvalue : numpy.ndarray of complex, shape (na, nv)
        Least-damped eigenvalue of :func:`dynamic_states` (1/s); NaN where no steady glide exists.
    damping : numpy.ndarray, shape (na, nv)
        Its damping ratio.
    pitch_trim : numpy.ndarray, shape (na, nv)
        Pitch-actuator trim position (elevator angle in rad, or sliding-mass position in m).
    reasons : dict of (int, int) to str
        Why a grid point has no steady glide (the trim's message).
    """

    glide_angles: np.ndarray
    speeds: np.ndarray
    climb: bool
    eigenvalue: np.ndarray
    damping: np.ndarray
    pitch_trim: np.ndarray
    reasons: dict[tuple[int, int], str]

    @property
    def feasible(self) -> np.ndarray:
        return np.isfinite(self.damping)

    def to_dict(self) -> dict:
        return {"climb": self.climb, "glide_angles_deg": np.degrees(self.glide_angles).tolist(),
                "speeds_m_s": self.speeds.tolist(), "eigenvalue_real": _nan_list(self.eigenvalue.real),
                "eigenvalue_imag": _nan_list(self.eigenvalue.imag), "damping": _nan_list(self.damping),
                "pitch_trim": _nan_list(self.pitch_trim), "feasible_points": int(self.feasible.sum()),
                "infeasible_reasons": {f"{i},{j}": r for (i, j), r in self.reasons.items()}}


@dataclass(frozen=True)
class GlideFamily:
    """Least-damped eigenvalue along a one-parameter family of steady glides (e.g. zero elevator).

    Attributes
    ----------
    glide_angles, speeds : numpy.ndarray, shape (n,)
        Glide-angle magnitude (rad) and speed (m/s) of each glide.
    eigenvalue : numpy.ndarray of complex, shape (n,)
    damping : numpy.ndarray, shape (n,)
    buoyancy_trim : numpy.ndarray, shape (n,)
        The swept buoyancy actuator (piston d_p in m, or ballast m_b in kg).
    """

    label: str
    climb: bool
    glide_angles: np.ndarray
    speeds: np.ndarray
    eigenvalue: np.ndarray
    damping: np.ndarray
    buoyancy_trim: np.ndarray

    def to_dict(self) -> dict:
        return {"label": self.label, "climb": self.climb, "glide_angles_deg": np.degrees(self.glide_angles).tolist(),
                "speeds_m_s": self.speeds.tolist(), "eigenvalue_real": _nan_list(self.eigenvalue.real),
                "eigenvalue_imag": _nan_list(self.eigenvalue.imag), "damping": _nan_list(self.damping),
                "buoyancy_trim": self.buoyancy_trim.tolist()}


def _nan_list(a: np.ndarray) -> list:
    """Nested list with NaN as None (valid JSON)."""
    out = np.asarray(a).astype(object)
    out[~np.isfinite(a)] = None
    return out.tolist()


def _damping(lam: complex) -> float:
    wn = abs(lam)
    return -lam.real / wn if wn > 0 else math.nan


def pitch_state(model: GliderModel) -> str:
    """State of the pitch actuator: ``delta`` (htauv) or ``r_p1`` (Slocum)."""
    return model.pitch_state


def buoyancy_state(model: GliderModel) -> str:
    """State of the buoyancy actuator: ``d_p`` (htauv) or ``m_b`` (Slocum)."""
    return model.buoyancy_state


def stability_map(model: GliderModel, glide_angles: Sequence[float] | np.ndarray,
                  speeds: Sequence[float] | np.ndarray, *,
                  climb: bool = False, progress: Callable[[float], None] | None = None) -> StabilityMap:
    """Trim, linearise and take the least-damped eigenvalue at every (glide angle, speed).

    Every point fixes glide angle and speed, so the pitch actuator (elevator or sliding mass)
    is deflected to whatever the glide needs; points where that needs an actuator beyond its
    limit have no steady glide and are NaN (with the reason in ``reasons``).

    Parameters
    ----------
    model : GliderModel
    glide_angles : array_like of float
        Glide-angle magnitudes (rad), in (0, pi/2).
    speeds : array_like of float
        Speeds (m/s), > 0.
    climb : bool
    progress : callable, optional
        Called with the fraction done (0..1).

    Returns
    -------
    StabilityMap
    """
    za = np.asarray(glide_angles, dtype=float).ravel()
    vs = np.asarray(speeds, dtype=float).ravel()
    if za.size == 0 or vs.size == 0:
        raise ParameterError(f"The stability map needs at least one glide angle and one speed. "
                             f"Got {za.size} and {vs.size} instead.")
    eig = np.full((za.size, vs.size), complex(math.nan, math.nan))
    damp = np.full((za.size, vs.size), math.nan)
    trim_pos = np.full((za.size, vs.size), math.nan)
    reasons: dict[tuple[int, int], str] = {}
    total, done = za.size * vs.size, 0
    for i, zeta in enumerate(za):
        for j, v in enumerate(vs):
            try:
                trim = steady_glide(model, glide_angle=float(zeta), speed=float(v), climb=climb)
                lam = least_damped(linearize_trim(model, trim))
                eig[i, j], damp[i, j], trim_pos[i, j] = lam, _damping(lam), trim[pitch_state(model)]
            except (TrimError, LinearizationError) as exc:
                reasons[(i, j)] = str(exc)
            done += 1
            if progress is not None:
                progress(done / total)
    return StabilityMap(za, vs, climb, eig, damp, trim_pos, reasons)


def zero_deflection_glides(model: GliderModel, *, climb: bool = False, n: int = 15,
                           progress: Callable[[float], None] | None = None) -> GlideFamily:
    """The glides with the pitch actuator at zero, swept over the buoyancy actuator's stroke.

    With the elevator (htauv) or the sliding mass (Slocum) held at 0, a glide is fixed by one
    more quantity, so these glides form a curve in the (glide angle, speed) plane. The sweep
    runs over ``n`` interior set points of the piston displacement (htauv, from 5 % to 95 % of
    the half stroke) or of the net buoyancy (Slocum, same fractions of the ballast range).

    Returns
    -------
    GlideFamily
        Only the set points that have a steady glide.
    """
    if not isinstance(n, int) or n < 1:
        raise ParameterError(f"The 'n' argument must be a positive integer. Got {n!r} instead.")
    lo, hi = model.actuator_state_bounds[buoyancy_state(model)]
    vehicle = model.vehicle
    pitch_knob = vehicle.glide_knob(pitch_state(model))
    held = {pitch_knob: 0.0} if pitch_knob is not None else {}
    stroke_knob = vehicle.glide_knob(buoyancy_state(model))  # the trim argument that sets the actuator itself
    rows = []
    for k, frac in enumerate(np.linspace(0.05, 0.95, n)):
        try:
            if stroke_knob is not None:
                setting = {stroke_knob: float(frac * (lo if climb else hi))}
            else:
                offset = model.params.net_buoyancy_offset
                reach = (offset + lo) if climb else (offset + hi)  # most buoyant / heaviest m_0
                setting = {"net_buoyancy": float(frac * reach)}
            trim = steady_glide(model, **setting, **held, climb=climb)
            lam = least_damped(linearize_trim(model, trim))
            rows.append((abs(trim["zeta"]), trim["V"], lam, _damping(lam), trim[buoyancy_state(model)]))
        except (TrimError, LinearizationError):
            pass
        if progress is not None:
            progress((k + 1) / n)
    arr: list[Sequence[Any]] = list(zip(*rows)) if rows else [[], [], [], [], []]
    label = f"{vehicle.pitch_actuator} at 0"
    return GlideFamily(label, climb, np.array(arr[0], dtype=float), np.array(arr[1], dtype=float),
                       np.array(arr[2], dtype=complex), np.array(arr[3], dtype=float),
                       np.array(arr[4], dtype=float))
