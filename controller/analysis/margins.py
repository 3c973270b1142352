"""Loop margins of a state-feedback loop broken at one actuator input.

:func:`broken_loop`, :func:`loop_margins`, :func:`margins_of_loop` -- gain, phase and delay
margins and the sensitivity peak of a state-feedback loop broken at one actuator input (an
LQR from :func:`~controller.analysis.design_lqr`, or any gain a caller passes);
:func:`closed_loop_poles` of the same feedback.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from plant.errors import ParameterError
from plant.linearize import LinearModel

from ._common import _names_index, operating_inputs, pitch_input, vehicle_dynamics
from .frequency import bode_data
from .tolerances import CROSSING_RTOL, INTEGRATOR_GAIN_TOL, is_stable, spectral_scale, structural_zeros

PREVIOUS_SUFFIX = "_prev"
"""Gain columns ``"{input}_prev"`` weigh the controller's output of the previous sample."""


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
        Nyquist plot never crosses the negative real axis. Below 1 (negative dB) it is the factor by which
        the gain may fall. A loop that integrates (an open-loop pole at the origin, such as the surge at
        rest with the loop broken at the thrusters) has no crossing at zero frequency: its infinite static
        gain is left out (:data:`INTEGRATOR_GAIN_TOL`).
    gain_margin_db : float
    phase_margin_deg : float
        The smallest over all gain crossovers; ``inf`` if the loop gain never reaches 1.
    delay_margin_s : float
        Smallest delay (s) that turns a gain crossover onto -180 deg: ``PM_i / w_gc_i`` over the gain
        crossovers, ``(PM_i + 360 deg) / w_gc_i`` for a crossover already below -180 deg (a loop whose
        open loop has poles on or right of the imaginary axis); 0 if the closed loop is unstable.
    sensitivity_peak : float
        ``|S|max = max |1/(1 + L)|``: the largest of ``1/sm``, the frequency response of ``S`` on
        :func:`default_frequencies`, its static value and (continuous time) its high-frequency limit.
    phase_crossover, gain_crossover : float
        Frequencies (rad/s) of the reported gain and phase margins (NaN if none).
    stability_margin : float
        ``sm = min |1 + L|`` of ``control.stability_margins`` (inf if no interior minimum).
    closed_loop_stable : bool
        All closed-loop eigenvalues in the open left half plane (or the unit disc), by more than the
        round-off of their spectral scale (:func:`~controller.analysis.tolerances.is_stable`).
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


def _feedback(lin: LinearModel, K: np.ndarray, states: Sequence[str] | None,
              inputs: Sequence[str] | None) -> _Feedback:
    """The gain on ``lin`` (which must be :func:`vehicle_dynamics` already)."""
    st = tuple(lin.state_names if states is None else states)
    ins = operating_inputs(lin) if inputs is None else tuple(inputs)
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


def closed_loop_poles(lin: LinearModel, K: np.ndarray, *, states: Sequence[str] | None = None,
                      inputs: Sequence[str] | None = None) -> np.ndarray:
    """Eigenvalues of the closed loop ``du = -K (dx, p)`` (continuous: 1/s; discrete: z-plane).

    Shape (nx + number of previous-input columns,), nx counting the states of :func:`vehicle_dynamics`;
    arguments as in :func:`broken_loop`.
    """
    lin = vehicle_dynamics(lin)
    fb = _feedback(lin, K, states, inputs)
    B = lin.B[:, _names_index(lin.input_names, fb.inputs, "input")]
    mem = [fb.inputs.index(m) for m in fb.memory]
    A_cl = np.block([[lin.A - B @ fb.Kx, -B @ fb.Kp], [-fb.Kx[mem], -fb.Kp[mem]]])
    return np.linalg.eigvals(A_cl)


def broken_loop(lin: LinearModel, K: np.ndarray, input: str | None = None, *,
                states: Sequence[str] | None = None,
                inputs: Sequence[str] | None = None) -> control.StateSpace:
    """Loop transfer ``L`` of the state feedback ``du = -K dx`` broken at one input.

    With the feedback of every other input of ``inputs`` closed, ``L = K_e (sI - A + B_o K_o)^-1 B_e``
    (``e``: the broken input, ``o``: the others), so that the loop is ``u_e = -L u_e`` and its
    margins follow the usual negative-feedback convention. Inputs of the model that are not in
    ``inputs`` stay open. States that affect neither the loop output nor other states (their gain and
    ``A`` columns zero to :data:`~controller.analysis.tolerances.STRUCTURAL_ZERO_RTOL`) are dropped: they
    are unobservable and decoupled.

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
        inputs ``"{input}_prev"`` (default: all states of :func:`vehicle_dynamics`, in order: the energy
        accumulators are no part of a feedback).
    inputs : sequence of str, optional
        Names of the rows of ``K`` (default: the inputs in use at the operating point,
        :func:`~controller.analysis.operating_inputs`: elevator and piston in a glide).

    Returns
    -------
    control.StateSpace
        SISO, input ``{input}``, output ``{input}_fb``.
    """
    lin = vehicle_dynamics(lin)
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
    c_zero, a_zero = structural_zeros(c)[0], structural_zeros(A_cl)
    changed = True
    while changed:  # drop states that feed nothing that is kept
        changed = False
        for j in list(keep):
            rest = [k for k in keep if k != j]
            if c_zero[j] and np.all(a_zero[rest, j]):
                keep.remove(j)
                changed = True
    dt = 0 if lin.dt is None else lin.dt
    return control.ss(A_cl[np.ix_(keep, keep)], b[keep], c[:, keep], 0.0, dt,
                      inputs=[e], outputs=[f"{e}_fb"], states=[names[k] for k in keep], name=f"loop@{e}")


def _response(L: control.LTI, w: float) -> complex:
    """``L(jw)``, or ``L(e^{jwT})`` for a discrete loop, at the frequency ``w`` (rad/s)."""
    s = np.exp(1j * w * L.dt) if L.dt else 1j * w
    return complex(np.asarray(L(s, warn_infinite=False)).ravel()[0])


def _true_crossings(L: control.LTI, gms: np.ndarray, wpcs: np.ndarray, pms: np.ndarray,
                    wgcs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The phase crossings ``(gms, wpcs)`` and gain crossovers ``(pms, wgcs)`` of ``control.stability_margins``
    (``returnall=True``) where the loop's response really crosses (:data:`CROSSING_RTOL`)."""
    phase = [k for k, w in enumerate(wpcs) if w == 0.0 or not np.isfinite(gms[k])
             or abs(_response(L, w).imag) <= CROSSING_RTOL * abs(_response(L, w))]
    gain = [k for k, w in enumerate(wgcs) if abs(abs(_response(L, w)) - 1.0) <= CROSSING_RTOL]
    return gms[phase], wpcs[phase], pms[gain], wgcs[gain]


def margins_of_loop(L: control.LTI, input: str = "", closed_loop_stable: bool | None = None) -> Margins:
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
    gms, pms, sms, wpcs, wgcs, _ = (np.asarray(v, dtype=float) for v in control.stability_margins(L, returnall=True))
    gms, wpcs, pms, wgcs = _true_crossings(L, gms, wpcs, pms, wgcs)
    with np.errstate(divide="ignore"):  # a gain margin 0 (log -inf) is as far from 1 as inf
        k_gm = int(np.argmin(np.abs(np.log(gms)))) if gms.size and not np.all(np.isinf(gms)) else -1
    gm, wpc = (float(gms[k_gm]), float(wpcs[k_gm])) if k_gm >= 0 else (math.inf, math.nan)
    k_pm = int(np.argmin(np.abs(pms))) if pms.size else -1
    pm, wgc = (float(pms[k_pm]), float(wgcs[k_pm])) if k_pm >= 0 else (math.inf, math.nan)
    sm = float(np.min(sms)) if sms.size else math.inf
    # python-control's phase crossings include w = 0 as an exact root (Im L(jw) is odd in w): by construction
    integrating = (wpcs == 0.0) & (gms < INTEGRATOR_GAIN_TOL)
    if np.any(integrating):  # an open-loop pole at the origin: its infinite static gain is no phase crossing
        rest, w_rest = gms[~integrating], wpcs[~integrating]
        k = int(np.argmin(np.abs(np.log(rest)))) if rest.size and np.any(np.isfinite(rest)) else -1
        gm, wpc = (float(rest[k]), float(w_rest[k])) if k >= 0 else (math.inf, math.nan)
    S = control.feedback(1.0, L)  # 1/(1 + L); a scalar adopts the loop's time base
    if closed_loop_stable is None:
        dt = L.dt if L.dt else None
        A_S = np.asarray(control.ss(S).A)
        closed_loop_stable = is_stable(np.linalg.eigvals(A_S), dt, spectral_scale(A_S, dt))
    if not closed_loop_stable:
        delay = 0.0
    elif pms.size == 0:
        delay = math.inf
    else:  # the delay that turns some gain crossover onto -180 deg (a crossover below it turns a full circle)
        delay = float(np.min(np.radians(np.where(pms > 0.0, pms, pms + 360.0)) / wgcs))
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


def loop_margins(lin: LinearModel, K: np.ndarray, input: str | None = None, *,
                 states: Sequence[str] | None = None, inputs: Sequence[str] | None = None) -> Margins:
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
