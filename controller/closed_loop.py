"""Closed-loop missions: a controller against the nonlinear CasADi plant.

:func:`run_mission` samples the plant every ``controller.sample_time``
seconds, adds measurement noise, calls ``controller.step(t, y)``, and
integrates the nonlinear model over the sample with the input held (CVODES,
:func:`plant.simulate.step_function`). The plant may use other parameters than
the controller's model (an unmodelled disturbance), also varying in time.

:class:`MissionResult` holds the true states, inputs, outputs and the
controller's own log; it writes CSV and computes the summary numbers
(:meth:`MissionResult.summary`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional, Union

import numpy as np

from plant.errors import ParameterError, SolverError
from plant.model import GliderModel
from plant.simulate import signal_columns as model_columns, signal_history, step_function
from plant.tables import write_columns_csv

from controller.mission import Phase
from controller.mpc import LOG_COLUMNS

MEASURED_OUTPUTS = ("z", "theta", "q", "d_p", "delta")
LIMIT_TOL = 1e-9
"""Tolerance of the limit checks in :meth:`MissionResult.summary` (SI units)."""


@dataclass
class MissionResult:
    """One closed-loop mission.

    Attributes
    ----------
    name : str
        Controller name.
    t : numpy.ndarray
        Sample times (s), shape (n,).
    x : numpy.ndarray
        True plant states at the samples, shape (n, nx).
    u : numpy.ndarray
        Inputs applied from ``t[k]`` to ``t[k] + Ts``, shape (n, nu).
    y : numpy.ndarray
        True plant outputs at the samples, shape (n, ny).
    log : dict of numpy.ndarray
        The controller's per-step log (each shape (n,)).
    wall_time : float
        Wall time of the run (s).
    """

    name: str
    model: GliderModel
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    log: dict[str, np.ndarray]
    sample_time: float
    depth_envelope: tuple[float, float]
    wall_time: float
    completed: bool
    meta: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        """A plant state, input or output, or a controller-log column, by name; shape (n,)."""
        found = signal_history(self.model, self.t, self.x, self.u, self.y, name)
        if found is not None:
            return found
        if name in self.log:
            return self.log[name]
        raise KeyError(f"unknown signal '{name}'")

    def columns(self) -> list[tuple[str, str]]:
        """``(name, unit)`` of every CSV column."""
        cols = model_columns(self.model)
        units = dict(LOG_COLUMNS)
        taken = {n for n, _ in cols}
        cols += [(n, units.get(n, "-")) for n in self.log if n not in taken]
        return cols

    def to_csv(self, path: Union[str, Path]) -> Path:
        """Write every state, input, output and controller-log column per step (SI units)."""
        return write_columns_csv(path, self.columns(), self.__getitem__)

    # ------------------------------------------------------------ numbers
    def pitch_error(self) -> np.ndarray:
        """True pitch minus the phase's reference (rad), shape (n,)."""
        return self["theta"] - self.log["theta_ref"]

    def summary(self) -> dict[str, float]:
        """Pitch RMS error per phase and overall, limit and envelope violations, solver numbers.

        Violations are how far a signal went past its limit (0 when within); the elevator command
        sign is checked against the phase's sign bound at every sample.
        """
        m = self.model
        Ts = self.sample_time
        err = self.pitch_error()
        phase = self.log["phase"].astype(int)
        out: dict[str, float] = {"duration": float(self.t[-1] - self.t[0] + Ts), "steps": int(self.t.size),
                                 "pitch_rms_deg": _rms_deg(err)}
        for ph in Phase:
            sel = phase == int(ph)
            out[f"pitch_rms_{ph.name.lower()}_deg"] = _rms_deg(err[sel]) if sel.any() else math.nan
        cmd = self["delta_cmd"]
        dive, climb = phase == int(Phase.DIVE), phase == int(Phase.CLIMB)
        out["elevator_sign_violation"] = float(max(0.0, np.max(-cmd[dive], initial=0.0), np.max(cmd[climb], initial=0.0)))
        max_angle = float(m.input_bounds[1][0])
        rate = float(m.params.elevator.max_rate)
        out["elevator_angle_violation"] = float(max(np.max(np.abs(cmd)) - max_angle,
                                                    np.max(np.abs(self["delta"])) - max_angle, 0.0))
        switch = np.r_[False, phase[1:] != phase[:-1]]
        moves = np.abs(np.diff(cmd))[~switch[1:]]
        out["elevator_cmd_rate_violation"] = float(max(np.max(moves, initial=0.0) / Ts - rate, 0.0))
        out["elevator_rate_violation"] = float(max(np.max(np.abs(np.diff(self["delta"])), initial=0.0) / Ts - rate, 0.0))
        vmax = float(m.input_bounds[1][1])
        out["piston_speed_violation"] = float(max(np.max(np.abs(self["piston_speed_cmd"])) - vmax, 0.0))
        lo, hi = m.actuator_state_bounds["d_p"]
        dp = self["d_p"]
        out["piston_stroke_violation"] = float(max(np.max(dp) - hi, lo - np.min(dp), 0.0))
        top, bottom = self.depth_envelope
        z = self["z"]
        out["depth_envelope_violation"] = float(max(np.max(z) - bottom, top - np.min(z), 0.0))
        out["depth_max"] = float(np.max(z))
        out["depth_min"] = float(np.min(z))
        if "status" in self.log:
            st = self.log["solve_time"]
            out["solver_failures"] = int(np.count_nonzero(self.log["fallback"] > 0))
            out["solve_time_median_ms"] = float(np.median(st) * 1e3)
            out["solve_time_p95_ms"] = float(np.percentile(st, 95) * 1e3)
            out["solve_time_max_ms"] = float(np.max(st) * 1e3)
            out["iterations_median"] = float(np.median(self.log["iterations"]))
            out["slack_pitch_max"] = float(np.max(self.log["slack_pitch"]))
            out["slack_depth_max"] = float(np.max(self.log["slack_depth"]))
        out.update(self.glide_figures())
        out["wall_time_s"] = self.wall_time
        return out

    def glide_figures(self) -> dict[str, float]:
        """Mean glide angle, speed and depth rate over the steady part of each phase (40 % to 85 %
        of every phase segment: after the turn's transient, before the next turn begins),
        as in the source paper's figs 13-15."""
        phase = self.log["phase"].astype(int)
        zeta, V, zdot = self["zeta"], self["V"], self["z_dot"]
        out = {}
        for ph in Phase:
            keep = np.zeros(phase.size, dtype=bool)
            edges = np.flatnonzero(np.diff(np.r_[-1, phase, -1]) != 0)
            for a, b in zip(edges[:-1], edges[1:]):
                if phase[a] == int(ph):
                    keep[a + int(0.4 * (b - a)):a + int(0.85 * (b - a))] = True
            name = ph.name.lower()
            if keep.any():
                out[f"glide_angle_{name}_deg"] = float(np.degrees(np.mean(np.abs(zeta[keep]))))
                out[f"speed_{name}"] = float(np.mean(V[keep]))
                out[f"depth_rate_{name}"] = float(np.mean(zdot[keep]))
        return out


def _rms_deg(e: np.ndarray) -> float:
    return float(np.degrees(np.sqrt(np.mean(e ** 2)))) if e.size else math.nan


def run_mission(controller, *, plant_params: Optional[np.ndarray] = None,
                disturbance: Optional[Callable[[float], np.ndarray]] = None, noise: bool = True,
                seed: int = 0, x0: Optional[np.ndarray] = None, t_end: Optional[float] = None,
                stop_when_done: bool = True, rk4_step: Optional[float] = None,
                progress: Optional[Callable[[float], None]] = None) -> MissionResult:
    """Run a controller over its mission against the nonlinear plant.

    Parameters
    ----------
    controller
        An object with ``model``, ``mission``, ``settings``, ``sample_time``, ``reset()``,
        ``step(t, y) -> u``, ``done`` and ``log()`` (:class:`controller.mpc.MpcController`, the
        baselines of :mod:`controller.baselines`).
    plant_params : numpy.ndarray, shape (n_params,), optional
        Plant parameter vector (defaults to the controller model's ``p0``).
    disturbance : callable, optional
        ``p(t) -> (n_params,)``: a time-varying plant parameter vector; overrides ``plant_params``.
    noise : bool
        Add Gaussian measurement noise with the estimator's standard deviations.
    seed : int
        Seed of the noise generator (the same seed gives the same noise for every controller).
    x0 : numpy.ndarray, shape (nx,), optional
        Initial plant state; defaults to the mission's.
    t_end : float, optional
        Stop at this time (s); defaults to the mission's ``max_duration``.
    stop_when_done : bool
        End when the mission's last climb has turned.
    rk4_step : float, optional
        Integrate the plant with fixed-step RK4 of this step (s), which must divide the sample time,
        instead of CVODES: the integrator of a Co-Simulation FMU built with that step, so that a
        comparison with it isolates the FMU from integration error.
    progress : callable, optional
        Called with the fraction of ``t_end`` done.

    Returns
    -------
    MissionResult
    """
    model: GliderModel = controller.model
    Ts = float(controller.sample_time)
    mission = controller.mission
    t_stop = float(mission.settings.max_duration if t_end is None else t_end)
    if not (math.isfinite(t_stop) and t_stop > 0):
        raise ParameterError(f"The 't_end' argument must be a positive number of seconds. Got {t_end!r} instead.")
    pv = model.p0 if plant_params is None else np.asarray(plant_params, dtype=float).ravel()
    if pv.size != model.n_params:
        raise ParameterError(f"plant_params must have {model.n_params} entries. Got {pv.size} instead.")
    if rk4_step is None:
        F = step_function(model, Ts)
    else:
        substeps = round(Ts / rk4_step) if rk4_step > 0 else 0
        if substeps < 1 or abs(substeps * rk4_step - Ts) > 1e-9 * Ts:
            raise ParameterError(f"The 'rk4_step' argument must divide the sample time {Ts!r} s. "
                                 f"Got {rk4_step!r} instead.")
        F = step_function(model, Ts, method="rk4", substeps=substeps)
    controller.reset()
    x = mission.initial_state() if x0 is None else np.asarray(x0, dtype=float).copy()
    e = controller.settings.estimator
    std = np.array([e.std_z, e.std_theta, e.std_q, e.std_d_p, e.std_delta]) if noise else np.zeros(5)
    rng = np.random.default_rng(seed)
    meas_idx = [model.output_index(n) for n in MEASURED_OUTPUTS]
    n_max = int(math.floor(t_stop / Ts + 1e-9))
    T, X, U, Y = [], [], [], []
    u = np.zeros(model.nu)
    start = time.perf_counter()
    completed = False
    for k in range(n_max):
        t = k * Ts
        y = model.output(x, u)
        u = np.asarray(controller.step(t, y[meas_idx] + std * rng.standard_normal(5)), dtype=float)
        T.append(t)
        X.append(x)
        U.append(u)
        Y.append(y)
        p = disturbance(t) if disturbance is not None else pv
        try:
            x = np.asarray(F(x, u, p)).ravel()
        except RuntimeError as exc:
            raise SolverError(f"plant integration failed at t = {t:g} s: {exc}") from None
        if progress is not None and k % 20 == 0:
            progress(t / t_stop)
        if stop_when_done and controller.done:
            completed = True
            break
    if progress is not None:
        progress(1.0)
    wall = time.perf_counter() - start
    log = controller.log()
    return MissionResult(name=getattr(controller, "name", type(controller).__name__), model=model,
                         t=np.array(T), x=np.array(X), u=np.array(U), y=np.array(Y), log=log, sample_time=Ts,
                         depth_envelope=mission.depth_envelope, wall_time=wall, completed=completed)
