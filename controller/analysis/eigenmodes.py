"""Modes of a linear model of the vehicle (steady glide, level flight or hover).

:func:`modes` -- eigenvalues, natural frequency, damping ratio, time constant and
eigenvector participation of each state, with a physical name; :func:`least_damped` -- the
least-damped eigenvalue of the :func:`~controller.analysis.dynamic_states` block.

The energy accumulators are no modes of the vehicle (:func:`~controller.analysis.vehicle_dynamics`
drops them). At rest (hover) there is no flow over the hull: the hydrodynamic forces and their
derivatives vanish, so surge and heave have no damping (zero eigenvalues, named *drift*) and the
pitch oscillation is the undamped pendulum of the gravity moment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from plant.errors import LinearizationError
from plant.linearize import LinearModel

from ._common import DOMINANT_SHARE, _continuous_eigs, _names_index, at_rest, dynamic_states, vehicle_dynamics
from .tolerances import DEFECTIVE_TOL, IMAG_RTOL, clean_eigenvalue, spectral_scale

_ACTUATOR_MODE_NAMES = {"delta": "elevator servo", "d_p": "piston integrator", "thrust": "thruster lag",
                        "r_p1": "sliding-mass integrator", "m_b": "ballast integrator"}
_DRIFT_MODE_NAMES = {"v1": "surge drift (no drag at rest)", "v3": "heave drift (no drag at rest)",
                     "theta": "pitch drift", "q": "pitch drift"}
_PATH_MODE_NAMES = {"x": "along-track position (path integrator)", "z": "depth offset (path integrator)"}


# --------------------------------------------------------------------------- modes
@dataclass(frozen=True)
class Mode:
    """One real eigenvalue or one complex-conjugate pair (listed with ``Im >= 0``).

    Attributes
    ----------
    eigenvalue : complex
        Continuous-time eigenvalue (1/s); for a discrete model ``log(z)/dt``. Without its round-off
        (:func:`~controller.analysis.tolerances.clean_eigenvalue`): exactly 0 for an integrator or a
        drift, a zero real part for an undamped mode, a zero imaginary part for a real one.
    natural_frequency : float
        ``|lambda|`` (rad/s).
    damping : float
        ``-Re(lambda)/|lambda|``; NaN for a zero eigenvalue.
    time_constant : float
        ``-1/Re(lambda)`` (s); ``inf`` for ``Re = 0``, negative for an unstable mode.
    period : float
        ``2 pi / Im(lambda)`` (s) of an oscillatory mode, NaN for a real one.
    participation : dict of str to float
        Share of each state in the mode (sums to 1).
    dominant : tuple of str
        States with at least :data:`DOMINANT_SHARE` of the participation, largest first.
    name : str
        Physical name (e.g. "short-period-like pitch oscillation").
    """

    eigenvalue: complex
    natural_frequency: float
    damping: float
    time_constant: float
    period: float
    participation: dict[str, float]
    dominant: tuple[str, ...]
    name: str

    @property
    def oscillatory(self) -> bool:
        """Whether the mode is a conjugate pair (:data:`~controller.analysis.tolerances.IMAG_RTOL`)."""
        return self.eigenvalue.imag > IMAG_RTOL * abs(self.eigenvalue)

    def to_dict(self) -> dict:
        return {"name": self.name, "eigenvalue_real": self.eigenvalue.real, "eigenvalue_imag": self.eigenvalue.imag,
                "natural_frequency_rad_s": self.natural_frequency, "damping": self.damping,
                "time_constant_s": self.time_constant, "period_s": self.period,
                "dominant_states": list(self.dominant), "participation": dict(self.participation)}


def participation_factors(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and normalised participation factors of ``A``.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)

    Returns
    -------
    eigenvalues : numpy.ndarray, shape (n,)
    participation : numpy.ndarray, shape (n, n)
        ``participation[k, i] = |w_ik v_ki|``, state ``k`` in mode ``i``, normalised so that each
        column sums to 1 (``v``: right, ``w``: left eigenvectors).
    """
    eigs, left, right = scipy.linalg.eig(A, left=True, right=True)
    p = np.abs(left.conj() * right)
    total = p.sum(axis=0)
    for i in range(A.shape[0]):
        if total[i] < DEFECTIVE_TOL:  # defective eigenvalue: fall back to the right eigenvector
            p[:, i] = np.abs(right[:, i])
            total[i] = p[:, i].sum()
    return eigs, p / total


def _mode_name(lin: LinearModel, lam: complex, share: dict[str, float], dominant: str) -> str:
    """The physical name of a mode; ``lam`` without its round-off (zero and real exactly)."""
    if dominant in _PATH_MODE_NAMES and lam == 0:
        return _PATH_MODE_NAMES[dominant]
    if dominant in _ACTUATOR_MODE_NAMES:
        return _ACTUATOR_MODE_NAMES[dominant]
    if lam == 0 and dominant in _DRIFT_MODE_NAMES:
        return _DRIFT_MODE_NAMES[dominant]
    pitch = share.get("theta", 0.0) + share.get("q", 0.0)
    speed = share.get("v1", 0.0)
    heave = share.get("v3", 0.0)
    oscillatory = lam.imag != 0.0
    if oscillatory and pitch >= max(speed, heave) and at_rest(lin):
        return "pitch pendulum (undamped at rest)"
    if speed >= max(pitch, heave):
        return "phugoid-like speed/glide-path " + ("oscillation" if oscillatory else "subsidence")
    if oscillatory:
        return "short-period-like pitch oscillation"
    return "pitch subsidence" if pitch >= heave else "heave (angle-of-attack) subsidence"


def modes(lin: LinearModel) -> list[Mode]:
    """The modes of a linear model, fastest first, conjugate pairs listed once.

    The eigenvalues and participation factors come from the :func:`dynamic_states` block of
    ``A`` (``A`` being block triangular: a path state has zero share in every other mode, and so
    has an integrating actuator); each other state contributes one zero eigenvalue of its own,
    named after it. The energy accumulators are left out (:func:`vehicle_dynamics`). Whether an
    eigenvalue is zero, undamped or real is decided relative to the spectral scale of ``A``
    (:mod:`~controller.analysis.tolerances`).

    Parameters
    ----------
    lin : LinearModel
        Continuous or discrete; discrete eigenvalues are reported as ``log(z)/dt``.

    Returns
    -------
    list of Mode
        One per eigenvalue of :func:`vehicle_dynamics` (a conjugate pair counted once).
    """
    lin = vehicle_dynamics(lin)
    dyn = dynamic_states(lin)
    idx = _names_index(lin.state_names, dyn, "state")
    out = []
    for n in lin.state_names:  # structural zeros: path states and integrating actuators
        if n not in dyn:
            share = {m: float(m == n) for m in lin.state_names}
            name = (_PATH_MODE_NAMES.get(n) or _ACTUATOR_MODE_NAMES.get(n) or _DRIFT_MODE_NAMES.get(n)
                    or f"{n} integrator")  # a velocity with a zero row: nothing acts on it (at rest)
            out.append(Mode(0j, 0.0, math.nan, math.inf, math.nan, share, (n,), name))
    if not idx:
        return out
    eigs, part = participation_factors(lin.A[np.ix_(idx, idx)])
    eigs_c = _continuous_eigs(eigs, lin.dt)
    scale = spectral_scale(lin.A, lin.dt)
    for i, lam in enumerate(eigs_c):
        lam = clean_eigenvalue(lam, scale)
        if lam.imag < 0.0:  # the lower member of a conjugate pair (a real pair of round-off is two modes)
            continue
        share = {n: 0.0 for n in lin.state_names}
        share.update({n: float(part[k, i]) for k, n in enumerate(dyn)})
        ranked = sorted(share, key=share.__getitem__, reverse=True)
        dominant = tuple(n for n in ranked if share[n] >= DOMINANT_SHARE) or (ranked[0],)
        wn = abs(lam)
        out.append(Mode(
            eigenvalue=lam, natural_frequency=wn,
            damping=-lam.real / wn if wn > 0 else math.nan,
            time_constant=-1.0 / lam.real if lam.real != 0 else math.inf,
            period=2 * math.pi / lam.imag if lam.imag > 0 else math.nan,
            participation=share, dominant=dominant, name=_mode_name(lin, lam, share, ranked[0])))
    return sorted(out, key=lambda m: -m.natural_frequency)  # stable sort: structural zeros keep state order


def least_damped(lin: LinearModel) -> complex:
    """The least-damped eigenvalue of the :func:`dynamic_states` block (continuous-time, 1/s).

    Smallest damping ratio first; among equal damping (e.g. several real modes) the one with
    the largest real part, so an unstable eigenvalue always wins. Returned without its round-off
    (:func:`~controller.analysis.tolerances.clean_eigenvalue`), so ``real >= 0`` says it does not decay.
    """
    idx = _names_index(lin.state_names, dynamic_states(lin), "state")
    if not idx:
        raise LinearizationError("the model has no dynamic states (every state is a path state or an integrator)")
    scale = spectral_scale(lin.A, lin.dt)
    eigs = [clean_eigenvalue(lam, scale)
            for lam in _continuous_eigs(np.linalg.eigvals(lin.A[np.ix_(idx, idx)]), lin.dt)]

    def key(lam: complex) -> tuple[float, float]:
        wn = abs(lam)
        return (-lam.real / wn if wn > 0 else 0.0, -lam.real)

    return complex(min(eigs, key=key))
