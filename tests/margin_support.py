"""A delay margin checked by closing the loop with a delay just inside and just outside it; a discrete loop's
gain margin from its own frequency response on a fine grid."""

import control
import numpy as np

from controller.analysis.tolerances import is_stable, spectral_scale

DELAY_FACTORS = (0.9, 1.1)
"""A delay 10 % inside / outside the delay margin must keep / lose closed-loop stability."""

PADE_ORDER = 8


def stable_with_delays(loop: control.TransferFunction, delay_margin: float) -> list[bool]:
    """Whether the unity-feedback loop ``loop`` stays stable with a delay (Pade approximant of order
    :data:`PADE_ORDER`) of each of :data:`DELAY_FACTORS` times ``delay_margin`` (s), by the analysis's own
    stability test (real parts below the zero tolerance of the closed loop's spectral scale)."""
    stable = []
    for factor in DELAY_FACTORS:
        num, den = control.pade(factor * delay_margin, PADE_ORDER)
        delayed = control.series(control.tf(num, den), loop)
        A = np.asarray(control.ss(control.feedback(delayed, 1)).A)
        stable.append(is_stable(np.linalg.eigvals(A), None, spectral_scale(A)))
    return stable


def grid_gain_margins(loop: control.StateSpace, dt: float, points: int = 200_000) -> list[float]:
    """Gain margins ``1/|L|`` of a discrete state-space loop where its response ``L(e^{jwT})`` crosses the
    negative real axis, found on a grid of ``points`` frequencies up to the Nyquist frequency (independent of
    python-control's transfer-function search); accurate to the grid's resolution."""
    w = np.linspace(1e-4, np.pi / dt, points)
    resp = np.squeeze(loop(np.exp(1j * w * dt)))
    cross = np.nonzero((np.sign(resp.imag[1:]) != np.sign(resp.imag[:-1])) & (resp.real[1:] < 0))[0]
    return [float(1.0 / abs(resp[i])) for i in cross]
