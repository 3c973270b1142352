"""Stability and frequency analysis of the linearised glide model, through python-control.

Everything here starts from a :class:`plant.linearize.LinearModel` (deviation
coordinates around a steady glide) and returns plain dataclasses of numbers:

* :func:`modes` -- eigenvalues, natural frequency, damping ratio, time constant
  and eigenvector participation of each state, with a physical name;
* :func:`controllability` / :func:`observability` -- rank and conditioning of
  the Kalman matrices, and the modes (PBH test) that an input set cannot reach
  or an output set cannot see;
* :func:`transfer_function`, :func:`bode_data`, :func:`pole_zero` -- the SISO
  transfer functions elevator -> pitch, piston -> pitch and piston -> depth rate;
* :func:`design_lqr`, :func:`broken_loop`, :func:`loop_margins` -- gain, phase
  and delay margins and the sensitivity peak of a state-feedback loop broken at
  one actuator input (an LQR designed here, or any gain a caller passes);
* :func:`stability_map`, :func:`zero_deflection_glides` -- the least-damped
  eigenvalue over a grid of steady glides.

Input roles
-----------
The analyses speak of a *pitch actuator* (``delta_cmd`` of the htauv; the
Slocum-like glider has no elevator, so its sliding mass, ``slider_speed_cmd``,
takes that role) and a *buoyancy actuator* (``piston_speed_cmd``, or
``ballast_rate_cmd`` of the Slocum). :func:`pitch_input` and
:func:`buoyancy_input` pick them from the model's input names.

Structural zero eigenvalues
---------------------------
The path states ``x`` and ``z`` enter no state equation (their columns of
``A`` are zero) and the integrating actuators (piston, sliding mass, ballast)
have a zero row of ``A`` away from their stroke ends. Each contributes an
eigenvalue exactly at 0 whatever the glide; :func:`dynamic_states` names the
others, whose block of ``A`` carries every remaining eigenvalue (the matrix is
block triangular), and the stability map uses only those.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import control
import numpy as np
import scipy.linalg

from plant.errors import LinearizationError, ParameterError, SolverError, TrimError
from plant.linearize import PATH_STATES, LinearModel, linearize_trim
from plant.model import GliderModel
from plant.trim import TrimPoint, steady_glide

DEFAULT_MEASURED = ("theta", "q", "z", "V")
"""Measured outputs used by :func:`observability` unless the caller chooses others."""

PITCH_INPUTS = ("delta_cmd", "slider_speed_cmd")
"""Inputs that act as the pitch actuator, in order of preference."""

BUOYANCY_INPUTS = ("piston_speed_cmd", "ballast_rate_cmd")
"""Inputs that act as the buoyancy actuator, in order of preference."""

NUM_NOISE = 1e-10
"""Relative size below which a leading transfer-function numerator coefficient is round-off."""

PREVIOUS_SUFFIX = "_prev"
"""Gain columns ``"{input}_prev"`` weigh the controller's output of the previous sample."""

PBH_TOL = 1e-9
"""Relative singular-value threshold of the PBH rank test."""

EIG_CLUSTER_TOL = 1e-7
"""Eigenvalues closer than this (relative to 1 + |lambda|) are treated as one in the PBH test."""

JSON_BODE_POINTS = 121
"""Frequencies of the Bode data stored by :meth:`GlideAnalysis.to_dict` (1e-4..1e2 rad/s)."""

DOMINANT_SHARE = 0.1
"""Least participation (fraction of a mode) for a state to be listed as dominant."""

# Bryson's rule: largest acceptable deviation of each state and input, SI units.
DEFAULT_MAX_STATE = {"theta": math.radians(5.0), "v1": 0.1, "v3": 0.05, "q": math.radians(5.0),
                     "d_p": 0.01, "delta": math.radians(10.0), "r_p1": 0.01, "m_b": 0.05, "z": 1.0}
DEFAULT_MAX_INPUT = {"delta_cmd": math.radians(10.0), "piston_speed_cmd": 0.002,
                     "slider_speed_cmd": 0.005, "ballast_rate_cmd": 0.005}

_ACTUATOR_MODE_NAMES = {"delta": "elevator servo", "d_p": "piston integrator",
                        "r_p1": "sliding-mass integrator", "m_b": "ballast integrator"}
_PATH_MODE_NAMES = {"x": "along-track position (path integrator)", "z": "depth offset (path integrator)"}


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


def _is_stable(eigs: np.ndarray, dt: Optional[float]) -> bool:
    if dt is None:
        return bool(np.all(eigs.real < 0.0))
    return bool(np.all(np.abs(eigs) < 1.0))


def _continuous_eigs(eigs: np.ndarray, dt: Optional[float]) -> np.ndarray:
    """Map discrete eigenvalues to the s-plane (``log(z)/dt``) so damping reads the same."""
    if dt is None:
        return eigs
    with np.errstate(divide="ignore"):
        return np.log(eigs.astype(complex)) / dt


# --------------------------------------------------------------------------- modes
@dataclass(frozen=True)
class Mode:
    """One real eigenvalue or one complex-conjugate pair (listed with ``Im >= 0``).

    Attributes
    ----------
    eigenvalue : complex
        Continuous-time eigenvalue (1/s); for a discrete model ``log(z)/dt``.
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
        return self.eigenvalue.imag > 0.0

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
        if total[i] < 1e-12:  # defective eigenvalue: fall back to the right eigenvector
            p[:, i] = np.abs(right[:, i])
            total[i] = p[:, i].sum()
    return eigs, p / total


def _mode_name(lin: LinearModel, lam: complex, share: dict[str, float], dominant: str) -> str:
    if dominant in _PATH_MODE_NAMES and abs(lam) < 1e-9:
        return _PATH_MODE_NAMES[dominant]
    if dominant in _ACTUATOR_MODE_NAMES:
        return _ACTUATOR_MODE_NAMES[dominant]
    pitch = share.get("theta", 0.0) + share.get("q", 0.0)
    speed = share.get("v1", 0.0)
    heave = share.get("v3", 0.0)
    oscillatory = abs(lam.imag) > 0.0
    if speed >= max(pitch, heave):
        return "phugoid-like speed/glide-path " + ("oscillation" if oscillatory else "subsidence")
    if oscillatory:
        return "short-period-like pitch oscillation"
    return "pitch subsidence" if pitch >= heave else "heave (angle-of-attack) subsidence"


def modes(lin: LinearModel) -> list[Mode]:
    """The modes of a linear model, fastest first, conjugate pairs listed once.

    The eigenvalues and participation factors come from the :func:`dynamic_states` block of
    ``A`` (exact, ``A`` being block triangular: a path state has zero share in every other mode,
    and so has an integrating actuator); each other state contributes one zero eigenvalue of
    its own, named after it.

    Parameters
    ----------
    lin : LinearModel
        Continuous or discrete; discrete eigenvalues are reported as ``log(z)/dt``.

    Returns
    -------
    list of Mode
    """
    dyn = dynamic_states(lin)
    idx = _names_index(lin.state_names, dyn, "state")
    out = []
    for n in lin.state_names:  # structural zeros: path states and integrating actuators
        if n not in dyn:
            share = {m: float(m == n) for m in lin.state_names}
            name = _PATH_MODE_NAMES.get(n) or _ACTUATOR_MODE_NAMES.get(n) or f"{n} integrator"
            out.append(Mode(0j, 0.0, math.nan, math.inf, math.nan, share, (n,), name))
    if not idx:
        return out
    eigs, part = participation_factors(lin.A[np.ix_(idx, idx)])
    eigs_c = _continuous_eigs(eigs, lin.dt)
    for i, lam in enumerate(eigs_c):
        lam = complex(lam)
        if lam.imag < 0.0:
            continue
        share = {n: 0.0 for n in lin.state_names}
        share.update({n: float(part[k, i]) for k, n in enumerate(dyn)})
        ranked = sorted(share, key=share.get, reverse=True)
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
    the largest real part, so an unstable eigenvalue always wins.
    """
    idx = _names_index(lin.state_names, dynamic_states(lin), "state")
    if not idx:
        raise LinearizationError("the model has no dynamic states (every state is a path state or an integrator)")
    eigs = _continuous_eigs(np.linalg.eigvals(lin.A[np.ix_(idx, idx)]), lin.dt)

    def key(lam: complex) -> tuple[float, float]:
        wn = abs(lam)
        return (-lam.real / wn if wn > 0 else 0.0, -lam.real)

    return complex(min(eigs, key=key))


# --------------------------------------------------------------- controllability
@dataclass(frozen=True)
class RankTest:
    """Kalman rank test and PBH test of one input set (controllability) or output set (observability).

    Attributes
    ----------
    signals : tuple of str
        Inputs (controllability) or outputs (observability) tested.
    rank, n : int
        Rank of the controllability/observability matrix and number of states.
    condition : float
        ``sigma_max / sigma_rank`` of that matrix (SI units): conditioning of the part it reaches.
    sigma_min : float
        Its smallest singular value (zero when rank-deficient).
    missing : list of dict
        One entry per eigenvalue that fails the PBH test: ``eigenvalue`` (complex), ``count``
        (missing directions) and ``states`` (dominant states of the missing direction).
    """

    kind: str
    signals: tuple[str, ...]
    rank: int
    n: int
    condition: float
    sigma_min: float
    missing: list[dict] = field(default_factory=list)

    @property
    def full(self) -> bool:
        return self.rank == self.n

    def to_dict(self) -> dict:
        return {"kind": self.kind, "signals": list(self.signals), "rank": self.rank, "n": self.n,
                "full_rank": self.full, "condition": self.condition, "sigma_min": self.sigma_min,
                "missing_modes": [{"eigenvalue_real": m["eigenvalue"].real, "eigenvalue_imag": m["eigenvalue"].imag,
                                   "count": m["count"], "states": list(m["states"])} for m in self.missing]}


def _distinct(eigs: np.ndarray) -> list[complex]:
    out: list[complex] = []
    for lam in eigs:
        if lam.imag < -1e-12:
            continue
        if all(abs(lam - o) > EIG_CLUSTER_TOL * (1 + abs(o)) for o in out):
            out.append(complex(lam))
    return out


def _rank_test(kind: str, K: np.ndarray, A: np.ndarray, M: np.ndarray, state_names: Sequence[str],
               signals: Sequence[str]) -> RankTest:
    """Rank and conditioning of the Kalman matrix ``K``, PBH test on ``[A - lambda I, M]``.

    For controllability ``A``, ``M = B``; for observability the dual ``A.T``, ``M = C.T``.
    """
    n = A.shape[0]
    sv = np.linalg.svd(K, compute_uv=False)
    rank = int(np.linalg.matrix_rank(K))
    cond = float(sv[0] / sv[rank - 1]) if rank > 0 else math.inf
    missing = []
    for lam in _distinct(np.linalg.eigvals(A)):
        pbh = np.hstack([A - lam * np.eye(n), M])
        u, s, _ = np.linalg.svd(pbh)
        scale = max(s[0], 1.0)
        count = int(np.sum(s < PBH_TOL * scale)) + max(n - s.size, 0)
        if count:
            w = np.abs(u[:, n - count:]).sum(axis=1)
            w = w / w.sum()
            states = tuple(state_names[k] for k in np.argsort(-w) if w[k] >= DOMINANT_SHARE)
            missing.append({"eigenvalue": lam, "count": count, "states": states})
    return RankTest(kind, tuple(signals), rank, n, cond, float(sv[-1]), missing)


def controllability(lin: LinearModel, inputs: Optional[Sequence[str]] = None) -> RankTest:
    """Controllability of the full state from an input set (default: all inputs).

    Parameters
    ----------
    lin : LinearModel
    inputs : sequence of str, optional
        Input names, e.g. ``["delta_cmd"]``.

    Returns
    -------
    RankTest
        ``missing`` lists the modes (PBH) the inputs cannot move, e.g. the path state ``x``.
    """
    names = tuple(lin.input_names if inputs is None else inputs)
    idx = _names_index(lin.input_names, names, "input")
    B = lin.B[:, idx]
    return _rank_test("controllability", control.ctrb(lin.A, B), lin.A, B, lin.state_names, names)


def observability(lin: LinearModel, outputs: Sequence[str] = DEFAULT_MEASURED) -> RankTest:
    """Observability of the full state from a measured-output set (default pitch, pitch rate, depth, speed).

    Parameters
    ----------
    lin : LinearModel
    outputs : sequence of str
        Output names, e.g. ``("theta", "q", "z", "V")``.

    Returns
    -------
    RankTest
        ``missing`` lists the modes (PBH) the outputs cannot see.
    """
    names = tuple(outputs)
    idx = _names_index(lin.output_names, names, "output")
    C = lin.C[idx]
    return _rank_test("observability", control.obsv(lin.A, C), lin.A.T, C.T, lin.state_names, names)


# ------------------------------------------------------------ transfer functions
def transfer_function(lin: LinearModel, input: str, output: str) -> control.TransferFunction:
    """The SISO transfer function ``output(s)/input(s)`` with cancelled pole/zero pairs removed.

    Path states that the output does not measure are dropped first (exactly: nothing depends
    on them); the remaining cancellations (modes the input cannot reach) go through
    ``TransferFunction.minreal``. Leading numerator coefficients below :data:`NUM_NOISE` of the
    largest coefficient (round-off of the state-space to polynomial conversion, which would show
    as spurious zeros near infinity) are dropped first.

    Returns
    -------
    control.TransferFunction
        Named ``"{input}->{output}"``, in SI units of the output per SI unit of the input.
    """
    (i,) = _names_index(lin.input_names, [input], "input")
    (o,) = _names_index(lin.output_names, [output], "output")
    keep = [n for k, n in enumerate(lin.state_names)
            if not (n in PATH_STATES and lin.C[o, k] == 0.0 and not np.any(lin.A[:, k]))]
    sub = _restrict(lin, keep, [input]).select(outputs=[output])
    sys = control.ss(sub.A, sub.B, sub.C, sub.D, 0 if sub.dt is None else sub.dt)
    tf = control.ss2tf(sys)
    num = np.asarray(tf.num[0][0], dtype=float)
    den = np.asarray(tf.den[0][0], dtype=float)
    scale = max(np.max(np.abs(num)), np.max(np.abs(den)))
    first = int(np.argmax(np.abs(num) > NUM_NOISE * scale)) if np.any(np.abs(num) > NUM_NOISE * scale) else num.size - 1
    tf = control.tf(num[first:], den, tf.dt).minreal(tol=1e-7)
    return control.tf(tf.num, tf.den, tf.dt, inputs=[input], outputs=[output], name=f"{input}->{output}")


def standard_transfer_functions(lin: LinearModel) -> dict[str, control.TransferFunction]:
    """pitch actuator -> pitch, buoyancy actuator -> pitch, buoyancy actuator -> depth rate.

    For the htauv: ``delta_cmd->theta``, ``piston_speed_cmd->theta``, ``piston_speed_cmd->z_dot``;
    for the Slocum the sliding mass and the ballast pump take the elevator's and piston's places.
    """
    pitch, buoy = pitch_input(lin), buoyancy_input(lin)
    pairs = ((pitch, "theta"), (buoy, "theta"), (buoy, "z_dot"))
    return {f"{u}->{y}": transfer_function(lin, u, y) for u, y in pairs}


def default_frequencies(dt: Optional[float] = None, n: int = 400) -> np.ndarray:
    """Log-spaced frequencies (rad/s) from 1e-4 to 1e2, or to the Nyquist frequency of ``dt``."""
    hi = 2.0 if dt is None else math.log10(0.999 * math.pi / dt)
    return np.logspace(-4.0, hi, n)


def bode_data(sys: control.LTI, omega: Optional[np.ndarray] = None) -> dict[str, np.ndarray]:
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


def pole_zero(sys: control.LTI) -> dict[str, np.ndarray]:
    """Poles, zeros and DC gain of a SISO transfer function (python-control)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        dc = complex(np.asarray(sys(0j if not sys.dt else 1.0 + 0j, warn_infinite=False)).ravel()[0])
    return {"poles": np.asarray(control.poles(sys)), "zeros": np.asarray(control.zeros(sys)), "dc_gain": dc}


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


def _restrict(lin: LinearModel, states: Sequence[str], inputs: Sequence[str]) -> LinearModel:
    """``lin.select`` on states and inputs, keeping the outputs that measure only kept states."""
    kept = set(states)
    dropped = [k for k, n in enumerate(lin.state_names) if n not in kept]
    outputs = [n for r, n in enumerate(lin.output_names) if not np.any(lin.C[r, dropped])]
    return lin.select(states=states, inputs=inputs, outputs=outputs)


def design_lqr(lin: LinearModel, Q: Optional[np.ndarray] = None, R: Optional[np.ndarray] = None, *,
               states: Optional[Sequence[str]] = None, inputs: Optional[Sequence[str]] = None) -> LqrDesign:
    """Continuous-time LQR (``control.lqr``) on the pitch/speed/actuator states.

    Parameters
    ----------
    lin : LinearModel
        Continuous-time model.
    Q, R : array_like, optional
        Weights (matrix or diagonal). Defaults: Bryson's rule with :data:`DEFAULT_MAX_STATE`
        and :data:`DEFAULT_MAX_INPUT` (both diagonal).
    states : sequence of str, optional
        Design states; default every state but the path states ``x`` and ``z``.
    inputs : sequence of str, optional
        Design inputs; default all (elevator and piston).

    Returns
    -------
    LqrDesign

    Raises
    ------
    LinearizationError
        For a discrete model, or dropped states that the design states depend on.
    SolverError
        If the Riccati equation has no stabilising solution (e.g. an unreachable unstable mode).
    """
    if lin.dt is not None:
        raise LinearizationError("design_lqr needs a continuous-time model; got one with dt = "
                                 f"{lin.dt!r} s")
    st = tuple(n for n in lin.state_names if n not in PATH_STATES) if states is None else tuple(states)
    ins = tuple(lin.input_names) if inputs is None else tuple(inputs)
    sub = _restrict(lin, st, ins)
    Qm = _bryson(st, DEFAULT_MAX_STATE, "state") if Q is None else _square("Q", Q, len(st))
    Rm = _bryson(ins, DEFAULT_MAX_INPUT, "input") if R is None else _square("R", R, len(ins))
    try:
        K, _, poles = control.lqr(sub.A, sub.B, Qm, Rm)
    except (ValueError, np.linalg.LinAlgError, control.ControlArgument) as exc:
        raise SolverError(f"LQR design failed for states {', '.join(st)} and inputs {', '.join(ins)}: {exc}") from None
    return LqrDesign(np.asarray(K), st, ins, Qm, Rm, np.asarray(poles))


# ------------------------------------------------------------------- margins
@dataclass(frozen=True)
class Margins:
    """Margins of a loop broken at one actuator input.

    Attributes
    ----------
    input : str
        Where the loop is broken.
    gain_margin : float
        From ``control.stability_margins`` (the crossing closest to 1 in log); ``inf`` if the
        Nyquist plot never crosses the negative real axis.
    gain_margin_db : float
    phase_margin_deg : float
        The smallest over all gain crossovers; ``inf`` if the loop gain never reaches 1.
    delay_margin_s : float
        Smallest ``PM_i / w_gc_i`` (s) over the gain crossovers.
    sensitivity_peak : float
        ``|S|max = max |1/(1 + L)|``: the largest of ``1/sm``, the frequency response of ``S`` on
        :func:`default_frequencies`, its static value and (continuous time) its high-frequency limit.
    phase_crossover, gain_crossover : float
        Frequencies (rad/s) of the reported gain and phase margins (NaN if none).
    stability_margin : float
        ``sm = min |1 + L|`` of ``control.stability_margins`` (inf if no interior minimum).
    closed_loop_stable : bool
        All closed-loop eigenvalues in the open left half plane (or the unit disc).
    """

    input: str
    gain_margin: float
    gain_margin_db: float
    phase_margin_deg: float
    delay_margin_s: float
    sensitivity_peak: float
    phase_crossover: float
    gain_crossover: float
    stability_margin: float
    closed_loop_stable: bool

    def to_dict(self) -> dict:
        return {"input": self.input, "gain_margin": self.gain_margin, "gain_margin_db": self.gain_margin_db,
                "phase_margin_deg": self.phase_margin_deg, "delay_margin_s": self.delay_margin_s,
                "sensitivity_peak": self.sensitivity_peak, "phase_crossover_rad_s": self.phase_crossover,
                "gain_crossover_rad_s": self.gain_crossover, "stability_margin": self.stability_margin,
                "closed_loop_stable": self.closed_loop_stable}


@dataclass(frozen=True)
class _Feedback:
    """A gain split into its plant-state part and its controller-memory part.

    ``y = -Kx dx - Kp p`` with ``p[k]`` the controller's own output of the previous sample for the
    inputs in ``memory`` (``p[k+1] = y[k]`` on those rows).
    """

    Kx: np.ndarray  # (len(inputs), nx)
    Kp: np.ndarray  # (len(inputs), len(memory))
    inputs: tuple[str, ...]
    memory: tuple[str, ...]


def _feedback(lin: LinearModel, K: np.ndarray, states: Optional[Sequence[str]],
              inputs: Optional[Sequence[str]]) -> _Feedback:
    st = tuple(lin.state_names if states is None else states)
    ins = tuple(lin.input_names if inputs is None else inputs)
    K = np.atleast_2d(np.asarray(K, dtype=float))
    if K.shape != (len(ins), len(st)):
        raise ParameterError(f"The gain K must have shape ({len(ins)}, {len(st)}) (rows {', '.join(ins)}; "
                             f"columns {', '.join(st)}). Got {K.shape} instead.")
    if not np.all(np.isfinite(K)):
        raise ParameterError("The gain K must be finite. Got a NaN or inf entry instead.")
    _names_index(lin.input_names, ins, "input")
    memory = tuple(n[: -len(PREVIOUS_SUFFIX)] for n in st
                   if n.endswith(PREVIOUS_SUFFIX) and n[: -len(PREVIOUS_SUFFIX)] in ins)
    if memory and lin.dt is None:
        raise ParameterError(f"previous-input columns ({', '.join(m + PREVIOUS_SUFFIX for m in memory)}) need a "
                             "discrete-time model; discretize the linear model first")
    plant_cols = [n for n in st if not (n.endswith(PREVIOUS_SUFFIX) and n[: -len(PREVIOUS_SUFFIX)] in ins)]
    expected = list(lin.state_names) + [u + PREVIOUS_SUFFIX for u in ins]
    unknown = [n for n in plant_cols if n not in lin.state_names]
    if unknown:
        raise ParameterError(f"unknown gain column '{unknown[0]}'; expected one of: {', '.join(expected)}")
    Kx = np.zeros((len(ins), lin.A.shape[0]))
    Kp = np.zeros((len(ins), len(memory)))
    for j, n in enumerate(st):
        if n in plant_cols:
            Kx[:, lin.state_names.index(n)] = K[:, j]
        else:
            Kp[:, memory.index(n[: -len(PREVIOUS_SUFFIX)])] = K[:, j]
    return _Feedback(Kx, Kp, ins, memory)


def closed_loop_poles(lin: LinearModel, K: np.ndarray, *, states: Optional[Sequence[str]] = None,
                      inputs: Optional[Sequence[str]] = None) -> np.ndarray:
    """Eigenvalues of the closed loop ``du = -K (dx, p)`` (continuous: 1/s; discrete: z-plane).

    Shape (nx + number of previous-input columns,); arguments as in :func:`broken_loop`.
    """
    fb = _feedback(lin, K, states, inputs)
    B = lin.B[:, _names_index(lin.input_names, fb.inputs, "input")]
    mem = [fb.inputs.index(m) for m in fb.memory]
    A_cl = np.block([[lin.A - B @ fb.Kx, -B @ fb.Kp], [-fb.Kx[mem], -fb.Kp[mem]]])
    return np.linalg.eigvals(A_cl)


def broken_loop(lin: LinearModel, K: np.ndarray, input: Optional[str] = None, *,
                states: Optional[Sequence[str]] = None,
                inputs: Optional[Sequence[str]] = None) -> control.StateSpace:
    """Loop transfer ``L`` of the state feedback ``du = -K dx`` broken at one input.

    With the feedback of every other input of ``inputs`` closed, ``L = K_e (sI - A + B_o K_o)^-1 B_e``
    (``e``: the broken input, ``o``: the others), so that the loop is ``u_e = -L u_e`` and its
    margins follow the usual negative-feedback convention. Inputs of the model that are not in
    ``inputs`` stay open. States that affect neither the loop output nor other states are dropped
    (exactly: they are unobservable and decoupled).

    A discrete gain may also weigh the controller's previous output (as an MPC with a move
    penalty does): a column named ``"{input}_prev"`` (e.g. ``"delta_cmd_prev"``) multiplies the
    command the controller issued one sample earlier. That memory belongs to the controller, so
    at the broken input it remembers the controller's output, not the injected signal.

    Parameters
    ----------
    lin : LinearModel
        Continuous or discrete (``lin.dt``); ``K`` must belong to the same time domain.
    K : array_like, shape (len(inputs), len(states))
    input : str, optional
        Input at which the loop is broken; default the pitch actuator (:func:`pitch_input`).
    states : sequence of str, optional
        Names of the columns of ``K``: states of ``lin`` and, for a discrete model, previous
        inputs ``"{input}_prev"`` (default: all states of ``lin``, in order).
    inputs : sequence of str, optional
        Names of the rows of ``K`` (default: all inputs of ``lin``, in order).

    Returns
    -------
    control.StateSpace
        SISO, input ``{input}``, output ``{input}_fb``.
    """
    fb = _feedback(lin, K, states, inputs)
    ins = fb.inputs
    e = pitch_input(lin) if input is None else input
    if e not in ins:
        raise ParameterError(f"The loop can only be broken at an input of K: expected one of {', '.join(ins)}. "
                             f"Got {e!r} instead.")
    ie = ins.index(e)
    others = [k for k in range(len(ins)) if k != ie]
    mem = [ins.index(m) for m in fb.memory]
    B = lin.B[:, _names_index(lin.input_names, ins, "input")]
    Bo = B[:, others]
    # states (dx, p): dx' = (A - Bo Kx_o) dx - Bo Kp_o p + B_e w,  p' = y_mem = -Kx_mem dx - Kp_mem p
    A_cl = np.block([[lin.A - Bo @ fb.Kx[others], -Bo @ fb.Kp[others]], [-fb.Kx[mem], -fb.Kp[mem]]])
    b = np.vstack([B[:, [ie]], np.zeros((len(mem), 1))])
    c = np.hstack([fb.Kx[[ie]], fb.Kp[[ie]]])
    names = list(lin.state_names) + [m + PREVIOUS_SUFFIX for m in fb.memory]
    keep = list(range(A_cl.shape[0]))
    changed = True
    while changed:  # drop states that feed nothing that is kept
        changed = False
        for j in list(keep):
            rest = [k for k in keep if k != j]
            if c[0, j] == 0.0 and not np.any(A_cl[rest, j]):
                keep.remove(j)
                changed = True
    dt = 0 if lin.dt is None else lin.dt
    return control.ss(A_cl[np.ix_(keep, keep)], b[keep], c[:, keep], 0.0, dt,
                      inputs=[e], outputs=[f"{e}_fb"], states=[names[k] for k in keep], name=f"loop@{e}")


def margins_of_loop(L: control.LTI, input: str = "", closed_loop_stable: Optional[bool] = None) -> Margins:
    """Gain, phase and delay margins and ``|S|max`` of a SISO loop transfer ``L`` (negative feedback).

    Parameters
    ----------
    L : control.LTI
        SISO loop transfer, continuous or discrete.
    input : str
        Label of the loop-breaking point.
    closed_loop_stable : bool, optional
        Known closed-loop stability; computed from ``control.feedback(L, 1)`` if omitted.
    """
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(L)
    _, pms, _, _, wgcs, _ = control.stability_margins(L, returnall=True)
    pms, wgcs = np.asarray(pms, dtype=float), np.asarray(wgcs, dtype=float)
    if pms.size == 0:
        delay = math.inf
    elif np.any(pms <= 0.0):
        delay = 0.0
    else:
        delay = float(np.min(np.radians(pms) / wgcs))
    S = control.feedback(1.0, L)  # 1/(1 + L); a scalar adopts the loop's time base
    if closed_loop_stable is None:
        closed_loop_stable = _is_stable(np.asarray(control.poles(S)), L.dt if L.dt else None)
    resp = bode_data(S)
    peak = float(np.max(resp["magnitude"]))
    with np.errstate(divide="ignore", invalid="ignore"):  # the static value, S(0) or S(z=1)
        s0 = abs(complex(np.asarray(S(1.0 if L.dt else 0j, warn_infinite=False)).ravel()[0]))
    if np.isfinite(s0):
        peak = max(peak, s0)
    if not L.dt:  # continuous: the limit at infinite frequency, 1/|1 + D|
        d = float(np.asarray(control.ss(L).D).ravel()[0])
        peak = max(peak, 1.0 / abs(1.0 + d)) if d != -1.0 else math.inf
    if np.isfinite(sm) and sm > 0:
        peak = max(peak, 1.0 / float(sm))
    gm = float(gm)
    gm_db = 20 * math.log10(gm) if 0.0 < gm < math.inf else (math.inf if gm == math.inf else -math.inf)
    return Margins(input, gm, gm_db, float(pm), delay, peak, float(wpc), float(wgc), float(sm),
                   bool(closed_loop_stable))


def loop_margins(lin: LinearModel, K: np.ndarray, input: Optional[str] = None, *,
                 states: Optional[Sequence[str]] = None, inputs: Optional[Sequence[str]] = None) -> Margins:
    """Margins of the state-feedback loop ``du = -K dx`` broken at ``input`` (default: the elevator).

    Any linear state-feedback gain works (an LQR from :func:`design_lqr`, the unconstrained
    equivalent gain of an MPC, a hand-tuned gain); for a discrete model pass the discrete
    gain. Shapes and names as in :func:`broken_loop`; the sign convention is ``du = -K dx``.

    Examples
    --------
    An MPC gain over some states and the previous inputs (move penalty), on the ZOH model::

        disc = lin.discretize(dt)
        cols = ("theta", "v1", "v3", "q", "d_p", "delta", "delta_cmd_prev", "piston_speed_cmd_prev")
        loop_margins(disc, K_mpc, "delta_cmd", states=cols)

    Returns
    -------
    Margins
    """
    L = broken_loop(lin, K, input, states=states, inputs=inputs)
    return margins_of_loop(L, L.input_labels[0])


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
    return np.where(np.isfinite(a), a, None).tolist()


def _damping(lam: complex) -> float:
    wn = abs(lam)
    return -lam.real / wn if wn > 0 else math.nan


def pitch_state(model: GliderModel) -> str:
    """State of the pitch actuator: ``delta`` (htauv) or ``r_p1`` (Slocum)."""
    return "delta" if model.kind == "htauv" else "r_p1"


def buoyancy_state(model: GliderModel) -> str:
    """State of the buoyancy actuator: ``d_p`` (htauv) or ``m_b`` (Slocum)."""
    return "d_p" if model.kind == "htauv" else "m_b"


def stability_map(model: GliderModel, glide_angles: Sequence[float], speeds: Sequence[float], *,
                  climb: bool = False, progress: Optional[Callable[[float], None]] = None) -> StabilityMap:
    """Trim, linearise and take the least-damped eigenvalue at every (glide angle, speed).

    Every point fixes glide angle and speed, so the pitch actuator (elevator or sliding mass)
    is deflected to whatever the glide needs; points where that needs an actuator beyond its
    limit have no steady glide and are NaN (with the reason in ``reasons``).

    Parameters
    ----------
    model : GliderModel
    glide_angles : sequence of float
        Glide-angle magnitudes (rad), in (0, pi/2).
    speeds : sequence of float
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
                           progress: Optional[Callable[[float], None]] = None) -> GlideFamily:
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
    rows = []
    for k, frac in enumerate(np.linspace(0.05, 0.95, n)):
        try:
            if model.kind == "htauv":
                dp = frac * (lo if climb else hi)
                trim = steady_glide(model, piston=float(dp), elevator=0.0, climb=climb)
            else:
                offset = model.params.net_buoyancy_offset
                reach = (offset + lo) if climb else (offset + hi)  # most buoyant / heaviest m_0
                trim = steady_glide(model, net_buoyancy=float(frac * reach), slider=0.0, climb=climb)
            lam = least_damped(linearize_trim(model, trim))
            rows.append((abs(trim["zeta"]), trim["V"], lam, _damping(lam), trim[buoyancy_state(model)]))
        except (TrimError, LinearizationError):
            pass
        if progress is not None:
            progress((k + 1) / n)
    arr = list(zip(*rows)) if rows else [[], [], [], [], []]
    label = "elevator at 0" if model.kind == "htauv" else "sliding mass at 0"
    return GlideFamily(label, climb, np.array(arr[0], dtype=float), np.array(arr[1], dtype=float),
                       np.array(arr[2], dtype=complex), np.array(arr[3], dtype=float),
                       np.array(arr[4], dtype=float))


# -------------------------------------------------------------- whole analysis
@dataclass
class GlideAnalysis:
    """Every analysis of one steady glide; see :func:`analyze_glide`.

    Attributes
    ----------
    trim : TrimPoint
    lin : LinearModel
    modes : list of Mode
    controllability : list of RankTest
        Pitch actuator alone, buoyancy actuator alone, both.
    observability : RankTest
    transfer_functions : dict of str to control.TransferFunction
    lqr : LqrDesign
    margins : dict of str to Margins
        ``"lqr"`` and one entry per extra gain passed in.
    """

    trim: TrimPoint
    lin: LinearModel
    modes: list[Mode]
    controllability: list[RankTest]
    observability: RankTest
    transfer_functions: dict[str, control.TransferFunction]
    lqr: LqrDesign
    margins: dict[str, Margins]

    def to_dict(self) -> dict:
        """The numbers as plain Python types (SI units; complex numbers split in real and imaginary
        parts). Infinities and NaN stay floats; :func:`controller.report.report_data` makes them
        strict JSON."""
        lin = self.lin
        tfs = {}
        for name, tf in self.transfer_functions.items():
            pz = pole_zero(tf)
            bode = bode_data(tf, default_frequencies(lin.dt, JSON_BODE_POINTS))
            tfs[name] = {"num": np.asarray(tf.num[0][0]).tolist(), "den": np.asarray(tf.den[0][0]).tolist(),
                         "poles": [[p.real, p.imag] for p in pz["poles"]],
                         "zeros": [[z.real, z.imag] for z in pz["zeros"]],
                         "dc_gain": _finite_or_none(pz["dc_gain"].real),
                         "bode": {"omega_rad_s": bode["omega"].tolist(), "magnitude_db": bode["magnitude_db"].tolist(),
                                  "phase_deg": bode["phase_deg"].tolist()}}
        return {
            "vehicle": self.trim.model.params.name, "kind": self.trim.model.kind,
            "trim": {k: (v if isinstance(v, bool) else float(v)) for k, v in self.trim.as_dict().items()},
            "states": [{"name": s.name, "unit": s.unit} for s in lin.states],
            "inputs": [{"name": s.name, "unit": s.unit} for s in lin.inputs],
            "A": lin.A.tolist(), "B": lin.B.tolist(),
            "modes": [m.to_dict() for m in self.modes],
            "controllability": [c.to_dict() for c in self.controllability],
            "observability": self.observability.to_dict(),
            "transfer_functions": tfs,
            "lqr": {"states": list(self.lqr.states), "inputs": list(self.lqr.inputs), "K": self.lqr.K.tolist(),
                    "Q_diag": np.diag(self.lqr.Q).tolist(), "R_diag": np.diag(self.lqr.R).tolist(),
                    "closed_loop_poles": [[p.real, p.imag] for p in self.lqr.closed_loop_poles]},
            "margins": {k: m.to_dict() for k, m in self.margins.items()},
        }


def _finite_or_none(v: float) -> Optional[float]:
    return float(v) if np.isfinite(v) else None


def analyze_glide(model: GliderModel, trim: TrimPoint, *, measured: Sequence[str] = DEFAULT_MEASURED,
                  gains: Optional[dict[str, tuple[np.ndarray, Sequence[str], Sequence[str]]]] = None) -> GlideAnalysis:
    """Modes, controllability, observability, transfer functions, LQR and loop margins at one glide.

    Parameters
    ----------
    model : GliderModel
    trim : TrimPoint
        A steady glide of ``model``.
    measured : sequence of str
        Outputs for the observability test.
    gains : dict, optional
        Extra state-feedback gains to assess, ``{label: (K, states, inputs)}`` in the model's
        continuous time, each broken at the pitch actuator like the LQR.

    Returns
    -------
    GlideAnalysis
    """
    lin = linearize_trim(model, trim)
    pitch, buoy = pitch_input(lin), buoyancy_input(lin)
    ctrb = [controllability(lin, [pitch]), controllability(lin, [buoy]), controllability(lin, [pitch, buoy])]
    lqr = design_lqr(lin)
    margins = {"lqr": loop_margins(lin, lqr.K, pitch, states=lqr.states, inputs=lqr.inputs)}
    for label, (K, st, ins) in (gains or {}).items():
        margins[label] = loop_margins(lin, K, pitch, states=st, inputs=ins)
    return GlideAnalysis(trim, lin, modes(lin), ctrb, observability(lin, measured),
                         standard_transfer_functions(lin), lqr, margins)
