"""Baseline controllers on the same mission: piston only (no elevator), and a PID pitch loop.

Both share the MPC's interface (``step(t, y) -> u``, ``reset()``, ``done``, ``log()``,
``sample_time``, ``mission``) and its phase logic, measurements and piston rule:
the piston runs toward the phase's set point at up to its speed limit.

PID tuning rule (:func:`tune_pid`)
----------------------------------
On the phase's discrete linear model (ZOH at the sample time, servo included),
from the elevator command to pitch ``G_theta(z)`` and to pitch rate ``G_q(z)``,
the law is ``u = u_trim + Kp (e + (Ts / Ti) sum e) - Kp Td q`` with
``e = theta_ref - theta`` (derivative on the measured pitch rate), with

- ``Ti = 4 Td`` (the classical ratio, a double zero) and ``Td = 1 / w_c``
  (37 deg of phase lead at the crossover),
- ``Kp`` so that ``|L(e^{j w_c Ts})| = 1`` for the loop ``L`` broken at the elevator,
- the crossover ``w_c`` the highest (on a log grid of 120 points up to 0.95 Nyquist)
  at which the loop has at least 60 deg of phase margin, at least 6 dB of gain
  margin, and a stable closed loop.
The achieved margins are reported by :func:`tune_pid` (``PidGains``).

The loop is one state-space system, the elevator plant's five states and the integrator's one
(:func:`pid_loop`): a product of transfer functions would carry the plant's poles twice, and the
margins of its polynomials (their roots) moved by tens of degrees with the BLAS kernel. The closed
loop's stability comes from the eigenvalues of that system, the margins from its frequency response
(:func:`loop_margins`). The search takes the first crossover that passes, from the top, so no two
candidates are ever compared: each decision compares a well-conditioned number with a fixed bound.
On the htauv's glides and level flight every crossover tried lies at least 1.2 deg of phase from the
60 deg, 0.04 of pole radius from the unit circle, and the accepted ones 3 deg of phase margin and a
gain margin of 1.5 above their bounds, while a relative 1e-12 in every entry of the plant's matrices
moves the gains and margins by 2e-12.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from controller.modes.interface import Measurement, MissionController
from controller.modes.mode import PidLaw, mode_of
from controller.modes.phases import GLIDE_PHASES, Mission, Navigation, PhaseSpec
from controller.modes.sawtooth import SawtoothMission
from controller.mpc.phase_model import DiscreteModel, discrete_model
from controller.settings import Settings, load_settings
from plant.errors import ParameterError, SolverError
from plant.linearize import linearize_trim
from plant.model import GliderModel

PHASE_MARGIN = math.radians(60.0)
"""Phase margin the PID rule tunes for (rad)."""
MIN_GAIN_MARGIN = 2.0
"""Least gain margin (6 dB) the PID rule accepts."""
MARGIN_SLACK = math.radians(0.5)
"""rad: the loop's phase margin over all its gain crossovers may fall this far below :data:`PHASE_MARGIN`
(the one at the tuned crossover meets it exactly: a second crossover must not undercut it by more)."""
TI_OVER_TD = 4.0
CROSSOVER_GRID = (1e-2, 0.95, 120)
"""The crossovers tried: from this lowest frequency (rad/s) to this fraction of the Nyquist frequency, in
this many log-spaced points."""
MARGIN_GRID = (1e-4, 250)
"""The frequency response the margins are read from: log-spaced from this lowest frequency (rad/s) to
the Nyquist frequency, this many points (the margins of the tuned loops agree with those of 32000 points
to 1e-5 deg and 2e-6 of the gain margin)."""
STABILITY_TOL = 1e-9
"""The closed loop is stable when every pole lies within ``1 - STABILITY_TOL`` of the origin (z-plane):
a pole on the unit circle to round-off is not. The tuned loops' poles lie within 0.95, the rejected
faster crossovers' beyond 1.04 (the preset vehicles' glides and level flight)."""
PISTON_GAIN = 0.5
"""1/s: piston speed command per metre of set-point error (saturating at the speed limit)."""
DEPTH_RATE_FILTER = 0.2
"""Weight of a new finite-difference depth rate in the baselines' first-order filter."""

LEVEL_DEPTH_GAIN = 0.1
"""rad of pitch reference per metre of depth error in level flight (deeper: nose up)."""
LEVEL_DEPTH_TI = 60.0
"""s: integral time of the level depth loop."""
LEVEL_DEPTH_RATE_GAIN = 0.5
"""rad of pitch reference per m/s of depth rate in level flight."""
LEVEL_PITCH_SPAN = math.radians(10.0)
"""rad: the depth loop moves the pitch reference at most this far from the trim."""
HOVER_BANDWIDTH = 0.05
"""rad/s: the triple pole of the hover's depth loop (the piston's 2 mm/s makes faster loops saturate)."""
HOVER_RATE_FILTER = 0.05
"""Weight of a new depth rate in the hover loop's slower filter (a time constant of ~10 s: the depth
noise would otherwise move the piston back and forth)."""

BASELINE_MEASUREMENTS = ("z", "theta", "q", "d_p")
"""Outputs the baselines need in the measurement set."""


@dataclass(frozen=True)
class PidGains:
    """Tuned PID of one phase and the margins it achieves on the linear model.

    Attributes
    ----------
    kp : float
        rad of elevator per rad of pitch error (negative: nose-down elevator is positive).
    ti, td : float
        Integral and derivative times (s).
    crossover : float
        Gain crossover (rad/s).
    phase_margin : float
        rad; gain_margin : float (ratio, inf if none).
    """

    kp: float
    ti: float
    td: float
    crossover: float
    phase_margin: float
    gain_margin: float


_ELEVATOR_LOOP_STATES = ("theta", "v1", "v3", "q", "delta")
"""States the elevator reaches (depth does not feed back; the piston is held)."""


def elevator_plant(dm: DiscreteModel) -> control.StateSpace:
    """The phase model from the elevator command (rad) to ``(theta, q)`` (rad, rad/s), over the states the
    elevator reaches (:data:`_ELEVATOR_LOOP_STATES`); the phase model's sample time."""
    idx = [dm.index(n) for n in _ELEVATOR_LOOP_STATES]
    C = np.eye(len(idx))[[_ELEVATOR_LOOP_STATES.index("theta"), _ELEVATOR_LOOP_STATES.index("q")]]
    return control.ss(dm.A[np.ix_(idx, idx)], dm.B[idx, :1], C, np.zeros((2, 1)), dm.dt)


def pid_loop(plant: control.StateSpace, kp: float, ti: float, td: float) -> control.StateSpace:
    """The loop broken at the elevator command (negative-feedback convention), one state-space system.

    Parameters
    ----------
    plant : control.StateSpace
        Discrete model from the elevator command (rad) to ``(theta, q)`` (rad, rad/s), sample time ``Ts``.
    kp : float
        rad of elevator per rad of pitch error.
    ti, td : float
        Integral and derivative times (s).

    Returns
    -------
    control.StateSpace
        SISO, the plant's states and the integrator's ``sum theta`` last (one more state), sample time
        ``Ts``: ``L(z) = kp ((1 + Ts / (ti (z - 1))) G_theta(z) + td G_q(z))``.
    """
    Ts = plant.dt
    controller = control.ss([[1.0]], [[1.0, 0.0]], [[kp * Ts / ti]], [[kp, kp * td]], Ts)
    return control.series(plant, controller)


def closed_loop_stable(loop: control.StateSpace) -> bool:
    """Every pole of ``feedback(loop, 1)`` within ``1 - STABILITY_TOL`` of the origin (discrete loop)."""
    poles = control.feedback(loop, 1).poles()
    return bool(np.max(np.abs(poles)) < 1.0 - STABILITY_TOL)


def loop_margins(loop: control.StateSpace) -> tuple[float, float]:
    """Gain margin (ratio) and phase margin (rad) of a discrete SISO loop over (0, Nyquist].

    From ``control.stability_margins`` on the loop's frequency response (:data:`MARGIN_GRID`), evaluated
    on the state-space system; the Nyquist frequency, where a discrete loop is real, is a phase crossover
    of its own when ``L(-1) < 0`` (the interpolated response ends just below it).

    Returns
    -------
    gain_margin : float
        Of the phase crossover closest to 1 in log (as ``control.margin``); ``inf`` if none.
    phase_margin : float
        The smallest over all gain crossovers; ``inf`` if the loop gain never reaches 1.
    """
    low, points = MARGIN_GRID
    omega = np.geomspace(low, math.pi / loop.dt, points)[:-1]
    gms, pms, *_ = control.stability_margins(control.frd(loop, omega), returnall=True)
    gains = np.asarray(gms, dtype=float)
    at_nyquist = float(np.real(loop(-1.0)))
    if at_nyquist < 0.0:
        gains = np.append(gains, 1.0 / abs(at_nyquist))
    gain = float(gains[np.argmin(np.abs(np.log(gains)))]) if gains.size else math.inf
    phase = math.radians(float(np.min(pms))) if len(pms) else math.inf
    return gain, phase


def tune_pid(dm: DiscreteModel) -> PidGains:
    """The PID of the module's rule for one phase model (see the module docstring).

    Raises
    ------
    SolverError
        If no crossover gives the 60 deg phase margin.
    """
    Ts = dm.dt
    plant = elevator_plant(dm)
    sign = -1.0 if float(np.real(plant.dcgain())[0, 0]) < 0 else 1.0

    def unit_loop(w: float) -> complex:
        zeta = np.exp(1j * w * Ts)
        g = plant(zeta)
        td = 1.0 / w
        ti = TI_OVER_TD * td
        pi = 1 + Ts / (ti * (zeta - 1))
        return complex(sign * (pi * g[0, 0] + td * g[1, 0]))

    def margin_error(w: float) -> float:
        phase = np.angle(unit_loop(w))  # in (-pi, pi]; the margin is phase + pi
        return (phase + math.pi) % (2 * math.pi) - PHASE_MARGIN

    low, fraction, points = CROSSOVER_GRID
    grid = np.logspace(math.log10(low), math.log10(fraction * math.pi / Ts), points)
    for w in grid[::-1]:
        if margin_error(w) < 0:
            continue
        kp = sign / abs(unit_loop(w))
        td = 1.0 / w
        loop = pid_loop(plant, kp, TI_OVER_TD * td, td)
        if not closed_loop_stable(loop):
            continue
        gm, pm = loop_margins(loop)
        if gm >= MIN_GAIN_MARGIN and pm >= PHASE_MARGIN - MARGIN_SLACK:
            break
    else:
        raise SolverError("no PID crossover gives a 60 deg phase margin and a 6 dB gain margin "
                          "on the phase model")
    wc, ti, td = float(w), float(TI_OVER_TD * td), float(td)
    return PidGains(kp=kp, ti=ti, td=td, crossover=wc, phase_margin=pm, gain_margin=gm)


class _Baseline(MissionController):
    """Shared mission logic, piston rule and log of the baselines."""

    name = "baseline"
    failures = 0

    def __init__(self, model: GliderModel, settings: Settings | None = None,
                 mission: Mission | None = None) -> None:
        super().__init__(model, settings, mission)
        missing = [n for n in BASELINE_MEASUREMENTS if n not in self.measured]
        if missing:
            raise ParameterError(f"the {self.name} baseline needs '{missing[0]}' in 'estimator.measurements' "
                                 f"(it measures {', '.join(BASELINE_MEASUREMENTS)})")
        self.reset()

    def reset(self) -> None:
        self.mission.reset()
        self._z_prev: float | None = None
        self._z_rate = 0.0
        self._distance = 0.0
        self._u_prev = self.mission.spec.trim.u.copy()
        self._rows = []
        self._last: dict[str, float] = {}
        self._dropouts = 0
        self._reset_law()

    def _reset_law(self) -> None:
        pass

    @property
    def log_columns(self) -> tuple[tuple[str, str], ...]:
        unit = self.model.signal("delta_cmd").unit
        return (*self._reference_columns(), ("elevator_low", unit), ("elevator_high", unit))

    def step(self, t: float, y: Measurement) -> np.ndarray:
        """One step: same signature and return value as :meth:`controller.mpc.controller.MpcController.step`."""
        m = self._held(self.measurement(y))
        if self._z_prev is not None:
            rate = (m["z"] - self._z_prev) / self.sample_time
            self._z_rate += DEPTH_RATE_FILTER * (rate - self._z_rate)
        self._z_prev = m["z"]
        spec = self.mission.spec
        nav = Navigation(t, m["z"], self._z_rate, self._distance)
        # Dead reckoning at the phase's nominal speed over ground (the baselines measure no speed).
        self._distance += spec.trim["V"] * math.cos(spec.trim["zeta"]) * self.sample_time
        if self.mission.update(nav):
            self._reset_law()
            spec = self.mission.spec
        command = {a.input: spec.bounds(a)[0] if spec.bounds(a)[0] == spec.bounds(a)[1] else spec.trim[a.input]
                   for a in self.actuators}
        command.update(self._law(m, spec))
        u_raw = np.array([command[n] for n in self.model.input_names])
        u = self.project(u_raw, self.previous_in_bounds(self._u_prev, spec),
                         {"d_p": self.clipped_travel("d_p", m["d_p"])}, spec)
        self._after(m, spec, u)
        self._u_prev = u
        self._rows.append([*self._reference_row(t, spec, u), *spec.elevator_bounds])
        return u

    def _law(self, m: dict[str, float], spec: PhaseSpec) -> dict[str, float]:
        """The commands of the free inputs in a phase (the others stay at their trim or held values)."""
        return {"delta_cmd": self._elevator(m, spec),
                "piston_speed_cmd": PISTON_GAIN * (spec.piston_setpoint - m["d_p"])}

    def _held(self, values: np.ndarray) -> dict[str, float]:
        """The measurements by name; a dropout holds the signal's last value (first: the phase's trim)."""
        for name, value in zip(self.measured, values):
            if np.isfinite(value):
                self._last[name] = float(value)
            elif name not in self._last:
                self._last[name] = self.mission.spec.trim[name]
        return dict(self._last)

    def _elevator(self, m: dict[str, float], spec: PhaseSpec) -> float:
        return 0.0

    def _after(self, m: dict[str, float], spec: PhaseSpec, u: np.ndarray) -> None:
        pass


class NoElevatorController(_Baseline):
    """Piston only, elevator held at zero (the source paper's "without elevator" case); glides only."""

    name = "no elevator"

    def __init__(self, model: GliderModel, settings: Settings | None = None,
                 mission: Mission | None = None) -> None:
        super().__init__(model, settings, mission)
        other = sorted({spec.phase.name.lower() for spec in self.mission.phases.values()
                        if spec.phase not in GLIDE_PHASES})
        if other:
            raise ParameterError(f"the no-elevator baseline flies glides only; this mission has {', '.join(other)} "
                                 "phases (use the PID baseline)")


def _pid_law(spec: PhaseSpec) -> PidLaw:
    """The PID law of a phase's mode (:attr:`controller.modes.mode.Mode.pid`)."""
    return mode_of(spec.phase).pid


class PidController(_Baseline):
    """PID pitch loop on the elevator (gains per phase from :func:`tune_pid`), same sign schedule; in
    level flight a depth loop sets the pitch reference, and in a hover a depth loop drives the piston
    (the mode's law, :class:`controller.modes.mode.PidLaw`: ``PITCH``, ``DEPTH_BY_PITCH``, ``DEPTH_BY_PISTON``).

    Level flight: ``theta_ref = theta_trim + kz (z - z_ref) + kz Ts / tz sum (z - z_ref) + kd z_dot``
    (deeper than the reference: nose up), clipped to :data:`LEVEL_PITCH_SPAN` around the trim; the
    thrust at its trim value (no speed sensor); the piston toward the trim's neutral position.
    Hover: the piston speed ``-(k1 e + k2 z_dot + k3 (d_p - d_p_trim))``, ``e = z - z_ref``, placing a
    triple pole at ``-HOVER_BANDWIDTH`` on the hover's linear heave model (:func:`hover_gains`).

    Anti-windup: the integrals stop while the command sits on a bound in the error's direction.
    """

    name = "PID"

    def __init__(self, model: GliderModel, settings: Settings | None = None,
                 mission: Mission | None = None) -> None:
        s = settings if settings is not None else load_settings()
        m = mission if mission is not None else SawtoothMission(model, s.mission)
        self.gains = {key: tune_pid(discrete_model(model, spec.trim, s.mpc.sample_time, spec.elevator_side))
                      for key, spec in m.phases.items() if _pid_law(spec) is not PidLaw.DEPTH_BY_PISTON}
        self.hover = {key: hover_gains(model, spec) for key, spec in m.phases.items()
                      if _pid_law(spec) is PidLaw.DEPTH_BY_PISTON}
        super().__init__(model, s, m)

    def _reset_law(self) -> None:
        self._integral = 0.0
        self._depth_integral = 0.0
        self._slow_rate = getattr(self, "_z_rate", 0.0)

    def _law(self, m: dict[str, float], spec: PhaseSpec) -> dict[str, float]:
        if _pid_law(spec) is PidLaw.DEPTH_BY_PISTON:
            k1, k2, k3 = self.hover[self.mission.key]
            e = m["z"] - spec.setpoints["z"]
            self._slow_rate += HOVER_RATE_FILTER * (self._z_rate - self._slow_rate)
            return {"piston_speed_cmd": -(k1 * e + k2 * self._slow_rate + k3 * (m["d_p"] - spec.trim["d_p"]))}
        self._slow_rate = self._z_rate
        return super()._law(m, spec)

    def _pitch_reference(self, m: dict[str, float], spec: PhaseSpec) -> float:
        if _pid_law(spec) is not PidLaw.DEPTH_BY_PITCH:
            return spec.pitch_reference
        e = m["z"] - spec.setpoints["z"]
        self._depth_error = e
        offset = LEVEL_DEPTH_GAIN * (e + self._depth_integral / LEVEL_DEPTH_TI) + LEVEL_DEPTH_RATE_GAIN * self._z_rate
        return spec.pitch_reference + min(max(offset, -LEVEL_PITCH_SPAN), LEVEL_PITCH_SPAN)

    def _elevator(self, m: dict[str, float], spec: PhaseSpec) -> float:
        g = self.gains[self.mission.key]
        e = self._pitch_reference(m, spec) - m["theta"]
        self._error = e
        return spec.trim["delta_cmd"] + g.kp * (e + self._integral / g.ti) - g.kp * g.td * m["q"]

    def _after(self, m: dict[str, float], spec: PhaseSpec, u: np.ndarray) -> None:
        law = _pid_law(spec)
        if law is PidLaw.DEPTH_BY_PISTON:
            return
        g = self.gains[self.mission.key]
        unclipped = spec.trim["delta_cmd"] + g.kp * (self._error + self._integral / g.ti) - g.kp * g.td * m["q"]
        applied = u[self.model.input_index("delta_cmd")]
        saturated = abs(unclipped - applied) > 1e-12 and np.sign(g.kp * self._error) == np.sign(unclipped - applied)
        if not saturated:
            self._integral += self._error * self.sample_time
            if law is PidLaw.DEPTH_BY_PITCH:
                self._depth_integral += self._depth_error * self.sample_time


def hover_gains(model: GliderModel, spec: PhaseSpec) -> tuple[float, float, float]:
    """``(k1, k2, k3)`` of the hover's depth loop.

    On the exact linearisation at rest the heave is a triple integrator of the piston speed ``u``,
    ``d3z/dt3 = b u`` (``b``: heave acceleration per metre of piston, from the model's Jacobian); the
    law ``u = -(k1 e + k2 dz/dt + k3 (d_p - d_p_trim))``, in which ``b (d_p - d_p_trim)`` is the heave
    acceleration, places a triple pole at ``-HOVER_BANDWIDTH``.
    """
    lin = linearize_trim(model, spec.trim)
    b = float(lin.A[model.state_index("v3"), model.state_index("d_p")])
    if b == 0.0:
        raise SolverError("the piston does not move the heave at the hover trim: no depth loop")
    w = HOVER_BANDWIDTH
    return w ** 3 / b, 3 * w ** 2 / b, 3 * w
