"""Linear MPC of the HTAUV pitch on OSQP or DAQP, scheduled by mission phase.

Overview
--------
Each mission phase (glide dive and climb; level flight and hover in a mission plan,
:mod:`controller.missions.plan_flight`) has its trim point, its ZOH-discretised linear model
(:mod:`controller.mpc.phase_model`), its filter and one condensed QP (:class:`controller.mpc.qp.PhaseQP`)
over the inputs it moves, built once; its weights and filter noise levels are the settings' with the
level or hover tables over them (:func:`phase_weights`, :func:`phase_process_noise`). Each step the
controller (:class:`MpcController`)

1. filters the measurements (the settings' measurement set, by default ``z, theta, q, d_p,
   delta``) with a steady-state Kalman filter augmented with two constant disturbances
   (:mod:`controller.mpc.estimator`), for offset-free tracking;
2. advances the mission's phase logic on the estimated depth, depth rate (the model's ``z_dot``
   output) and the distance dead-reckoned from the estimated speed; at a phase change it switches
   the model, trim, QP and filter of the phase, keeping the estimate, and warm-starts the new QP from
   the last plan shifted by one step;
3. computes the steady-state target ``(x_s, u_s)`` that holds the phase's set points (pitch,
   piston) against the estimated disturbance;
4. updates only the QP's vectors (linear term, bounds), warm-starts the backend
   ``[mpc] solver`` names (:mod:`controller.mpc.backends`), solves, and checks its
   status (:class:`~controller.mpc.backends.QpStatus`); in LTV mode it also updates the matrix
   values of a relinearisation along the previous plan (CasADi Jacobians of the
   sample map; slower: ~5 ms per step against ~0.1-0.2 ms);
5. projects the QP's first input onto the hard limits (phase sign bounds of the
   elevator, rate limit, piston speed and stroke), or, when the QP was not solved
   (any status but ``SOLVED``: an iteration or time limit, a numerical failure),
   applies the shifted previous plan or the clipped unconstrained law
   (:meth:`PhaseQP.unconstrained_gain`), and logs the step.

The controller interface (shared with the baselines) is described in :mod:`controller.modes.interface`.

Phase change and the elevator rate: the command-rate limit counts from the previous
command projected onto the new phase's sign bound, so at a phase change the command
steps to zero at once (never to the wrong sign); the servo's own rate limit then
carries the actual elevator through zero.

Computational delay (``[mpc] computational_delay``, :data:`controller.settings.COMPUTATIONAL_DELAYS`):
with ``"one_step"`` the command computed at ``t_k`` takes effect at ``t_{k+1}``, and the one committed at
``t_{k-1}`` acts over ``[t_k, t_{k+1})``. The step then filters ``y_k`` (the filter's time update having used
the command that acted), predicts ``x_{k+1|k}`` with that command held (the disturbance estimate held
constant) and works from the prediction throughout: the phase logic sees the vehicle at ``t_{k+1}`` (the
predicted depth and depth rate, the distance dead-reckoned to then, so a turn or a leg end switches the
model, QP and filter for the command that acts after it), the QP's initial state, the command-rate limit
(from the held command, the one acting just before), the travel an actuator can reach, the shifted plan and
the LQR law of the fallback chain all start from ``x_{k+1|k}``; the plan's first input is the command for
``[t_{k+1}, t_{k+2})``. The log keeps the filtered estimate (``<state>_hat``), adds the prediction
(``<state>_pred``), and gives each row the command and phase acting at its time
(:meth:`~controller.modes.interface.MissionController.log`). With ``"none"`` (the default) every step is as
without the option.

Backend (``[mpc] backend``): ``"python"`` runs the steps above in NumPy and OSQP's Python interface; ``"c"`` in
the generated C core (:mod:`controller.mpc.export`: the same matrices as constant arrays, each phase's QP as OSQP
generated code, this discrete logic in ``htauv_mpc.c``), compiled on first use and called through ctypes, the
mission, measurement handling and log staying here. Both compute the same floating-point operations in the
same order (:mod:`controller.mpc.ordered`), so their commands are the same bits.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from controller.disturbances import DISTURBANCE_NAMES, DISTURBANCES
from controller.modes.interface import Measurement, MissionController
from controller.modes.mode import mode_of, tabled_modes
from controller.modes.phases import Mission, Navigation, PhaseSpec
from controller.mpc.estimator import DisturbanceKalmanFilter, FilterModel, filter_model
from controller.mpc.ordered import matvec
from controller.mpc.phase_model import DiscreteModel, discrete_model, measurement_rows, prediction_states
from controller.mpc.qp import PhaseQP, QpSolution
from controller.settings import MOVE_SUFFIX, Settings
from plant.errors import ParameterError
from plant.model import RATE, GliderModel
from plant.signals import PATH_STATES, THRUST_INPUT, THRUST_STATE
from plant.simulate import step_function
from plant.simulate.buffered import BufferedFunction

if TYPE_CHECKING:
    from controller.mpc.export.runtime import CoreStepper

FALLBACK_NONE, FALLBACK_PLAN, FALLBACK_LQR = 0, 1, 2
"""Values of the ``fallback`` log column: QP solution, shifted previous plan, clipped LQR law."""

DISTURBANCE_LOG_NAMES = {"pitch_acceleration": "d_pitch_hat", "buoyancy_offset": "d_buoyancy_hat"}
"""Log column of each disturbance estimate."""


def mpc_log_columns(ctrl: MissionController, measured: Sequence[str], states: Sequence[str],
                    command_delay: int) -> tuple[tuple[str, str], ...]:
    """``(name, unit)`` of an MPC's log, one row per step (the Python MPC's, a controller FMU's): references,
    commands, the QP's first input, elevator bounds, envelope slacks, QP status, iterations, solve time,
    fallback, measurements, filtered states and disturbances, with a delay the one-step prediction."""
    m = ctrl.model
    elevator = m.signal("delta_cmd").unit
    cols = ctrl._reference_columns()
    cols += [(f"qp_{s.name}", s.unit) for s in m.inputs]
    cols += [("elevator_low", elevator), ("elevator_high", elevator), ("slack_pitch", m.signal("theta").unit),
             ("slack_depth", m.signal("z").unit), ("status", "-"), ("iterations", "-"), ("solve_time", "s"),
             ("fallback", "-")]
    cols += [(f"{n}_meas", m.signal(n).unit) for n in measured]
    cols += [(f"{n}_hat", m.signal(n).unit) for n in states]
    cols += [(DISTURBANCE_LOG_NAMES[d.name], d.unit) for d in DISTURBANCES]
    if command_delay:
        cols += [(f"{n}_pred", m.signal(n).unit) for n in states]
    return tuple(cols)


@dataclass
class _PhaseData:
    spec: PhaseSpec
    dm: DiscreteModel
    """The phase model over every input (the filter's)."""
    qp: PhaseQP
    """The QP over the phase's free inputs."""
    kf: FilterModel
    K: np.ndarray
    free: list[int]
    """Positions of the free inputs among the model's."""
    held: np.ndarray
    """The model's inputs with the held ones at their values (the free ones at their trim), shape (nu,)."""

    def full(self, u_free: np.ndarray) -> np.ndarray:
        """A model input vector (nu,) from the free inputs."""
        out = self.held.copy()
        out[self.free] = u_free
        return out


OPTIONAL_SIGNALS = (THRUST_STATE.name, THRUST_INPUT.name, THRUST_INPUT.name + MOVE_SUFFIX)
"""Settings keys of the thrusters: accepted, and unused, for a vehicle without them (the shipped
settings serve both)."""


def phase_weights(settings: Settings, spec: PhaseSpec) -> dict[str, float]:
    """The stage-cost weights of a phase: its own, or its mode's (``mpc.weights`` with the mode's table,
    e.g. ``mpc.level.weights``, over them: :meth:`controller.modes.mode.Mode.weights`)."""
    if spec.weights is not None:
        return dict(spec.weights)
    return mode_of(spec.phase).weights(settings)


def phase_process_noise(settings: Settings, spec: PhaseSpec) -> dict[str, float]:
    """The process-noise levels of a phase's filter: its mode's (``estimator.process_noise`` with the mode's
    table, e.g. ``mpc.level.process_noise``, over them: :meth:`controller.modes.mode.Mode.process_noise`)."""
    return mode_of(spec.phase).process_noise(settings)


def _check_names(model: GliderModel, settings: Settings, specs: list[PhaseSpec]) -> None:
    """Every weight and process-noise entry must name a signal of this model; each phase's free inputs
    need a positive weight."""
    weighted = set(model.state_names) - set(PATH_STATES)
    inputs = set(model.input_names)
    modes = [(m, m.overrides(settings)) for m in tabled_modes()]
    tables = [("mpc.weights", settings.mpc.weights, weighted)]
    tables += [(m.weights_key, table.weights, weighted | {"z"}) for m, table in modes if table is not None]
    for where, table, states in tables:
        for key in table:
            base = key.removesuffix(MOVE_SUFFIX)
            if key not in states and key not in inputs and base not in inputs and key not in OPTIONAL_SIGNALS:
                raise ParameterError(f"The '{where}.{key}' setting names no state or input of the "
                                     f"'{model.params.name}' model; expected one of: "
                                     f"{', '.join(sorted(states | inputs))} (or an input followed by '{MOVE_SUFFIX}')")
    for spec in specs:
        w = phase_weights(settings, spec)
        where = mode_of(spec.phase).weights_key
        for name in spec.free_inputs:
            if w.get(name, 0.0) + w.get(name + MOVE_SUFFIX, 0.0) <= 0:
                raise ParameterError(f"each input needs a positive weight: '{where}.{name}' or "
                                     f"'{where}.{name}{MOVE_SUFFIX}'. Got none for '{name}'.")
    expected = (*prediction_states(model), *DISTURBANCE_NAMES)
    noise = settings.estimator.process_noise
    mode_noise = [(m.noise_key, table.process_noise) for m, table in modes if table is not None]
    for where, entries in [("estimator.process_noise", noise), *mode_noise]:
        for key in entries:
            if key not in expected and key not in OPTIONAL_SIGNALS:
                raise ParameterError(f"The '{where}.{key}' setting names no predicted state or disturbance of the "
                                     f"'{model.params.name}' model; expected: {', '.join(expected)}")
    missing = [n for n in expected if n not in noise]
    if missing:
        raise ParameterError(f"missing setting 'estimator.process_noise.{missing[0]}': every predicted state "
                             f"and disturbance needs a process-noise level ({', '.join(expected)})")


class MpcController(MissionController):
    """Output-feedback MPC of the HTAUV pitch over a sawtooth mission.

    Takes the parameters of :class:`controller.modes.interface.MissionController` (model, settings, mission).

    Raises
    ------
    ParameterError, TrimError
        For invalid settings (e.g. a weight or noise level naming no signal of the model) or a glide
        angle without a steady glide.
    """

    name = "MPC"

    def __init__(self, model: GliderModel, settings: Settings | None = None,
                 mission: Mission | None = None) -> None:
        super().__init__(model, settings, mission)
        _check_names(model, self.settings, list(self.mission.phases.values()))
        s = self.settings.mpc
        self.ltv = s.mode == "ltv"
        self.states = prediction_states(model)
        self._phases: dict[Hashable, _PhaseData] = {}
        for key, spec in self.mission.phases.items():
            noise = phase_process_noise(self.settings, spec)
            process = np.array([noise[n] for n in (*self.states, *DISTURBANCE_NAMES)])
            dm = discrete_model(model, spec.trim, s.sample_time, spec.elevator_side)
            free = [model.input_index(n) for n in spec.free_inputs]
            held = spec.trim.u.copy()
            for j, a in enumerate(self.actuators):
                lo, hi = spec.bounds(a)
                if lo == hi:
                    held[j] = lo
            qp = PhaseQP(dm.restricted(spec.free_inputs), s, actuators=tuple(self.actuators[j] for j in free),
                         input_bounds=spec.input_bounds, depth_envelope=self.mission.depth_envelope,
                         setpoints=spec.setpoints, tracked=spec.tracked, weights=phase_weights(self.settings, spec),
                         cost_states=spec.cost_states)
            C, offset = measurement_rows(model, spec.trim, self.states, self.measured)
            kf = filter_model(dm.A, dm.B, dm.c, dm.Bd, C, offset, dm.x_trim, dm.u_trim, process, self.noise_std)
            self._phases[key] = _PhaseData(spec, dm, qp, kf, qp.unconstrained_gain(), free, held)
        self._step = step_function(model, s.sample_time, method="rk4", substeps=5)
        # LTV: the sample map's Jacobians at delta = 0 are those on the side each phase allows.
        self._ltv_step = ({key: _step_jacobians(model, step_function(
            model, s.sample_time, method="rk4", substeps=5, elevator_side=spec.elevator_side)).map(s.horizon)
            for key, spec in self.mission.phases.items()} if self.ltv else None)
        self._idx = [model.state_index(n) for n in self.states]
        self._measured_states = [(i, self.states.index(n)) for i, n in enumerate(self.measured) if n in self.states]
        self._navigation = BufferedFunction(_output_function(model, ("z_dot", "V", "zeta")))
        self._z = self.states.index("z")
        self._rate_driven = [(a, self.states.index(a.state)) for a in self.actuators if a.kind == RATE]
        self._full = np.zeros(model.nx)
        self._core: CoreStepper | None = None
        self.reset()
        if s.backend == "c":  # the compiled C core runs the steps (controller.mpc.export)
            from controller.mpc.export.runtime import CoreStepper

            self._core = CoreStepper(self)

    # ------------------------------------------------------------------ API
    @property
    def failures(self) -> int:
        """Number of steps on which the QP was not solved (fallback applied)."""
        return self._failures

    def phase_qp(self, phase: Hashable) -> PhaseQP:
        """The QP of a phase by its key in ``mission.phases`` (for analysis and benchmarks)."""
        return self._phases[phase].qp

    def unconstrained_gain(self, phase: Hashable | None = None) -> np.ndarray:
        """The LQR-equivalent law of a phase's QP (see :meth:`PhaseQP.unconstrained_gain`)."""
        return self._phases[self.mission.key if phase is None else phase].qp.unconstrained_gain()

    def reset(self) -> None:
        """Restart the mission logic, the estimator, the plan and the log."""
        self.mission.reset()
        if self._core is not None:
            self._core.reset()
        self._filter: DisturbanceKalmanFilter | None = None
        self._u_prev = self._phases[self.mission.key].spec.trim.u.copy()
        self._plan: np.ndarray | None = None
        self._plan_states: np.ndarray | None = None
        self._plan_age = 0
        self._failures = 0
        self._dropouts = 0
        self._distance = 0.0
        self._rows = []
        self._params: list[tuple[Hashable, np.ndarray]] = []

    def qp_parameters(self) -> list[tuple[Hashable, np.ndarray]]:
        """The ``(phase, ps)`` of every step so far (LTI parameter vectors of :meth:`PhaseQP.parameters`),
        for replaying the same QPs to other solvers."""
        return list(self._params)

    @property
    def log_columns(self) -> tuple[tuple[str, str], ...]:
        """``(name, unit)`` of the controller log, one row per step (:func:`mpc_log_columns`)."""
        return mpc_log_columns(self, self.measured, self.states, self.command_delay)

    def step(self, t: float, y: Measurement) -> np.ndarray:
        """One control step.

        Parameters
        ----------
        t : float
            Time (s), logged.
        y : array_like or mapping
            Measurements: an array over :attr:`measured` (default ``z [m], theta [rad], q [rad/s],
            d_p [m], delta [rad]``), the plant's output vector (ny,), or a mapping by name.

        Returns
        -------
        numpy.ndarray, shape (nu,)
            The inputs (htauv: ``delta_cmd [rad], piston_speed_cmd [m/s]``), to hold for one sample time:
            from ``t``, or from ``t`` + one sample time with ``computational_delay = "one_step"``.
        """
        if self._core is not None:
            return self._core.step(t, y)
        ym = self.measurement(y)
        data = self._phases[self.mission.key]
        if self._filter is None:  # from the mission's start (a plan may start at rest), measured states as measured
            x0 = np.asarray(self.mission.initial_state(), dtype=float)[self._idx]
            for i, k in self._measured_states:
                if math.isfinite(ym[i]):
                    x0[k] = ym[i]
            nonlinear = self.settings.estimator.prediction == "nonlinear"
            self._filter = DisturbanceKalmanFilter(data.kf, x0, self._predict_nonlinear if nonlinear else None)
        x_hat, d_hat = self._filter.correct(ym)
        x_plan = x_hat
        if self.command_delay:  # optimise for the sample the command takes effect at
            self._filter.predict(self._u_prev)  # the command acting over [t, t + Ts)
            x_plan = self._filter.x_pred
        if self.mission.update(self._navigate(t, x_hat, x_plan if self.command_delay else None)):
            previous = data
            data = self._phases[self.mission.key]
            self._filter.set_model(data.kf)
            self._switch_plan(previous, data)
        qp, dm, spec = data.qp, data.dm, data.spec
        x_use = x_plan.copy()
        for a, i in self._rate_driven:  # the travel reachable in one sample counts from inside the end stops
            x_use[i] = self.clipped_travel(a.state, x_use[i])
        u_prev = self.previous_in_bounds(self._u_prev, spec)
        xs, us = qp.target(d_hat)
        ps = qp.parameters(x_use - dm.x_trim, d_hat, xs, us, u_prev[data.free] - qp.dm.u_trim)
        self._params.append((self.mission.key, ps))
        sol = qp.solve(ps, self._ltv_models(data, x_use) if self.ltv else None)
        u_raw, fallback = self._fallback(sol, data, x_use, xs, us, u_prev)
        u = self.project(data.full(u_raw), u_prev, dict(zip(self.states, x_use)), spec)
        if not self.command_delay:
            self._filter.predict(u)
        self._u_prev = u
        self._rows.append([*self._reference_row(t, spec, u), *data.full(sol.u0), *spec.elevator_bounds,
                           sol.slack_pitch, sol.slack_depth, sol.status, sol.iterations, sol.solve_time,
                           fallback, *ym, *x_hat, *d_hat, *(x_plan if self.command_delay else ())])
        return u

    def _navigate(self, t: float, x_hat: np.ndarray, x_next: np.ndarray | None = None) -> Navigation:
        """The mission's view from the estimate: depth, depth rate, and the distance dead-reckoned from the
        estimated speed and glide angle; with the one-step prediction ``x_next``, the view at ``t + Ts``
        (its depth and depth rate, the distance dead-reckoned to then), where the command takes effect."""
        self._full[self._idx] = x_hat
        z_dot, V, zeta = self._navigation(self._full)[0].tolist()
        travelled = V * math.cos(zeta) * self.sample_time
        if x_next is None:
            nav = Navigation(t, float(x_hat[self._z]), z_dot, self._distance)
        else:
            self._full[self._idx] = x_next
            z_dot = float(self._navigation(self._full)[0][0])
            nav = Navigation(t + self.sample_time, float(x_next[self._z]), z_dot, self._distance + travelled)
        self._distance += travelled
        return nav

    def _switch_plan(self, previous: _PhaseData, data: _PhaseData) -> None:
        """At a phase change: warm-start the new phase's QP from the last plan shifted by one step (its
        free inputs, held inputs at the new phase's values), and forget that plan as a fallback."""
        if self._plan is not None:
            full = np.array([previous.full(u) for u in self._plan])
            shifted = np.vstack([full[1:], full[-1:]])
            data.qp.warm_start(np.clip(shifted[:, data.free], *_free_bounds(data)))
        self._plan = None
        self._plan_states = None

    # ------------------------------------------------------------ helpers
    def _fallback(self, sol: QpSolution, data: _PhaseData, x_use: np.ndarray, xs: np.ndarray, us: np.ndarray,
                  u_prev: np.ndarray) -> tuple[np.ndarray, int]:
        """The QP's first input, or after a failure the shifted previous plan or the clipped LQR law."""
        if sol.solved:
            self._plan, self._plan_age = sol.plan, 0
            self._plan_states = sol.states if self.ltv else None  # the LTV relinearisation follows it
            return sol.u0, FALLBACK_NONE
        self._failures += 1
        self._plan_age += 1
        if self._plan is not None and self._plan_age < len(self._plan):
            return self._plan[self._plan_age], FALLBACK_PLAN
        dm, u_trim = data.dm, data.qp.dm.u_trim
        xi = np.concatenate([(x_use - dm.x_trim)[data.qp.cost_idx] - xs, u_prev[data.free] - u_trim - us])
        return u_trim + us - matvec(data.K, xi), FALLBACK_LQR

    def _full_state(self, x: np.ndarray) -> np.ndarray:
        """A model state vector (nx,) from a prediction-state vector (the horizontal position at 0)."""
        full = np.zeros(self.model.nx)
        full[self._idx] = x
        return full

    def _predict_nonlinear(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.asarray(self._step(self._full_state(x), u, self.model.p0)).ravel()[self._idx]

    def _ltv_models(self, data: _PhaseData, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The one-sample map and its exact Jacobians (CasADi, fixed-step RK4 of the model, one
        call for the whole horizon) along the last plan shifted by one step, or at the current
        estimate when there is no fresh plan; in deviations from the phase trim.

        The actuator rows keep the phase model's linear dynamics: the QP keeps the piston off its
        end stops and the elevator commands within its rate, where these are exact; relinearising
        the end-stop fade or the servo's rate clip would only add kinks.
        """
        model, N, dm = self.model, self.settings.mpc.horizon, data.dm
        idx = self._idx
        if self._plan is None or self._plan_states is None or self._plan_age != 0:
            xbar = np.repeat(x0[None], N, axis=0)
            ubar = np.repeat(self._u_prev[None], N, axis=0)
        else:
            xbar = np.vstack([x0[None], self._plan_states[:N - 1]])
            plan = np.array([data.full(u) for u in self._plan])
            ubar = np.vstack([plan[1:], plan[-1:]])
        full = np.zeros((N, model.nx))
        full[:, idx] = xbar
        assert self._ltv_step is not None
        x_next, A, B = self._ltv_step[data.spec.phase](full.T, ubar.T)
        A = np.asarray(A).reshape(model.nx, N, model.nx).transpose(1, 0, 2)[:, idx][:, :, idx]
        B = np.asarray(B).reshape(model.nx, N, model.nu).transpose(1, 0, 2)[:, idx]
        x_next = np.asarray(x_next).T[:, idx]
        Ad, Bd = A.copy(), B.copy()
        dx = xbar - dm.x_trim
        du = ubar - dm.u_trim
        e = x_next - dm.x_trim - np.einsum("kij,kj->ki", Ad, dx) - np.einsum("kij,kj->ki", Bd, du)
        act = [dm.index(a.state) for a in self.actuators]
        Ad[:, act, :] = dm.A[act, :]
        Bd[:, act, :] = dm.B[act, :]
        e[:, act] = dm.c[act]
        return Ad, Bd[:, :, data.free], e


def _step_jacobians(model: GliderModel, step: ca.Function) -> ca.Function:
    """``(x, u) -> (x_next, dx_next/dx, dx_next/du)`` of a one-sample map at the model's ``p0``."""
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    xn = step(x, u, model.p0)
    return ca.Function("step_jacobians", [x, u], [xn, ca.jacobian(xn, x), ca.jacobian(xn, u)])


def _output_function(model: GliderModel, names: tuple[str, ...]) -> ca.Function:
    """``values = F(x)``: some outputs of the model at the state ``x`` (nx,) (outputs do not depend on ``u``)."""
    x = ca.SX.sym("x", model.nx)
    y = model.h(x, ca.SX.zeros(model.nu), model.p0)
    return ca.Function("outputs", [x], [ca.vertcat(*(y[model.output_index(n)] for n in names))])


def _free_bounds(data: _PhaseData) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the phase's free inputs."""
    bounds = [data.qp.input_bounds[n] for n in data.spec.free_inputs]
    return np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
