"""A delay margin checked by closing the loop with a delay just inside and just outside it."""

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
