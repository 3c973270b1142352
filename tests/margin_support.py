"""A delay margin checked by closing the loop with a delay just inside and just outside it."""

import control
import numpy as np

DELAY_FACTORS = (0.9, 1.1)
"""A delay 10 % inside / outside the delay margin must keep / lose closed-loop stability."""

PADE_ORDER = 8


def stable_with_delays(loop: control.TransferFunction, delay_margin: float) -> list[bool]:
    """Whether the unity-feedback loop ``loop`` stays stable with a delay (Pade approximant of order
    :data:`PADE_ORDER`) of each of :data:`DELAY_FACTORS` times ``delay_margin`` (s)."""
    stable = []
    for factor in DELAY_FACTORS:
        num, den = control.pade(factor * delay_margin, PADE_ORDER)
        delayed = control.series(control.tf(num, den), loop)
        stable.append(bool(np.all(control.poles(control.feedback(delayed, 1)).real < 0)))
    return stable
