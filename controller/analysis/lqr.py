"""Continuous-time LQR design on the pitch/speed/actuator states.

:func:`design_lqr` -- ``control.lqr`` with Bryson's-rule default weights
(:data:`DEFAULT_MAX_STATE`, :data:`DEFAULT_MAX_INPUT`), on the inputs in use at the operating point
(:func:`~controller.analysis.operating_inputs`) and, where the depth is held (level flight, hover),
with the depth among its states. The pair is checked to be stabilisable first (PBH test on the modes
that do not decay, :func:`~controller.analysis.controllability`): a Riccati solver may return a
"stabilising" gain that leaves an unreachable drift at +4.5e-17 1/s rather than fail.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from plant.errors import LinearizationError, ParameterError, SolverError
from plant.linearize import PATH_STATES, LinearModel

from ._common import _restrict, held_path_states, operating_inputs
from .structure import controllability
from .tolerances import decays, spectral_scale

# Bryson's rule: largest acceptable deviation of each state and input, SI units (thrust in N).
DEFAULT_MAX_STATE = {"theta": math.radians(5.0), "v1": 0.1, "v3": 0.05, "q": math.radians(5.0),
                     "d_p": 0.01, "delta": math.radians(10.0), "r_p1": 0.01, "m_b": 0.05, "z": 1.0,
                     "thrust": 1.0}
DEFAULT_MAX_INPUT = {"delta_cmd": math.radians(10.0), "piston_speed_cmd": 0.002,
                     "slider_speed_cmd": 0.005, "ballast_rate_cmd": 0.005, "thrust_cmd": 1.0}


# ----------------------------------------------------------------------- LQR
@dataclass(frozen=True)
class LqrDesign:
    """A continuous-time LQR state feedback ``du = -K dx`` on a subset of states and inputs.

    Attributes
    ----------
    K : numpy.ndarray, shape (len(inputs), len(states))
    states, inputs : tuple of str
        Names of the columns and rows of ``K``.
    Q, R : numpy.ndarray
        Diagonal weights used, shapes (len(states),)*2 and (len(inputs),)*2.
    closed_loop_poles : numpy.ndarray
        Eigenvalues of ``A - B K`` on the design states (1/s).
    """

    K: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    Q: np.ndarray
    R: np.ndarray
    closed_loop_poles: np.ndarray


def _bryson(names: Sequence[str], table: dict[str, float], what: str) -> np.ndarray:
    missing = [n for n in names if n not in table]
    if missing:
        raise ParameterError(f"no default LQR weight for {what} '{missing[0]}'; pass the weight matrix explicitly")
    return np.diag([1.0 / table[n] ** 2 for n in names])


def _square(name: str, M: object, size: int) -> np.ndarray:
    arr = np.asarray(M, dtype=float)
    if arr.ndim == 1:
        arr = np.diag(arr)
    if arr.shape != (size, size) or not np.all(np.isfinite(arr)):
        raise ParameterError(f"The '{name}' weight must be a finite ({size}, {size}) matrix or a length-{size} "
                             f"diagonal. Got shape {arr.shape} instead.")
    return arr


def design_lqr(lin: LinearModel, Q: np.ndarray | None = None, R: np.ndarray | None = None, *,
               states: Sequence[str] | None = None, inputs: Sequence[str] | None = None) -> LqrDesign:
    """Continuous-time LQR (``control.lqr``) on the pitch/speed/actuator states.

    Parameters
    ----------
    lin : LinearModel
        Continuous-time model.
    Q, R : array_like, optional
        Weights (matrix or diagonal). Defaults: Bryson's rule with :data:`DEFAULT_MAX_STATE`
        and :data:`DEFAULT_MAX_INPUT` (both diagonal).
    states : sequence of str, optional
        Design states; default every state but the path states (``x``, ``z`` and the energy
        accumulators), with the depth ``z`` where the operating point holds it (level flight, hover).
    inputs : sequence of str, optional
        Design inputs; default :func:`~controller.analysis.operating_inputs` (elevator and piston, and
        the thrusters in level flight and hover).

    Returns
    -------
    LqrDesign

    Raises
    ------
    LinearizationError
        For a discrete model, or dropped states that the design states depend on.
    SolverError
        If the pair is not stabilisable (a mode that does not decay and that the inputs cannot reach,
        which the message names) or the Riccati solver fails.
    """
    if lin.dt is not None:
        raise LinearizationError("design_lqr needs a continuous-time model; got one with dt = "
                                 f"{lin.dt!r} s")
    if states is None:
        held = held_path_states(lin)
        st = tuple(n for n in lin.state_names if n not in PATH_STATES or n in held)
    else:
        st = tuple(states)
    ins = operating_inputs(lin) if inputs is None else tuple(inputs)
    sub = _restrict(lin, st, ins)
    Qm = _bryson(st, DEFAULT_MAX_STATE, "state") if Q is None else _square("Q", Q, len(st))
    Rm = _bryson(ins, DEFAULT_MAX_INPUT, "input") if R is None else _square("R", R, len(ins))
    failed = f"LQR design failed for states {', '.join(st)} and inputs {', '.join(ins)}"
    stuck = _not_stabilisable(sub)
    if stuck:
        raise SolverError(f"{failed}: modes that do not decay and that the inputs cannot reach: {stuck}")
    try:
        K, _, poles = control.lqr(sub.A, sub.B, Qm, Rm)
    except (ValueError, np.linalg.LinAlgError, control.ControlArgument) as exc:
        raise SolverError(f"{failed}: {exc}") from None
    return LqrDesign(np.asarray(K), st, ins, Qm, Rm, np.asarray(poles))


def _not_stabilisable(sub: LinearModel) -> str:
    """The modes of ``sub`` that do not decay and that its inputs cannot reach, in words (``""`` when the
    pair is stabilisable): the PBH test of :func:`controllability` on the eigenvalues with a real part
    not below :data:`~controller.analysis.tolerances.ZERO_EIG_RTOL` of the spectral scale."""
    scale = spectral_scale(sub.A)
    test = controllability(sub)
    if not any(not decays(m["eigenvalue"], scale) for m in test.missing):
        return ""
    names = [m.name for m in test.lost if not decays(m.eigenvalue, scale)]
    names += [f"{count} of ({', '.join(m.name for m in options)})" for count, options in test.lost_either
              if any(not decays(m.eigenvalue, scale) for m in options)]
    eigenvalues = [f"{m['eigenvalue']:.4g} 1/s" for m in test.missing if not decays(m["eigenvalue"], scale)]
    return ", ".join(names) if names else "eigenvalues " + ", ".join(eigenvalues)
