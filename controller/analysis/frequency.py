"""Transfer functions, Bode data and pole/zero data of a linear model of the vehicle.

:func:`transfer_function`, :func:`bode_data`, :func:`pole_zero` -- the SISO transfer
functions elevator -> pitch, piston -> pitch and piston -> depth rate, and with the thrusters in
use thrust -> speed (level flight) or thrust -> along-track position (hover)
(:func:`standard_transfer_functions`); :func:`responds` tells a transfer function that is
identically zero (an input without authority on that output).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TypedDict

import control
import numpy as np

from plant.linearize import PATH_STATES, LinearModel

from ._common import _names_index, _restrict, at_rest, buoyancy_input, operating_inputs, pitch_input, thrust_input
from .structure import reachable_basis, scaled_pair
from .tolerances import CANCEL_RTOL, NUM_NOISE, RESPONSE_TOL, spectral_scale, structural_zeros


class PoleZero(TypedDict):
    """What :func:`pole_zero` returns: ``poles`` and ``zeros`` (1/s, complex arrays) and ``dc_gain``."""

    poles: np.ndarray
    zeros: np.ndarray
    dc_gain: complex


# ------------------------------------------------------------ transfer functions
def transfer_function(lin: LinearModel, input: str, output: str) -> control.TransferFunction:
    """The SISO transfer function ``output(s)/input(s)`` with cancelled pole/zero pairs removed.

    Path states that the output does not measure are dropped first (their ``A`` column and output
    entry zero to :data:`~controller.analysis.tolerances.STRUCTURAL_ZERO_RTOL`: nothing depends on
    them); the remaining cancellations (modes the input cannot reach) go through
    ``TransferFunction.minreal`` at :data:`~controller.analysis.tolerances.CANCEL_RTOL` of the spectral
    scale. Leading numerator coefficients below :data:`NUM_NOISE` of the largest coefficient
    (round-off of the state-space to polynomial conversion, which would show as spurious zeros near
    infinity) are dropped first.

    Returns
    -------
    control.TransferFunction
        Named ``"{input}->{output}"``, in SI units of the output per SI unit of the input.
    """
    (_,) = _names_index(lin.input_names, [input], "input")
    (o,) = _names_index(lin.output_names, [output], "output")
    c_zero, a_zero = structural_zeros(lin.C[o]), structural_zeros(lin.A)
    keep = [n for k, n in enumerate(lin.state_names)
            if not (n in PATH_STATES and c_zero[k] and np.all(a_zero[:, k]))]
    sub = _restrict(lin, keep, [input]).select(outputs=[output])
    sys = control.ss(sub.A, sub.B, sub.C, sub.D, 0 if sub.dt is None else sub.dt)
    tf = control.ss2tf(sys)
    num = np.asarray(tf.num[0][0], dtype=float)
    den = np.asarray(tf.den[0][0], dtype=float)
    coefficients = max(np.max(np.abs(num)), np.max(np.abs(den)))
    significant = np.abs(num) > NUM_NOISE * coefficients
    first = int(np.argmax(significant)) if np.any(significant) else num.size - 1
    rate = spectral_scale(sub.A, sub.dt)  # 1/s; the z-plane poles of a discrete model lie rate * dt apart
    cancel = CANCEL_RTOL * (rate if sub.dt is None else rate * sub.dt)
    tf = control.tf(num[first:], den, tf.dt).minreal(tol=cancel if cancel > 0.0 else None)
    return control.tf(tf.num, tf.den, tf.dt, inputs=[input], outputs=[output], name=f"{input}->{output}")


def standard_pairs(lin: LinearModel, inputs: Sequence[str] | None = None) -> tuple[tuple[str, str], ...]:
    """The ``(input, output)`` pairs of :func:`standard_transfer_functions`."""
    used = operating_inputs(lin) if inputs is None else tuple(inputs)
    pitch, buoy = pitch_input(lin), buoyancy_input(lin)
    pairs = [(pitch, "theta"), (buoy, "theta"), (buoy, "z_dot")]
    thrust = thrust_input(lin)
    if thrust is not None and thrust in used:
        pairs.append((thrust, "x" if at_rest(lin) else "V"))
    return tuple(pairs)


def standard_transfer_functions(lin: LinearModel,
                                inputs: Sequence[str] | None = None) -> dict[str, control.TransferFunction]:
    """pitch actuator -> pitch, buoyancy actuator -> pitch, buoyancy actuator -> depth rate, and thrust ->
    speed or, at rest, thrust -> along-track position when the thrusters are among ``inputs``.

    For the htauv: ``delta_cmd->theta``, ``piston_speed_cmd->theta``, ``piston_speed_cmd->z_dot``, and in
    level flight ``thrust_cmd->V`` (in a hover ``thrust_cmd->x``: at rest the speed ``V = |v|`` has no
    derivative); for the Slocum the sliding mass and the ballast pump take the elevator's and piston's
    places.

    Parameters
    ----------
    lin : LinearModel
    inputs : sequence of str, optional
        The inputs in use; default :func:`~controller.analysis.operating_inputs` (no thrust in a glide).
    """
    return {f"{u}->{y}": transfer_function(lin, u, y) for u, y in standard_pairs(lin, inputs)}


def responds(lin: LinearModel, input: str, output: str) -> bool:
    """Whether ``output`` responds to ``input`` at all: False when their transfer function is identically
    zero (the input reaches no state the output measures, and there is no feedthrough), e.g. the pitch
    from the elevator at rest.

    Decided on the scaled pair (:func:`~controller.analysis.structure.scaled_pair`), in which the output
    row reads ``C_o D``: the response is zero when ``|C_o D Q|`` is at most
    :data:`~controller.analysis.tolerances.RESPONSE_TOL` of ``|C_o D|``; a feedthrough counts unless it is
    a structural zero of ``D``."""
    (i,) = _names_index(lin.input_names, [input], "input")
    (o,) = _names_index(lin.output_names, [output], "output")
    if not structural_zeros(lin.D)[o, i]:
        return True
    As, Bs, _, d = scaled_pair(lin.A, lin.B[:, [i]])
    Q = reachable_basis(As, Bs)
    c = lin.C[o] * d
    return bool(Q.shape[1] > 0 and np.linalg.norm(c @ Q) > RESPONSE_TOL * np.linalg.norm(c))


def default_frequencies(dt: float | None = None, n: int = 400) -> np.ndarray:
    """Log-spaced frequencies (rad/s) from 1e-4 to 1e2, or to the Nyquist frequency of ``dt``."""
    hi = 2.0 if dt is None else math.log10(0.999 * math.pi / dt)
    return np.logspace(-4.0, hi, n)


def bode_data(sys: control.LTI, omega: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Frequency response of a SISO system from ``control.frequency_response``.

    Returns
    -------
    dict
        ``omega`` (rad/s), ``magnitude`` (abs), ``magnitude_db``, ``phase_deg`` (unwrapped), each
        shape (n,).
    """
    w = default_frequencies(sys.dt if sys.dt else None) if omega is None else np.asarray(omega, dtype=float)
    resp = control.frequency_response(sys, w)
    mag = np.asarray(resp.magnitude).ravel()
    phase = np.unwrap(np.asarray(resp.phase).ravel())
    with np.errstate(divide="ignore"):
        mag_db = 20 * np.log10(mag)
    return {"omega": w, "magnitude": mag, "magnitude_db": mag_db, "phase_deg": np.degrees(phase)}


def pole_zero(sys: control.LTI) -> PoleZero:
    """Poles, zeros and DC gain of a SISO transfer function (python-control)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        dc = complex(np.asarray(sys(0j if not sys.dt else 1.0 + 0j, warn_infinite=False)).ravel()[0])
    return {"poles": np.asarray(control.poles(sys)), "zeros": np.asarray(control.zeros(sys)), "dc_gain": dc}
