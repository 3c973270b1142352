"""Shared constants and helpers of :mod:`controller.analysis`.

The input roles (:func:`pitch_input`, :func:`buoyancy_input`, :func:`thrust_input`) and the inputs in
use at an operating point (:func:`operating_inputs`), the vehicle's dynamics without the energy
accumulators (:func:`vehicle_dynamics`), the states that carry the non-structural eigenvalues
(:func:`dynamic_states`), name lookup and the state/input restriction of a
:class:`plant.linearize.LinearModel` used by several analyses. See the :mod:`controller.analysis`
docstring for the input roles and the structural zero eigenvalues.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from plant.errors import ParameterError
from plant.linearize import LinearModel
from plant.signals import ENERGY_STATES

from .tolerances import structural_zeros

DEFAULT_MEASURED = ("theta", "q", "z", "V")
"""Measured outputs used by :func:`observability` unless the caller chooses others."""

PITCH_INPUTS = ("delta_cmd", "slider_speed_cmd")
"""Inputs that act as the pitch actuator, in order of preference."""

BUOYANCY_INPUTS = ("piston_speed_cmd", "ballast_rate_cmd")
"""Inputs that act as the buoyancy actuator, in order of preference."""

THRUST_INPUTS = ("thrust_cmd",)
"""Inputs that act as the thrusters."""

ACCUMULATOR_STATES = tuple(s.name for s in ENERGY_STATES)
"""The energy accumulators: they integrate the power outputs and feed nothing back, so they are no
part of the vehicle's dynamics (:func:`vehicle_dynamics` drops them)."""

INPUT_LABELS = {"delta_cmd": "elevator", "piston_speed_cmd": "piston", "thrust_cmd": "thrusters",
                "slider_speed_cmd": "sliding mass", "ballast_rate_cmd": "ballast pump"}
"""The actuator each input drives, in words."""

REST_SPEED = 1e-12
"""Speed through the water (m/s) below which an operating point is at rest, and depth rate below which
it holds its depth."""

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


def thrust_input(lin: LinearModel) -> str | None:
    """Name of the thrusters' input (``thrust_cmd``), or None for a vehicle without thrusters."""
    return next((n for n in THRUST_INPUTS if n in lin.input_names), None)


def input_label(name: str) -> str:
    """``"elevator (delta_cmd)"``: the actuator an input drives and the input's name."""
    label = INPUT_LABELS.get(name)
    return f"{label} ({name})" if label else name


def _operating_value(lin: LinearModel, name: str) -> float | None:
    """The operating-point value of a state or output, or None if the model has neither."""
    if name in lin.state_names:
        return float(lin.x0[lin.state_names.index(name)])
    if name in lin.output_names:
        return float(lin.y0[lin.output_names.index(name)])
    return None


def at_rest(lin: LinearModel) -> bool:
    """Whether the operating point is at rest in the water (``v1 = v3 = 0``: no flow over the hull)."""
    v1, v3 = _operating_value(lin, "v1"), _operating_value(lin, "v3")
    return v1 is not None and v3 is not None and math.hypot(v1, v3) < REST_SPEED


def operating_inputs(lin: LinearModel) -> tuple[str, ...]:
    """The inputs in use at the operating point, in model order.

    The pitch and buoyancy actuators always; the thrusters when the vehicle is propelled (operating
    thrust not zero) or at rest (hovering, where only they move the surge), not in a glide, where they
    are off at zero thrust.
    """
    names = {pitch_input(lin), buoyancy_input(lin)}
    thrust = thrust_input(lin)
    if thrust is not None:
        value = _operating_value(lin, "thrust")
        # a glide's trim holds the thrust at exactly 0 (a set point, not a computed number)
        if at_rest(lin) or (value is not None and value != 0.0):
            names.add(thrust)
    return tuple(n for n in lin.input_names if n in names)


def held_path_states(lin: LinearModel) -> tuple[str, ...]:
    """Path states constant at the operating point: the depth ``z`` when the depth rate is zero (level
    flight, hover), none in a glide."""
    z_dot = _operating_value(lin, "z_dot")
    return ("z",) if "z" in lin.state_names and z_dot is not None and abs(z_dot) < REST_SPEED else ()


def vehicle_dynamics(lin: LinearModel) -> LinearModel:
    """``lin`` without the energy accumulators and the outputs that measure them.

    The accumulators integrate the electric powers and feed nothing back (their columns of ``A`` are
    zero), so they add one structural zero eigenvalue each and nothing else; every analysis works on
    the vehicle's dynamics without them. A model without accumulators is returned as it is.
    """
    if not any(n in ACCUMULATOR_STATES for n in lin.state_names):
        return lin
    keep = [n for n in lin.state_names if n not in ACCUMULATOR_STATES]
    return _restrict(lin, keep, lin.input_names)


def _names_index(names: Sequence[str], wanted: Sequence[str], what: str) -> list[int]:
    out = []
    for w in wanted:
        if w not in names:
            raise ParameterError(f"unknown {what} '{w}'; expected one of: {', '.join(names)}")
        out.append(list(names).index(w))
    return out


def dynamic_states(lin: LinearModel) -> tuple[str, ...]:
    """States that are neither path states (zero column of ``A``) nor pure integrators (zero row).

    Zero to :data:`~controller.analysis.tolerances.STRUCTURAL_ZERO_RTOL` of the largest entry of ``A``.
    The eigenvalues of ``A`` restricted to these states are the eigenvalues of ``A`` other than the
    structural zeros (ones for a discrete model), to round-off.
    """
    M = lin.A if lin.dt is None else lin.A - np.eye(lin.A.shape[0])
    nonzero = ~structural_zeros(M)
    keep = [n for i, n in enumerate(lin.state_names) if np.any(nonzero[:, i]) and np.any(nonzero[i, :])]
    return tuple(keep)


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
