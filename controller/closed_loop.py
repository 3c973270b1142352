"""Closed-loop missions: the one master loop that runs a controller against any sampled plant.

:func:`run_mission` drives a controller against a :class:`plant.simulate.Plant` (the nonlinear
CasADi model, :class:`plant.simulate.CasadiPlant`, by default; the exported FMU through FMPy,
:class:`fmu.cosim.FmuPlant`): every ``controller.sample_time`` seconds it reads the plant's
measured outputs, adds measurement noise, calls ``controller.step(t, y)``, and advances the plant
one sample with the input held. The plant may use other parameters than the controller's model
(an unmodelled disturbance), also varying in time.

:class:`MissionResult` holds the true states, inputs, outputs and the controller's own log; it
writes CSV and computes the summary numbers (:meth:`MissionResult.summary`). :func:`compare`
gives the largest differences of two runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from controller.mission import STATUS_COMPLETED as MISSION_COMPLETED
from controller.mission import Phase
from plant.errors import FMUError, ParameterError, SolverError
from plant.model import GliderModel, Signal, SignalNames
from plant.simulate import (
    CasadiPlant,
    FittedRangeExcursion,
    Plant,
    fitted_range_excursion,
    signal_columns,
    signal_history,
    unknown_signal,
)
from plant.tables import write_columns_csv

LIMIT_TOL = 1e-9
"""Tolerance of the limit checks in :meth:`MissionResult.summary` (SI units)."""

MAX_STEPS = 1_000_000
"""Most steps of one run (a 5.8-day mission at 0.5 s)."""

STATUS_COMPLETED = MISSION_COMPLETED
"""The controller's mission ended within the run, as planned."""
STATUS_TIME_LIMIT = "time limit"
"""The run reached its end time first."""
STATUS_PLANT_FAILURE = "plant failure"
"""Start of the status of a run the plant could not advance."""


@dataclass
class MissionResult(SignalNames):
    """One closed-loop mission.

    Attributes
    ----------
    name : str
        Controller name.
    model : GliderModel or None
        The controller's model: its actuator limits are what :meth:`summary` checks.
    states, inputs, outputs : tuple of Signal
        The plant's signals (names, units), the columns of ``x``, ``u`` and ``y``.
    t : numpy.ndarray
        Sample times (s), shape (n,).
    x : numpy.ndarray
        True plant states at the samples, shape (n, nx).
    u : numpy.ndarray
        Inputs applied from ``t[k]`` to ``t[k] + Ts``, shape (n, nu).
    y : numpy.ndarray
        True plant outputs at the samples, shape (n, ny).
    log : dict of numpy.ndarray
        The controller's per-step log (each shape (n,)); ``log_units`` gives their units.
    sample_time, wall_time : float
        Sample time and wall time of the run (s).
    depth_envelope : tuple of float or None
        ``(top, bottom)`` of the mission's depth envelope (m).
    completed : bool
        True if the controller's mission ended within the run.
    status : str
        How the run ended: :data:`STATUS_COMPLETED`, :data:`STATUS_TIME_LIMIT`, or
        ``"plant failure at t = ... s: ..."`` (the plant could not be advanced; the log holds the run so far).
    """

    name: str
    model: GliderModel | None
    states: tuple[Signal, ...]
    inputs: tuple[Signal, ...]
    outputs: tuple[Signal, ...]
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    log: dict[str, np.ndarray]
    log_units: dict[str, str]
    sample_time: float
    depth_envelope: tuple[float, float] | None
    wall_time: float
    completed: bool
    status: str = ""
    meta: dict = field(default_factory=dict)

    @property
    def failed(self) -> bool:
        """True if the run ended because the plant failed."""
        return self.status.startswith(STATUS_PLANT_FAILURE)

    def __getitem__(self, name: str) -> np.ndarray:
        """A plant state, input or output, or a controller-log column, by name; shape (n,)."""
        found = signal_history(self, self.t, self.x, self.u, self.y, name)
        if found is not None:
            return found
        if name in self.log:
            return self.log[name]
        raise unknown_signal(self, name, tuple(self.log))

    def columns(self) -> list[tuple[str, str]]:
        """``(name, unit)`` of every CSV column."""
        cols = signal_columns(self)
        taken = {n for n, _ in cols}
        cols += [(n, self.log_units.get(n, "-")) for n in self.log if n not in taken]
        return cols

    def to_csv(self, path: str | Path) -> Path:
        """Write every state, input, output and controller-log column per step (SI units)."""
        return write_columns_csv(path, self.columns(), self.__getitem__)

    # ------------------------------------------------------------ numbers
    def fitted_range(self) -> FittedRangeExcursion:
        """Time spent, and the largest |alpha| and extreme speeds reached, outside the range the controller
        model's hydrodynamic coefficients were fitted over (:mod:`plant.simulate.excursion`)."""
        if self.model is None:
            raise ParameterError("the fitted range is the controller model's: this run has no model")
        return fitted_range_excursion(self.model.params, self.t, self["alpha"], self["V"], self.sample_time)

    def pitch_error(self) -> np.ndarray:
        """True pitch minus the phase's reference (rad), shape (n,)."""
        return self["theta"] - self.log["theta_ref"]

    def summary(self) -> dict[str, float]:
        """Pitch RMS error per phase and overall, limit and envelope violations, solver numbers.

        Violations are how far a signal went past its limit (0 when within); the elevator command
        sign is checked against the phase's sign bound at every sample.
        """
        if self.model is None or self.depth_envelope is None or "phase" not in self.log:
            raise ParameterError("the summary needs a mission controller's run (its model, depth envelope and "
                                 "phase log)")
        m = self.model
        Ts = self.sample_time
        err = self.pitch_error()
        phase = self.log["phase"].astype(int)
        out: dict[str, float] = {"duration": float(self.t[-1] - self.t[0] + Ts), "steps": int(self.t.size),
                                 "pitch_rms_deg": _rms_deg(err)}
        if "dropouts" in self.log:
            out["dropouts"] = int(np.sum(self.log["dropouts"]))
        for ph in Phase:
            sel = phase == int(ph)
            out[f"pitch_rms_{ph.name.lower()}_deg"] = _rms_deg(err[sel]) if sel.any() else math.nan
        cmd = self["delta_cmd"]
        dive, climb = phase == int(Phase.DIVE), phase == int(Phase.CLIMB)
        out["elevator_sign_violation"] = float(max(0.0, np.max(-cmd[dive], initial=0.0),
                                                   np.max(cmd[climb], initial=0.0)))
        elevator = m.actuator("delta_cmd")
        max_angle = elevator.high
        rate = float(elevator.rate_limit or math.inf)
        out["elevator_angle_violation"] = float(max(np.max(np.abs(cmd)) - max_angle,
                                                    np.max(np.abs(self["delta"])) - max_angle, 0.0))
        switch = np.r_[False, phase[1:] != phase[:-1]]
        moves = np.abs(np.diff(cmd))[~switch[1:]]
        out["elevator_cmd_rate_violation"] = float(max(np.max(moves, initial=0.0) / Ts - rate, 0.0))
        out["elevator_rate_violation"] = float(max(np.max(np.abs(np.diff(self["delta"])), initial=0.0) / Ts
                                                   - rate, 0.0))
        piston = m.actuator("piston_speed_cmd")
        out["piston_speed_violation"] = float(max(np.max(np.abs(self["piston_speed_cmd"])) - piston.high, 0.0))
        lo, hi = piston.travel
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
        fitted = self.fitted_range()
        out["fit_range_time_s"] = fitted.time_outside
        out["fit_range_alpha_max_deg"] = math.degrees(fitted.alpha_max)
        out["fit_range_speed_min"] = fitted.speed_min
        out["fit_range_speed_max"] = fitted.speed_max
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
            for a, b in pairwise(edges):
                if phase[a] == int(ph):
                    keep[a + int(0.4 * (b - a)):a + int(0.85 * (b - a))] = True
            name = ph.name.lower()
            if keep.any():
                out[f"glide_angle_{name}_deg"] = float(np.degrees(np.mean(np.abs(zeta[keep]))))
                out[f"speed_{name}"] = float(np.mean(V[keep]))
                out[f"depth_rate_{name}"] = float(np.mean(zdot[keep]))
        return out


def rms(e: np.ndarray) -> float:
    """Root mean square of the finite entries of ``e`` (an error is NaN where there is no reference,
    e.g. the pitch in a hover), NaN if there are none."""
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e ** 2))) if e.size else math.nan


def _rms_deg(e: np.ndarray) -> float:
    """:func:`rms` of errors in rad, in deg."""
    return float(np.degrees(rms(e)))


def _sample_time(controller: Any) -> float:
    Ts = getattr(controller, "sample_time", None)
    if isinstance(Ts, bool) or not isinstance(Ts, (int, float)) or not (math.isfinite(Ts) and Ts > 0):
        raise ParameterError(f"The controller's 'sample_time' must be a positive number of seconds. "
                             f"Got {Ts!r} instead.")
    return float(Ts)


def _measured(controller: Any, measured: Sequence[str] | None) -> tuple[str, ...]:
    if measured is not None:
        return tuple(measured)
    names = getattr(controller, "measured", None)
    if names is None:
        raise ParameterError("run_mission needs the measured outputs: the controller has no 'measured' "
                             "names; pass measured=(...)")
    return tuple(names)


def _noise(controller: Any, measured: tuple[str, ...], noise: bool,
           noise_std: Sequence[float] | None) -> np.ndarray:
    if not noise:
        return np.zeros(len(measured))
    given = noise_std if noise_std is not None else getattr(controller, "noise_std", None)
    std = np.zeros(len(measured)) if given is None else np.asarray(given, dtype=float).ravel()
    if std.size != len(measured) or not np.all(np.isfinite(std)) or np.any(std < 0):
        raise ParameterError(f"noise_std must have {len(measured)} finite non-negative entries "
                             f"({', '.join(measured)}). Got {std.tolist()} instead.")
    return std


def _default_plant(model: GliderModel | None, plant_params: np.ndarray | None,
                   disturbance: Callable[[float], np.ndarray] | None, rk4_step: float | None) -> CasadiPlant:
    if model is None:
        raise ParameterError("run_mission needs a plant: the controller has no 'model' to simulate; pass plant=...")
    pv = None if plant_params is None else np.asarray(plant_params, dtype=float).ravel()
    if pv is not None and pv.size != model.n_params:
        raise ParameterError(f"plant_params must have {model.n_params} entries. Got {pv.size} instead.")
    return CasadiPlant(model, method="cvodes" if rk4_step is None else "rk4", rk4_step=rk4_step, params=pv,
                       disturbance=disturbance)


def _check_plant(plant: Plant, model: GliderModel | None, measured: tuple[str, ...]) -> None:
    outputs = {s.name for s in plant.outputs} | {s.name for s in plant.states}
    missing = [n for n in measured if n not in outputs]
    if missing:
        raise ParameterError(f"the plant has no output '{missing[0]}' to measure; it has: "
                             f"{', '.join(s.name for s in plant.outputs)}")
    if model is not None:
        names = tuple(s.name for s in plant.inputs)
        if names != model.input_names:
            raise ParameterError(f"the plant's inputs ({', '.join(names)}) are not the controller model's "
                                 f"({', '.join(model.input_names)})")


def run_mission(controller: Any, plant: Plant | None = None, *, plant_params: np.ndarray | None = None,
                disturbance: Callable[[float], np.ndarray] | None = None, rk4_step: float | None = None,
                noise: bool = True, noise_std: Sequence[float] | None = None,
                measured: Sequence[str] | None = None, dropout: float = 0.0, seed: int = 0,
                x0: np.ndarray | None = None, t_end: float | None = None, stop_when_done: bool = True,
                progress: Callable[[float], None] | None = None) -> MissionResult:
    """Run a controller over its mission against a sampled plant: the one closed-loop master.

    Parameters
    ----------
    controller
        An object with ``sample_time`` and ``step(t, y) -> u`` (``u`` over the plant's inputs), and
        optionally ``reset()``, ``done``, ``log()``, ``log_columns``, ``measured``, ``noise_std``,
        ``model`` and ``mission`` (:class:`controller.mpc.MpcController`, the baselines of
        :mod:`controller.baselines`; see :mod:`controller.base`).
    plant : Plant, optional
        The plant (:class:`plant.simulate.CasadiPlant`, :class:`fmu.cosim.FmuPlant`). Default: the
        controller model on CVODES (or on RK4 of ``rk4_step``) with ``plant_params`` or ``disturbance``.
    plant_params : numpy.ndarray, shape (n_params,), optional
        Parameter vector of the default plant (defaults to the controller model's ``p0``).
    disturbance : callable, optional
        ``p(t) -> (n_params,)``: a time-varying parameter vector of the default plant.
    rk4_step : float, optional
        Integrate the default plant with fixed-step RK4 of this step (s), which must divide the
        sample time, instead of CVODES: the integrator of a Co-Simulation FMU built with that step,
        so that a comparison with it isolates the FMU from integration error.
    noise : bool
        Add Gaussian measurement noise (standard deviations ``noise_std``, default the controller's).
    noise_std : array_like, optional
        Noise standard deviation of each measured output.
    measured : sequence of str, optional
        Outputs passed to ``controller.step``, in this order (default ``controller.measured``).
    dropout : float
        Probability in [0, 1) that a measured value is missing (NaN, a sensor dropout) at a step,
        independently per signal and step (drawn from its own generator seeded by ``seed``).
    seed : int
        Seed of the noise generator (the same seed gives the same noise for every controller and plant).
    x0 : numpy.ndarray, shape (nx,), optional
        Initial plant state; defaults to the mission's (or the plant's own start).
    t_end : float, optional
        Stop at this time (s); defaults to the mission's ``max_duration``.
    stop_when_done : bool
        End when ``controller.done`` becomes true.
    progress : callable, optional
        Called with the fraction of ``t_end`` done.

    Returns
    -------
    MissionResult

    Raises
    ------
    ParameterError
        For a bad argument, a plant that lacks a measured output, or a controller output of the
        wrong size.

    A plant that fails to advance (an integrator failure, an FMU error) ends the run: the result holds
    the run so far and says so in its ``status``.
    """
    Ts = _sample_time(controller)
    model: GliderModel | None = getattr(controller, "model", None)
    mission = getattr(controller, "mission", None)
    t_stop = t_end if t_end is not None else (mission.max_duration if mission is not None else None)
    if isinstance(t_stop, bool) or not isinstance(t_stop, (int, float)) or not (math.isfinite(t_stop)
                                                                             and t_stop >= Ts):
        raise ParameterError(f"The 't_end' argument must be at least one sample time ({Ts:g} s). "
                             f"Got {t_end!r} instead.")
    names = _measured(controller, measured)
    std = _noise(controller, names, noise, noise_std)
    if isinstance(dropout, bool) or not isinstance(dropout, (int, float)) or not 0.0 <= dropout < 1.0:
        raise ParameterError(f"The 'dropout' argument must be a probability in [0, 1). Got {dropout!r} instead.")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"The 'seed' argument must be a non-negative integer. Got {seed!r} instead.")
    if plant is None:
        plant = _default_plant(model, plant_params, disturbance, rk4_step)
    elif plant_params is not None or disturbance is not None or rk4_step is not None:
        raise ParameterError("plant_params, disturbance and rk4_step configure the default CasADi plant; "
                             "with plant=... give them to the plant instead")
    _check_plant(plant, model, names)
    if x0 is None and mission is not None:
        x0 = mission.initial_state()
    if hasattr(controller, "reset"):
        controller.reset()
    values = plant.reset(x0, Ts)
    meas_pos = values.positions(names)
    state_pos = values.positions([s.name for s in plant.states])
    output_pos = values.positions([s.name for s in plant.outputs])
    nu = len(plant.inputs)
    rng = np.random.default_rng(seed)
    lost = np.random.default_rng([seed, 1]) if dropout > 0 else None
    n_max = math.floor(t_stop / Ts + 1e-9)
    if n_max > MAX_STEPS:
        raise ParameterError(f"a run of {t_stop:g} s at a sample time of {Ts:g} s has {n_max} steps; at most "
                             f"{MAX_STEPS} are allowed")
    T, X, U, Y = [], [], [], []
    start = time.perf_counter()
    status = STATUS_TIME_LIMIT
    for k in range(n_max):
        t = k * Ts
        v = values.array
        y = v[meas_pos] + std * rng.standard_normal(len(names))
        if lost is not None:
            y[lost.random(len(names)) < dropout] = math.nan
        u = np.asarray(controller.step(t, y), dtype=float).ravel()
        if u.size != nu or not np.isfinite(u).all():
            raise ParameterError(f"controller.step must return {nu} finite inputs "
                                 f"({', '.join(s.name for s in plant.inputs)}). "
                                 f"Got {u.tolist()} at t = {t:g} s instead.")
        T.append(t)
        X.append(v[state_pos])
        U.append(u)
        Y.append(v[output_pos])
        try:
            values = plant.advance(u)
        except (SolverError, FMUError) as exc:
            status = f"{STATUS_PLANT_FAILURE} at t = {t:g} s: {exc}"
            break
        if progress is not None and k % 20 == 0:
            progress(t / t_stop)
        if stop_when_done and getattr(controller, "done", False):
            status = getattr(controller, "status", "") or STATUS_COMPLETED
            break
    if progress is not None:
        progress(1.0)
    wall = time.perf_counter() - start
    log = dict(controller.log()) if hasattr(controller, "log") else {}
    return MissionResult(name=getattr(controller, "name", type(controller).__name__), model=model,
                         states=tuple(plant.states), inputs=tuple(plant.inputs), outputs=tuple(plant.outputs),
                         t=np.array(T), x=np.array(X).reshape(-1, len(plant.states)), u=np.array(U).reshape(-1, nu),
                         y=np.array(Y).reshape(-1, len(plant.outputs)), log=log,
                         log_units=dict(getattr(controller, "log_columns", ())), sample_time=Ts,
                         depth_envelope=getattr(mission, "depth_envelope", None), wall_time=wall,
                         completed=status == STATUS_COMPLETED, status=status)


def compare(result: MissionResult, reference: MissionResult, names: Sequence[str]) -> dict[str, float]:
    """Largest difference of each named signal between two runs on their common samples.

    Returns
    -------
    dict
        ``{name: max |difference|}`` (SI units) over the first ``min(len)`` samples, plus
        ``{name + "_rel": difference / range of the reference}``.

    Raises
    ------
    ParameterError
        If the runs do not share their sample times.
    """
    n = min(result.t.size, reference.t.size)
    if n == 0 or not np.allclose(result.t[:n], reference.t[:n], rtol=0, atol=1e-9):
        raise ParameterError("the runs must share their sample times to be compared")
    out: dict[str, float] = {}
    for name in names:
        a, b = result[name][:n], reference[name][:n]
        diff = float(np.max(np.abs(a - b)))
        span = float(np.ptp(b)) or 1.0
        out[name] = diff
        out[f"{name}_rel"] = diff / span
    return out
