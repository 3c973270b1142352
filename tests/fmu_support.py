"""Helpers of the FMU tests: FMU variants built once per session, reference runs, FMPy low-level calls.

Every FMU variant is built at most once per test session (:func:`fmu_variant` and
:func:`controller_fmu_variant` cache by variant in the session's temporary folder), whichever test asks
first; tests reach them through the ``built_fmu`` and ``built_controller_fmu`` fixtures of ``conftest.py``.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Model, FMU3Slave

from fmu.export import DEFAULT_STEP_SIZE, build_fmu, steady_dive_start
from plant import GliderModel
from plant.simulate import simulate, step_function

DT = 0.5
"""Communication step / sample time of the reference runs (s)."""

T_OPEN_LOOP = 300.0
"""Length of the open-loop runs (s): a dive, a climb and a shallower dive of 100 s each."""

_BUILT: dict[tuple, Path] = {}


def fmu_variant(factory: pytest.TempPathFactory, model: GliderModel, fmi_version: int, interface: str = "both",
                step_size: float = DEFAULT_STEP_SIZE) -> Path:
    """The FMU of a model and variant, built on first use in this session (``factory``: the session's)."""
    key = (model.params, model.hydrodynamics, fmi_version, interface, step_size)
    if key not in _BUILT:
        folder = factory.mktemp(f"fmu_{model.params.name}_{fmi_version}_{interface}")
        _BUILT[key] = build_fmu(model, folder / f"{model.params.name}.fmu", fmi_version=fmi_version,
                                interface=interface, step_size=step_size)
    return _BUILT[key]


def core_fmu_settings(**mpc: Any):
    """The controller FMU tests' settings: the C core's (``controller/mpc/export/core.toml``) with the one-step
    computational delay a fixed-step master needs, over a 2-cycle sawtooth; ``mpc``: further MPC settings."""
    from importlib import resources

    from controller.settings import load_settings

    path = str(resources.files("controller.mpc.export").joinpath("core.toml"))
    return load_settings(path, mpc={"computational_delay": "one_step", **mpc}, mission={"cycles": 2})


_BUILT_CONTROLLERS: dict[tuple, Path] = {}


def controller_fmu_variant(factory: pytest.TempPathFactory, model: GliderModel, fmi_version: int,
                           settings: Any = None) -> Path:
    """The controller FMU of a model, FMI version and settings (default :func:`core_fmu_settings`), built on
    first use in this session (``factory``: the session's)."""
    from fmu.controller.build import build_controller_fmu

    settings = core_fmu_settings() if settings is None else settings
    key = (model.params, fmi_version, repr(settings))  # the settings' dataclass repr holds every value
    if key not in _BUILT_CONTROLLERS:
        folder = factory.mktemp(f"mpc_fmu{fmi_version}")
        _BUILT_CONTROLLERS[key] = build_controller_fmu(model, folder / "mpc.fmu", settings=settings,
                                                       fmi_version=fmi_version)
    return _BUILT_CONTROLLERS[key]


PHASE_STARTS = (0.0, 100.0, 200.0)
"""Start times (s) of the three phases of :func:`piecewise_inputs`."""

PHASE_COMMANDS: dict[str, tuple[tuple[str, float], ...]] = {
    "delta_cmd": (("high", 0.5), ("low", 0.7), ("high", 0.25)),
    "piston_speed_cmd": (("high", 1.0), ("low", 1.0), ("high", 0.5)),
    "thrust_cmd": (("low", 1.0), ("high", 1.0), ("high", 0.3)),
}
"""Command of each input in each phase: a fraction of its upper or lower limit (``model.input_bounds``).
The thrusters are off in the dive, at full thrust in the climb and at 30 % in the last dive."""


def piecewise_inputs(model: GliderModel, t: np.ndarray) -> np.ndarray:
    """Input of each interval ``[t_k, t_k+1)``, shape (n - 1, nu): dive, climb, then a shallower dive.

    Each phase saturates the elevator rate and runs the piston, so the actuator limits (fmin/fmax) act;
    the thrust steps between its limits. Every input of the model must have a row in :data:`PHASE_COMMANDS`.
    """
    lo, hi = model.input_bounds
    missing = [n for n in model.input_names if n not in PHASE_COMMANDS]
    if missing:
        raise KeyError(f"no open-loop command for the input(s) {', '.join(missing)}")
    phase_values = np.array([[frac * (hi[j] if side == "high" else lo[j]) for side, frac in PHASE_COMMANDS[name]]
                             for j, name in enumerate(model.input_names)]).T  # (phases, nu)
    phase = np.searchsorted(PHASE_STARTS, t[:-1], side="right") - 1
    return phase_values[phase]


def fmpy_input(model: GliderModel, t: np.ndarray, U: np.ndarray) -> np.ndarray:
    """FMPy's structured input array holding ``U`` constant over each interval (repeated time at a change)."""
    rows = [(t[0], *U[0])]
    for k in range(1, U.shape[0]):
        if np.any(U[k] != U[k - 1]):
            rows.append((t[k], *U[k - 1]))
        rows.append((t[k], *U[k]))
    rows.append((t[-1], *U[-1]))
    dtype = [("time", float)] + [(n, float) for n in model.input_names]
    return np.array(rows, dtype=dtype)


def held_outputs(model: GliderModel, X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """Outputs (n, ny) at states ``X`` (n, nx) as a Co-Simulation master reads them at each communication
    point, right after the step that ends there and before it sets the next input: ``h(x_k, u_{k-1})``
    (``h(x_0, u_0)`` at the start), ``U`` of shape (n - 1, nu).

    An output with direct feed-through of an input (the buoyancy engine's power depends on the piston
    speed command) takes the value of the input held over the step that ends at ``t_k``.
    """
    held = np.vstack([U[0], U])
    return np.asarray(model.h.map(X.shape[0])(X.T, held.T, model.p0)).T


def reference_rk4(model: GliderModel, x0: np.ndarray, U: np.ndarray, dt: float = DT,
                  step_size: float = DEFAULT_STEP_SIZE) -> tuple[np.ndarray, np.ndarray]:
    """CasADi fixed-step RK4 run (the CS FMU's method): states (n, nx) and outputs (n, ny) as a
    Co-Simulation master reads them (:func:`held_outputs`)."""
    F = step_function(model, dt, method="rk4", substeps=round(dt / step_size))
    X = [np.asarray(x0, dtype=float)]
    for u in U:
        X.append(np.asarray(F(X[-1], u, model.p0)).ravel())
    X = np.array(X)
    return X, held_outputs(model, X, U)


def reference_cvodes(model: GliderModel, x0: np.ndarray, t: np.ndarray,
                     U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CasADi CVODES run at tight tolerances: outputs (n, ny) twice, with the input applied from each sample
    on (``h(x_k, u_k)``, as a Model-Exchange master reads them after an input change) and as a
    Co-Simulation master reads them (:func:`held_outputs`)."""
    res = simulate(model, x0, t, U, rtol=1e-11, atol=1e-12, stop_at_surface=False)
    return res.y, held_outputs(model, res.x, U)


def relative_deviation(Y: np.ndarray, Y_ref: np.ndarray) -> np.ndarray:
    """Largest deviation of each output column divided by that output's range in the reference, (ny,)."""
    span = np.ptp(Y_ref, axis=0)
    span[span == 0] = 1.0
    return np.max(np.abs(Y - Y_ref), axis=0) / span


def open_loop_case(model: GliderModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, x0, U)`` of the open-loop check: a steady dive and :func:`piecewise_inputs` (the start from rest,
    the FMU's default, is checked in ``test_fmu_openloop.py`` on its own)."""
    t = np.arange(0.0, T_OPEN_LOOP + DT / 2, DT)
    x0, _ = steady_dive_start(model)
    return t, x0, piecewise_inputs(model, t)


class LogCapture:
    """Messages an FMU sends to its logger: ``(status, category, message)`` tuples in ``records``."""

    def __init__(self) -> None:
        self.records: list[tuple[int, str, str]] = []

    def add(self, status: int, category: bytes, message: bytes) -> None:
        self.records.append((int(status), (category or b"").decode(), (message or b"").decode()))

    def errors(self) -> list[str]:
        return [m for s, _, m in self.records if s >= 3]


def fmi2_callbacks(log: LogCapture) -> fmi2CallbackFunctions:
    """FMI 2.0 callbacks whose logger records into ``log`` (FMPy's proxy formats the variadic message)."""
    from fmpy import calloc, free
    from fmpy.logging import addLoggerProxy

    def logger(env, instance_name, status, category, message):
        log.add(status, category, message)

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(ctypes.byref(cb))
    return cb


def open_instance(path: Path, kind: str, log: LogCapture, name: str = "instance"):
    """An instantiated FMPy low-level object (``kind`` "cs" or "me") of an FMI 2.0 or 3.0 FMU, logging to ``log``.

    The caller keeps the returned object (it holds the callbacks alive) and frees it.
    """
    md = read_model_description(path)
    unzipped = extract(path)
    ident = (md.coSimulation if kind == "cs" else md.modelExchange).modelIdentifier
    args = {"guid": md.guid, "unzipDirectory": unzipped, "modelIdentifier": ident, "instanceName": name}
    if md.fmiVersion == "2.0":
        fmu = (FMU2Slave if kind == "cs" else FMU2Model)(**args)
        fmu._callbacks = fmi2_callbacks(log)
        fmu.instantiate(callbacks=fmu._callbacks)
    else:
        fmu = (FMU3Slave if kind == "cs" else FMU3Model)(**args)
        fmu.instantiate(logMessage=lambda env, status, cat, msg: log.add(status, cat, msg))
    return fmu


def initialize(fmu, start_time: float = 0.0, start: dict[int, float] | None = None) -> None:
    """Enter and leave initialisation on an FMPy FMU2/FMU3 object, after setting the ``start`` values
    ``{value reference: value}`` (states other than the FMU's own start, e.g.)."""
    if start:
        set_real(fmu, list(start), list(start.values()))
    if hasattr(fmu, "setupExperiment"):
        fmu.setupExperiment(startTime=start_time)
        fmu.enterInitializationMode()
    else:
        fmu.enterInitializationMode(startTime=start_time)
    fmu.exitInitializationMode()


def set_real(fmu, vrs: list[int], values) -> None:
    (fmu.setReal if hasattr(fmu, "setReal") else fmu.setFloat64)(vrs, list(values))


def get_real(fmu, vrs: list[int]) -> np.ndarray:
    return np.array((fmu.getReal if hasattr(fmu, "getReal") else fmu.getFloat64)(vrs))


def free(fmu) -> None:
    """Free the instance (and for FMI 2.0 also the library, as FMU3 objects do)."""
    fmu.freeInstance()
    if hasattr(fmu, "setupExperiment"):
        fmu.freeLibrary()


@contextlib.contextmanager
def instance(path: Path, kind: str, name: str = "instance") -> Iterator[tuple[Any, LogCapture]]:
    """``(fmu, log)`` of an instance opened by :func:`open_instance`, freed when the block ends."""
    log = LogCapture()
    fmu = open_instance(path, kind, log, name)
    try:
        yield fmu, log
    finally:
        free(fmu)


def vrs(path: Path) -> dict[str, int]:
    """Value references by variable name from the FMU's model description."""
    return {v.name: v.valueReference for v in read_model_description(path).modelVariables}

