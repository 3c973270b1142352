"""Co-simulation of a controller against a Co-Simulation FMU through FMPy's low-level API.

:class:`FMUPlant` is one Co-Simulation instance of an FMI 2.0 or 3.0 FMU (FMPy's ``FMU2Slave`` or
``FMU3Slave``), addressed by variable name. :func:`cosimulate` is the master: every
``controller.sample_time`` seconds it reads the FMU's outputs, optionally adds measurement noise,
calls ``controller.step(t, y_measured)``, sets the returned inputs and advances the FMU by one sample,
logging like the CasADi closed loop (:func:`controller.closed_loop.run_mission`): the same sample
order, the same noise draws for the same seed, the controller's own log.

The controller is any object with::

    sample_time : float                  # s
    reset() -> None                      # optional
    step(t: float, y: numpy.ndarray) -> numpy.ndarray   # y over `measured`, returns u over the FMU inputs
    done : bool                          # optional: end the run when True
    log() -> dict[str, numpy.ndarray]    # optional: per-step columns
"""

from __future__ import annotations

import math
import shutil
import time
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from plant.errors import FMUError, ParameterError
from plant.tables import write_columns_csv

MEASURED = ("z", "theta", "q", "d_p", "delta")
"""Default measured outputs, in the order passed to ``controller.step`` (as the CasADi closed loop)."""

_ERROR = 3


class FMUPlant:
    """One Co-Simulation instance of an FMU, driven through FMPy's low-level API.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file (FMI 2.0 or 3.0 with a CoSimulation interface).
    instance_name : str
        Name of the instance (appears in the FMU's log messages).

    Attributes
    ----------
    fmi_version : str
        ``"2.0"`` or ``"3.0"``.
    fixed_step_size : float or None
        The fixed internal step (s) the FMU declares (FMI 3.0 ``fixedInternalStepSize``; FMI 2.0 the
        ``htauv`` vendor annotation), None when it declares none.
    input_names, output_names, state_names, parameter_names : tuple of str
        Variables by causality (states: variables with a derivative), in value-reference order.
    units : dict of str
        Unit of each variable by name (``""`` when dimensionless).
    messages : list of str
        Error and warning messages the FMU logged.

    Raises
    ------
    FMUError
        If the file is not an FMU with a Co-Simulation interface, or the instance cannot be created.
    """

    def __init__(self, path: Union[str, Path], *, instance_name: str = "plant") -> None:
        path = Path(path)
        if not path.is_file():
            raise FMUError(f"FMU file '{path}' does not exist")
        try:
            md = read_model_description(str(path))
        except Exception as exc:  # fmpy raises plain Exception/ValidationError for bad archives
            raise FMUError(f"'{path}' is not a readable FMU: {exc}") from None
        if md.coSimulation is None:
            raise FMUError(f"'{path}' has no Co-Simulation interface (FMI {md.fmiVersion}); "
                           "build it with interface 'cs' or 'both'")
        self.path = path
        self.fmi_version = md.fmiVersion
        self.messages: list[str] = []
        self._vr = {v.name: v.valueReference for v in md.modelVariables}
        self.units = {v.name: (v.unit or "") for v in md.modelVariables}
        self.input_names = tuple(v.name for v in md.modelVariables if v.causality == "input")
        self.output_names = tuple(v.name for v in md.modelVariables if v.causality == "output")
        self.state_names = tuple(v.derivative.name for v in md.modelVariables if v.derivative is not None)
        self.parameter_names = tuple(v.name for v in md.modelVariables if v.causality == "parameter")
        self.descriptions = {v.name: (v.description or "") for v in md.modelVariables}
        self.fixed_step_size = _fixed_step_size(path, md)
        self._unzipped = extract(str(path))
        cls = FMU2Slave if self.fmi_version == "2.0" else FMU3Slave
        self._fmu = cls(guid=md.guid, unzipDirectory=self._unzipped,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        self._callbacks = None
        try:
            if self.fmi_version == "2.0":
                self._callbacks = _fmi2_callbacks(self._record)
                self._fmu.instantiate(callbacks=self._callbacks)
            else:
                self._fmu.instantiate(logMessage=lambda env, status, cat, msg: self._record(status, cat, msg))
        except Exception as exc:  # fmpy raises plain Exception when instantiation returns NULL
            self._cleanup()
            raise FMUError(f"instantiating '{path}' failed: {exc}; {' '.join(self.messages)}") from None
        self._set = self._fmu.setReal if self.fmi_version == "2.0" else self._fmu.setFloat64
        self._get = self._fmu.getReal if self.fmi_version == "2.0" else self._fmu.getFloat64
        self.time = math.nan
        self._open = True

    # ------------------------------------------------------------------ helpers
    def _record(self, status: int, category: bytes, message: bytes) -> None:
        if status >= 1:
            self.messages.append((message or b"").decode(errors="replace"))

    def _call(self, what: str, fn: Callable, *args) -> Any:
        try:
            return fn(*args)
        except FMICallException as exc:
            detail = self.messages[-1] if self.messages else "no message logged"
            raise FMUError(f"{what} failed with status {exc.status}: {detail}") from None

    def vr(self, names: Sequence[str]) -> list[int]:
        """Value references of variables by name; ``FMUError`` naming an unknown one."""
        out = []
        for n in names:
            if n not in self._vr:
                raise FMUError(f"the FMU has no variable '{n}'; expected one of: {', '.join(self._vr)}")
            out.append(self._vr[n])
        return out

    # ------------------------------------------------------------------ run
    def start(self, *, start_time: float = 0.0, stop_time: Optional[float] = None,
              start_values: Optional[Mapping[str, float]] = None) -> None:
        """Set start values (states, inputs, parameters by name), initialise and enter step mode."""
        values = dict(start_values or {})
        bad = [n for n, v in values.items() if not math.isfinite(float(v))]
        if bad:
            raise ParameterError(f"start value of '{bad[0]}' must be finite. Got {values[bad[0]]!r} instead.")
        if values:
            self._call("setting start values", self._set, self.vr(list(values)), [float(v) for v in values.values()])
        if self.fmi_version == "2.0":
            self._call("fmi2SetupExperiment", self._fmu.setupExperiment, None, float(start_time), stop_time)
            self._call("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)
        else:
            self._call("fmi3EnterInitializationMode", self._fmu.enterInitializationMode, None, float(start_time),
                       stop_time)
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)
        self.time = float(start_time)

    def set(self, names: Sequence[str], values: Sequence[float]) -> None:
        """Set variables (inputs, tunable parameters) by name."""
        self._call("setting " + ", ".join(names), self._set, self.vr(names), [float(v) for v in values])

    def get(self, names: Sequence[str]) -> np.ndarray:
        """Values of variables by name, shape (len(names),)."""
        return np.asarray(self._call("getting values", self._get, self.vr(names)), dtype=float)

    def do_step(self, step_size: float) -> None:
        """Advance the FMU from its current time by ``step_size`` seconds."""
        self._call(f"doStep at t = {self.time!r} s", self._fmu.doStep, self.time, float(step_size))
        self.time += float(step_size)

    def close(self) -> None:
        """Terminate and free the instance and its library; remove the extracted files."""
        if not getattr(self, "_open", False):
            return
        self._open = False
        try:
            self._fmu.terminate()
        except FMICallException:
            pass  # an instance in the error state cannot terminate; it is freed all the same
        self._fmu.freeInstance()
        if self.fmi_version == "2.0":
            self._fmu.freeLibrary()
        self._cleanup()

    def _cleanup(self) -> None:
        shutil.rmtree(self._unzipped, ignore_errors=True)

    def __enter__(self) -> "FMUPlant":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _fixed_step_size(path: Path, md) -> Optional[float]:
    """The fixed internal step of a Co-Simulation FMU, from its model description."""
    if md.coSimulation.fixedInternalStepSize is not None:
        return float(md.coSimulation.fixedInternalStepSize)
    with zipfile.ZipFile(path) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    solver = root.find("VendorAnnotations/Tool[@name='htauv']/CoSimulationSolver")
    step = None if solver is None else solver.get("fixedInternalStepSize")
    return None if step is None else float(step)


def _fmi2_callbacks(record: Callable[[int, bytes, bytes], None]):
    import ctypes

    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, message: record(status, category, message))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(ctypes.byref(cb))
    return cb


# ---------------------------------------------------------------------------------------------- result
@dataclass
class CosimResult:
    """One co-simulation run.

    Attributes
    ----------
    name : str
        Controller name.
    t : numpy.ndarray
        Sample times (s), shape (n,).
    u : numpy.ndarray
        Inputs held from ``t[k]`` to ``t[k] + sample_time``, shape (n, nu), columns ``input_names``.
    values : dict of numpy.ndarray
        True FMU states and outputs at the samples by name, each shape (n,).
    log : dict of numpy.ndarray
        The controller's per-step log.
    """

    name: str
    t: np.ndarray
    u: np.ndarray
    values: dict[str, np.ndarray]
    log: dict[str, np.ndarray]
    input_names: tuple[str, ...]
    state_names: tuple[str, ...]
    output_names: tuple[str, ...]
    units: dict[str, str]
    sample_time: float
    wall_time: float
    completed: bool
    meta: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        """A state, output, input or controller-log column by name, shape (n,)."""
        if name == "t":
            return self.t
        if name in self.values:
            return self.values[name]
        if name in self.input_names:
            return self.u[:, self.input_names.index(name)]
        if name in self.log:
            return self.log[name]
        raise KeyError(f"unknown signal '{name}'; expected t or one of: "
                       f"{', '.join([*self.values, *self.input_names, *self.log])}")

    def columns(self) -> list[tuple[str, str]]:
        """``(name, unit)`` of the CSV columns: t, states, inputs, outputs that are not states, controller log."""
        cols = [("t", "s")] + [(n, self.units.get(n, "")) for n in self.state_names]
        cols += [(n, self.units.get(n, "")) for n in self.input_names]
        cols += [(n, self.units.get(n, "")) for n in self.output_names if n not in self.state_names]
        taken = {n for n, _ in cols}
        cols += [(n, self.meta.get("log_units", {}).get(n, "-")) for n in self.log if n not in taken]
        return cols

    def to_csv(self, path: Union[str, Path]) -> Path:
        """Write every column per step with a ``name [unit]`` header (SI units). Returns the path."""
        return write_columns_csv(path, self.columns(), self.__getitem__)


# ---------------------------------------------------------------------------------------------- master
def cosimulate(fmu: Union[str, Path], controller: Any, *, t_end: float, x0: Optional[Sequence[float]] = None,
               measured: Sequence[str] = MEASURED, noise_std: Optional[Sequence[float]] = None, seed: int = 0,
               parameters: Optional[Mapping[str, float]] = None, stop_when_done: bool = True,
               progress: Optional[Callable[[float], None]] = None) -> CosimResult:
    """Run a controller against a Co-Simulation FMU at the controller's sample time.

    Parameters
    ----------
    fmu : str or Path
        The FMU (FMI 2.0 or 3.0, Co-Simulation).
    controller
        See the module docstring (e.g. :class:`controller.mpc.MpcController`).
    t_end : float
        Longest run (s).
    x0 : array_like, optional
        Start state over the FMU's states (SI units); default the FMU's start values.
    measured : sequence of str
        FMU outputs passed to ``controller.step``, in this order.
    noise_std : array_like, optional
        Standard deviations of Gaussian measurement noise per measured output; none if omitted.
        Drawn like the CasADi closed loop: ``numpy.random.default_rng(seed).standard_normal``
        once per step.
    seed : int
        Seed of the noise generator.
    parameters : mapping, optional
        Parameter start values by name (fixed or tunable), set before initialisation.
    stop_when_done : bool
        End the run when ``controller.done`` becomes true.
    progress : callable, optional
        Called with the fraction of ``t_end`` done.

    Returns
    -------
    CosimResult

    Raises
    ------
    ParameterError
        For a bad ``t_end``, ``x0``, ``noise_std``, sample time or controller output.
    FMUError
        If the FMU refuses a call (the message carries the FMU's logged error).
    """
    Ts = float(getattr(controller, "sample_time", math.nan))
    if not (math.isfinite(Ts) and Ts > 0):
        raise ParameterError(f"The controller's 'sample_time' must be a positive number of seconds. "
                             f"Got {getattr(controller, 'sample_time', None)!r} instead.")
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end >= Ts):
        raise ParameterError(f"The 't_end' argument must be at least one sample time ({Ts:g} s). Got {t_end!r} instead.")
    measured = tuple(measured)
    std = np.zeros(len(measured)) if noise_std is None else np.asarray(noise_std, dtype=float).ravel()
    if std.size != len(measured) or not np.all(np.isfinite(std)) or np.any(std < 0):
        raise ParameterError(f"noise_std must have {len(measured)} finite non-negative entries "
                             f"({', '.join(measured)}). Got {std.tolist()} instead.")
    with FMUPlant(fmu) as plant:
        start = dict(parameters or {})
        if x0 is not None:
            xv = np.asarray(x0, dtype=float).ravel()
            if xv.size != len(plant.state_names):
                raise ParameterError(f"x0 must have {len(plant.state_names)} entries "
                                     f"({', '.join(plant.state_names)}). Got {xv.size} instead.")
            start.update(zip(plant.state_names, xv))
        plant.vr(measured)
        plant.start(start_values=start)
        names = tuple(dict.fromkeys(plant.state_names + plant.output_names))
        nu = len(plant.input_names)
        if hasattr(controller, "reset"):
            controller.reset()
        rng = np.random.default_rng(seed)
        n_max = int(math.floor(t_end / Ts + 1e-9))
        T, U, V = [], [], []
        completed = False
        began = time.perf_counter()
        for k in range(n_max):
            t = k * Ts
            v = plant.get(names)
            y = v[[names.index(n) for n in measured]]
            u = np.asarray(controller.step(t, y + std * rng.standard_normal(len(measured))), dtype=float).ravel()
            if u.size != nu or not np.all(np.isfinite(u)):
                raise ParameterError(f"controller.step must return {nu} finite inputs "
                                     f"({', '.join(plant.input_names)}). Got {u.tolist()} at t = {t:g} s instead.")
            T.append(t)
            U.append(u)
            V.append(v)
            plant.set(plant.input_names, u)
            plant.do_step(Ts)
            if progress is not None and k % 20 == 0:
                progress(t / t_end)
            if stop_when_done and getattr(controller, "done", False):
                completed = True
                break
        if progress is not None:
            progress(1.0)
        wall = time.perf_counter() - began
        values = np.array(V)
        log = controller.log() if hasattr(controller, "log") else {}
        return CosimResult(name=getattr(controller, "name", type(controller).__name__), t=np.array(T),
                           u=np.array(U).reshape(-1, nu), values={n: values[:, i] for i, n in enumerate(names)},
                           log=dict(log), input_names=plant.input_names, state_names=plant.state_names,
                           output_names=plant.output_names, units=dict(plant.units), sample_time=Ts,
                           wall_time=wall, completed=completed, meta={"fmu": str(plant.path),
                                                                      "fmi_version": plant.fmi_version})


def compare(result: CosimResult, reference: Any, names: Sequence[str]) -> dict[str, float]:
    """Largest difference of each named signal between two runs on their common samples.

    Parameters
    ----------
    result : CosimResult
    reference
        Any run indexable by name with a ``t`` array (e.g. the CasADi closed loop's ``MissionResult``).
    names : sequence of str
        Signals to compare.

    Returns
    -------
    dict
        ``{name: max |difference|}`` (SI units) over the first ``min(len)`` samples, plus
        ``{name + "_rel": difference / range of the reference}``.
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
