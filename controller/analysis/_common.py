"""Shared constants and helpers of :mod:`controller.analysis`.

The input roles (:func:`pitch_input`, :func:`buoyancy_input`), the states that carry the
non-structural eigenvalues (:func:`dynamic_states`), name lookup, stability tests and the
state/input restriction of a :class:`plant.linearize.LinearModel` used by several analyses.
See the :mod:`controller.analysis` docstring for the input roles and the structural zero
eigenvalues.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from plant.errors import ParameterError
from plant.linearize import LinearModel

DEFAULT_MEASURED = ("theta", "q", "z", "V")
"""Measured outputs used by :func:`observability` unless the caller chooses others."""

PITCH_INPUTS = ("delta_cmd", "slider_speed_cmd")
"""Inputs that act as the pitch actuator, in order of preference."""

BUOYANCY_INPUTS = ("piston_speed_cmd", "ballast_rate_cmd")
"""Inputs that act as the buoyancy actuator, in order of preference."""

DOMINANT_SHARE = 0.1
"""Least participation (fraction of a mode) for a state to be listed as dominant."""


# --------------------------------------------------------------------------- helpers
def _pick(names: Sequence[str], candidates: Sequence[str], role: str) -> str:
    for name in candidates:
        if name in names:
            return name
    raise ParameterError(f"the model has no {role} input: expected one of {', '.join(candidates)}; "
                         f"got inputs {', '.join(names)}")


def pitch_input(lin: LinearModel) -> str:
    """Name of the pitch actuator input: ``delta_cmd`` (htauv) or ``slider_speed_cmd`` (Slocum)."""
    return _pick(lin.input_names, PITCH_INPUTS, "pitch-actuator")


def buoyancy_input(lin: LinearModel) -> str:
    """Name of the buoyancy actuator input: ``piston_speed_cmd`` (htauv) or ``ballast_rate_cmd``."""
    return _pick(lin.input_names, BUOYANCY_INPUTS, "buoyancy-actuator")


def _names_index(names: Sequence[str], wanted: Sequence[str], what: str) -> list[int]:
    out = []
    for w in wanted:
        if w not in names:
            raise ParameterError(f"unknown {what} '{w}'; expected one of: {', '.join(names)}")
        out.append(list(names).index(w))
    return out


def dynamic_states(lin: LinearModel) -> tuple[str, ...]:
    """States that are neither path states (zero column of ``A``) nor pure integrators (zero row).

    The eigenvalues of ``A`` restricted to these states are exactly the eigenvalues of ``A``
    other than the structural zeros (ones for a discrete model).
    """
    M = lin.A if lin.dt is None else lin.A - np.eye(lin.A.shape[0])
    keep = [n for i, n in enumerate(lin.state_names)
            if np.any(M[:, i] != 0.0) and np.any(M[i, :] != 0.0)]
    return tuple(keep)


def _is_stable(eigs: np.ndarray, dt: float | None) -> bool:
    if dt is None:
        return bool(np.all(eigs.real < 0.0))
    return bool(np.all(np.abs(eigs) < 1.0))


def _continuous_eigs(eigs: np.ndarray, dt: float | None) -> np.ndarray:
    """Map discrete eigenvalues to the s-plane (``log(z)/dt``) so damping reads the same."""
    if dt is None:
        return eigs
    with np.errstate(divide="ignore"):
        return np.log(eigs.astype(complex)) / dt



def _restrict(lin: LinearModel, states: Sequence[str], inputs: Sequence[str]) -> LinearModel:
    """``lin.select`` on states and inputs, keeping the outputs that measure only kept states."""
    kept = set(states)
    dropped = [k for k, n in enumerate(lin.state_names) if n not in kept]
    outputs = [n for r, n in enumerate(lin.output_names) if not np.any(lin.C[r, dropped])]
    return lin.select(states=states, inputs=inputs, outputs=outputs)
