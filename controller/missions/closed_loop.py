"""Closed-loop missions: the one master loop that runs a controller against any sampled plant.

:func:`run_mission` drives a controller against a :class:`plant.simulate.Plant` (the nonlinear
CasADi model, :class:`plant.simulate.CasadiPlant`, by default; the exported FMU through FMPy,
:class:`fmu.cosim.FmuPlant`): every ``controller.sample_time`` seconds it reads the plant's
measured outputs, adds measurement noise, calls ``controller.step(t, y)``, and advances the plant
one sample with the input held. The plant may use other parameters than the controller's model
(an unmodelled disturbance), also varying in time.

The command's timing follows the controller's declared ``command_delay``
(:data:`controller.settings.COMPUTATIONAL_DELAYS`): with 0 the command of ``step(t_k, y_k)`` acts over
``[t_k, t_{k+1})``; with 1 over ``[t_{k+1}, t_{k+2})``, the previous one acting until then (at first the
controller's ``initial_command``), as a fixed-step Jacobi master at a communication step of one sample time
exchanges it. ``command_delay=1`` also delays a controller that declares none (a master that delays a design
made without the delay); a delaying controller in a loop without the delay is refused.

It returns a :class:`controller.missions.result.MissionResult` (the true states, inputs, outputs and
the controller's log); :func:`compare` gives the largest differences of two runs. Both are
available from this module too.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from controller.missions.result import (
    LIMIT_TOL,
    STATUS_COMPLETED,
    STATUS_PLANT_FAILURE,
    STATUS_TIME_LIMIT,
    MissionResult,
    compare,
    rms,
)
from controller.settings import MAX_MISSION_STEPS
from plant import interrupts
from plant.errors import ParameterError, PlantStepError
from plant.model import GliderModel
from plant.simulate import CasadiPlant, Plant

__all__ = ["LIMIT_TOL", "MAX_STEPS", "STATUS_COMPLETED", "STATUS_PLANT_FAILURE", "STATUS_TIME_LIMIT",
           "MissionResult", "compare", "rms", "run_mission"]

MAX_STEPS = MAX_MISSION_STEPS
"""Most steps of one run (a 5.8-day mission at 0.5 s): the limit the settings and plans are checked against."""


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


def _command_delay(controller: Any, command_delay: int | None) -> int:
    """The loop's delay in samples: the controller's declaration, or the argument where it is compatible."""
    declared = getattr(controller, "command_delay", 0)
    if isinstance(declared, bool) or declared not in (0, 1):
        raise ParameterError(f"The controller's 'command_delay' must be 0 or 1 samples. Got {declared!r} instead.")
    if command_delay is None:
        return int(declared)
    if isinstance(command_delay, bool) or command_delay not in (0, 1):
        raise ParameterError(f"The 'command_delay' argument must be 0, 1 or None (the controller's). "
                             f"Got {command_delay!r} instead.")
    if declared and not command_delay:
        raise ParameterError("The 'command_delay' argument must be 1 or None for a controller that declares a "
                             "one-sample delay ('mpc.computational_delay' = \"one_step\"): it computes each "
                             "command for the next sample. Got 0 instead.")
    return int(command_delay)


def _initial_command(controller: Any, nu: int) -> np.ndarray:
    """What acts over the first sample of a delaying loop: the controller's ``initial_command``."""
    if not hasattr(controller, "initial_command"):
        raise ParameterError("a loop that delays the command needs the controller's 'initial_command' (the "
                             "inputs that act before its first command does)")
    u0 = np.asarray(controller.initial_command, dtype=float).ravel()
    if u0.size != nu or not np.isfinite(u0).all():
        raise ParameterError(f"the controller's 'initial_command' must have {nu} finite inputs. "
                             f"Got {u0.tolist()} instead.")
    return u0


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
                command_delay: int | None = None, progress: Callable[[float], None] | None = None,
                ) -> MissionResult:
    """Run a controller over its mission against a sampled plant: the one closed-loop master.

    Parameters
    ----------
    controller
        An object with ``sample_time`` and ``step(t, y) -> u`` (``u`` over the plant's inputs), and
        optionally ``reset()``, ``done``, ``log()``, ``log_columns``, ``measured``, ``noise_std``,
        ``model`` and ``mission`` (:class:`controller.mpc.controller.MpcController`, the baselines of
        :mod:`controller.baselines`; see :mod:`controller.modes.interface`).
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
    command_delay : {None, 0, 1}
        Samples before a command acts (see the module's description): None follows the controller's
        ``command_delay`` (0 when it declares none); 1 delays any controller's command; 0 is refused for a
        controller that declares 1.
    progress : callable, optional
        Called with the fraction of ``t_end`` done.

    Returns
    -------
    MissionResult
        Its ``u`` holds the inputs that acted over each sample; the controller's log, the commands it computed.

    Raises
    ------
    ParameterError
        For a bad argument, a plant that lacks a measured output, or a controller output of the
        wrong size.

    A plant that fails to advance (an integrator failure, an FMU error) ends the run: the result holds
    the run so far and says so in its ``status``. A signal recorded by :func:`plant.interrupts.stop_signals`
    (Ctrl-C, SIGTERM) stops the run with :class:`plant.interrupts.Interrupted`, wherever it landed.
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
    delay = _command_delay(controller, command_delay)
    if x0 is None and mission is not None:
        x0 = mission.initial_state()
    if hasattr(controller, "reset"):
        controller.reset()
    values = plant.reset(x0, Ts)
    meas_pos = values.positions(names)
    state_pos = values.positions([s.name for s in plant.states])
    output_pos = values.positions([s.name for s in plant.outputs])
    nu = len(plant.inputs)
    pending = _initial_command(controller, nu) if delay else None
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
        if pending is not None:  # the command of the previous step acts now; this one from the next sample
            u, pending = pending, u
        T.append(t)
        X.append(v[state_pos])
        U.append(u)
        Y.append(v[output_pos])
        try:
            values = plant.advance(u)
        except PlantStepError as exc:
            interrupts.check()  # a plant stopped by Ctrl-C or SIGTERM is no plant failure
            status = f"{STATUS_PLANT_FAILURE} at t = {t:g} s: {exc}"
            break
        # an interruption a library took as its own failure (a trim, a solve) within the step stops the run
        interrupts.check()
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
