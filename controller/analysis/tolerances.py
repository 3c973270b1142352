"""The tolerances of every decision :mod:`controller.analysis` takes on a computed number.

Is an eigenvalue zero, real or oscillatory; does a mode decay; what is the rank of a Kalman matrix;
which eigenvalues fail the PBH test; is a Jacobian entry zero; does a loop integrate. Each such
decision compares the number with one of the constants below times the scale of its problem, never
with an absolute ``0.0``: a change of CPU, BLAS kernel or library patch release moves a computed
number by a few units of ``eps = 2.2e-16`` times that scale (an uncontrollable surge drift comes out
at +4.5e-17 1/s on one machine and at exactly 0 on another). Each tolerance lies orders of magnitude
above that round-off and orders below the smallest physical value the analyses meet, which its
docstring names.

Scales
------
* Eigenvalues: :func:`spectral_scale`, the 2-norm of the state matrix after balancing (the diagonal
  scaling by powers of 2 that LAPACK's eigenvalue solver applies first; its backward error is
  relative to this norm). For a discrete model, that of ``(A - I) / dt``: the s-plane rate.
* Ranks, PBH test, reachable subspaces: the scaled pair of
  :func:`controller.analysis.structure.scaled_pair` -- states balanced, each input column to unit
  norm, time by the norm of the balanced matrix -- so that every Kalman block and every singular
  value is dimensionless and of order 1 at most, whatever the units of the states.
* Jacobian entries and gain columns: the largest entry of their own matrix
  (:func:`structural_zeros`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

ZERO_EIG_RTOL = 1e-7
"""An eigenvalue with ``|lambda| <= ZERO_EIG_RTOL * spectral_scale`` is zero (an integrator or, at
rest, a drift), and a real part within that of zero is marginal: the mode neither decays nor grows.
Above the ``sqrt(eps) ~ 1.5e-8`` relative spread of a double eigenvalue of a Jordan chain; the
slowest physical mode of the preset vehicles' glides, level flights and hovers sits at 8.6e-3 of the
scale (the htauv's phugoid at 0.3 m/s level flight)."""

IMAG_RTOL = 1e-6
"""An eigenvalue is oscillatory when ``|Im lambda| > IMAG_RTOL * |lambda|`` (relative to its own
modulus): a repeated real eigenvalue splits into a conjugate pair whose imaginary parts are of order
``sqrt(eps) |lambda|``. Such a pair has a damping ratio above ``1 - 5e-13``: no oscillation."""

RANK_RTOL = 1e-11
"""A singular value of a scaled Kalman matrix counts towards its rank when above ``RANK_RTOL`` times
the largest one. On the preset vehicles' glides, level flights and hovers, every input set and the
default and pitch-only measurements, the smallest counted one is 1.3e-8 of the largest (the pitch-only
measurement of a slow level flight), the largest uncounted one 1.0e-16 (1.5e-9 and 1.4e-16 with states
in other units). Uncontrollability that rests on a cancellation of computed numbers (at rest the sliding
mass, an internal mass, moves no momentum) holds against round-off of up to 1e-14 in every entry."""

PBH_TOL = 1e-9
"""A singular value of the scaled PBH matrix ``[A_s - mu I, M_s]`` below ``PBH_TOL`` times its largest
one is a direction the inputs cannot move (the outputs cannot see) at that eigenvalue."""

EIG_CLUSTER_TOL = 1e-7
"""Eigenvalues of the scaled state matrix closer than ``EIG_CLUSTER_TOL`` (its norm is 1, so relative
to the spectral scale) are one eigenvalue of the PBH test."""

REACH_TOL = 1e-8
"""A state (a unit vector of the scaled coordinates) lies in a subspace when its distance from it is
below ``REACH_TOL``, and has a component in it when that component's norm is above it (relative to
the vector's unit norm)."""

RESPONSE_TOL = 1e-9
"""An output responds to an input when ``|C_o Q|``, ``Q`` an orthonormal basis of what the input reaches
(scaled coordinates), exceeds ``RESPONSE_TOL`` times ``|C_o|`` in the same coordinates."""

STRUCTURAL_ZERO_RTOL = 1e-13
"""An entry of a Jacobian (``A``, ``C``, ``D``) or of a gain at most ``STRUCTURAL_ZERO_RTOL`` times the
largest entry of its matrix is zero: the round-off of a product that is zero in exact arithmetic (the
level trim's pitch of -1e-16 rad leaves entries of 2e-16 beside the servo's 5)."""

NUM_NOISE = 1e-10
"""A leading transfer-function numerator coefficient below ``NUM_NOISE`` times the largest numerator or
denominator coefficient is round-off of the state-space to polynomial conversion."""

CANCEL_RTOL = 1e-8
"""A zero within ``CANCEL_RTOL`` times the spectral scale of a pole cancels it (``minreal``): a mode the
input cannot reach or the output cannot see, whose pole and zero agree to round-off of the polynomial
roots."""

CROSSING_RTOL = 1e-4
"""A gain crossover whose loop response differs from 1 in magnitude by more than this (relative), or a phase
crossing whose response lies off the negative real axis by more than this fraction of its magnitude, is a
spurious root of python-control's polynomial crossing search (ill-conditioned where the loop gain only
approaches 1: roots 30 % off have been seen) and is dropped. Real crossings meet it to ~1e-10."""

INTEGRATOR_GAIN_TOL = 1e-12
"""A gain margin (dimensionless: relative to the unit loop gain) below this at zero frequency is the
infinite static gain of an open-loop pole at the origin, not a phase crossing."""

DEFECTIVE_TOL = 1e-12
"""A participation total ``sum_k |w_k v_k|`` (unit-norm left and right eigenvectors) below this marks a
defective eigenvalue, whose left and right eigenvectors are orthogonal."""


def spectral_scale(A: np.ndarray, dt: float | None = None) -> float:
    """The scale of the eigenvalues of ``A`` (1/s): the 2-norm of ``A`` balanced by
    ``scipy.linalg.matrix_balance``; for a discrete model (``dt``) that of ``(A - I) / dt``.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
    dt : float, optional
        Sample time (s) of a discrete model.

    Returns
    -------
    float
        0.0 for an empty or zero matrix.
    """
    M = np.asarray(A, dtype=float)
    if M.size == 0:
        return 0.0
    if dt is not None:
        M = (M - np.eye(M.shape[0])) / dt
    if not np.any(M):
        return 0.0
    balanced = scipy.linalg.matrix_balance(M, permute=False)[0]
    return float(np.linalg.norm(balanced, 2))


def clean_eigenvalue(lam: complex, scale: float) -> complex:
    """``lam`` with its round-off removed: 0 when zero (:data:`ZERO_EIG_RTOL` of ``scale``), the real part 0
    when within that of zero (marginal), the imaginary part 0 when not oscillatory (:data:`IMAG_RTOL`).

    After this, ``== 0``, ``real < 0`` and ``imag > 0`` on the result are the tolerance decisions.
    """
    lam = complex(lam)
    zero = ZERO_EIG_RTOL * scale
    if abs(lam) <= zero:
        return 0j
    real = 0.0 if abs(lam.real) <= zero else lam.real
    imag = 0.0 if abs(lam.imag) <= IMAG_RTOL * abs(lam) else lam.imag
    return complex(real, imag)


def decays(lam: complex, scale: float) -> bool:
    """Whether a continuous-time eigenvalue (1/s) decays: its real part below ``-ZERO_EIG_RTOL * scale``."""
    return complex(lam).real < -ZERO_EIG_RTOL * scale


def is_stable(eigs: np.ndarray, dt: float | None, scale: float) -> bool:
    """Whether every eigenvalue decays: continuous, real parts below ``-ZERO_EIG_RTOL * scale``; discrete,
    ``|z|`` below ``1 - ZERO_EIG_RTOL * scale * dt`` (``scale`` from :func:`spectral_scale` with ``dt``)."""
    eigs = np.asarray(eigs, dtype=complex)
    if dt is None:
        return bool(np.all(eigs.real < -ZERO_EIG_RTOL * scale))
    return bool(np.all(np.abs(eigs) < 1.0 - ZERO_EIG_RTOL * scale * dt))


def structural_zeros(M: np.ndarray) -> np.ndarray:
    """Boolean mask of the entries of ``M`` that are zero to :data:`STRUCTURAL_ZERO_RTOL` of its largest
    entry (all of a zero matrix)."""
    M = np.asarray(M, dtype=float)
    top = float(np.max(np.abs(M))) if M.size else 0.0
    return np.abs(M) <= STRUCTURAL_ZERO_RTOL * top
