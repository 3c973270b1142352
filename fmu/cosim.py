"""The plant FMU as a sampled plant: one Co-Simulation instance through FMPy's low-level API.

:class:`FmuPlant` is one Co-Simulation instance of an FMI 2.0 or 3.0 FMU (FMPy's ``FMU2Slave`` or
``FMU3Slave``), addressed by variable name. It implements the sampled-plant interface of
:class:`plant.simulate.Plant` (``reset(x0, sample_time)``, ``advance(u)``, signals by name), so the
one closed-loop master, :func:`controller.missions.closed_loop.run_mission`, drives a controller against the
FMU exactly as against the CasADi plant::

    with FmuPlant("htauv.fmu") as plant:
        result = run_mission(MpcController(model), plant=plant)

The command's timing is the loop's, which follows the controller (``[mpc] computational_delay``): with
``"one_step"`` each command reaches the FMU one sample late, as a fixed-step Jacobi master whose
communication step is the sample time delivers it, so ``htauv cosim`` flies the delay mode such a master flies.
"""

from __future__ import annotations

import math
import shutil
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from fmu.codegen import MAX_INTERNAL_STEPS_PER_DO_STEP
from fmu.errors import FMUError, FMUStepError
from plant.errors import ParameterError
from plant.model import Signal
from plant.simulate import SignalValues, signal_index
from plant.validate import check_positive

if TYPE_CHECKING:
    from typing_extensions import Self  # typing.Self from Python 3.11


def free_instance(fmu: Any) -> None:
    """Terminate and free an FMPy Co-Simulation instance (FMI 2.0 or 3.0), and with it its library."""
    try:
        fmu.terminate()
    except FMICallException:
        pass  # an instance in the error state cannot terminate; it is freed all the same
    # FMPy's freeInstance also unloads the library (FMI 2.0 and 3.0): a second dlclose would close a
    # handle no longer open, or take a load away from another user of the same library
    fmu.freeInstance()


class FmuPlant:
    """One Co-Simulation instance of an FMU, driven through FMPy's low-level API.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file (FMI 2.0 or 3.0 with a CoSimulation interface).
    instance_name : str
        Name of the instance (appears in the FMU's log messages).
    parameters : mapping of str to float, optional
        Parameter start values by name (fixed or tunable), set before every initialisation.

    Attributes
    ----------
    fmi_version : str
        ``"2.0"`` or ``"3.0"``.
    fixed_step_size : float or None
        The fixed internal step (s) the FMU declares (FMI 3.0 ``fixedInternalStepSize``; FMI 2.0 the
        ``htauv`` vendor annotation), None when it declares none.
    input_names, output_names, state_names, parameter_names : tuple of str
        Variables by causality (states: variables with a derivative), in value-reference order.
    states, inputs, outputs : tuple of Signal
        The same with their units and descriptions (the :class:`plant.simulate.Plant` interface).
    units : dict of str
        Unit of each variable by name (``""`` when dimensionless).
    messages : list of str
        Error and warning messages the FMU logged.

    Raises
    ------
    FMUError
        If the file is not an FMU with a Co-Simulation interface, or the instance cannot be created.
    """

    def __init__(self, path: str | Path, *, instance_name: str = "plant",
                 parameters: Mapping[str, float] | None = None) -> None:
        path = Path(path)
        if not path.is_file():
            raise FMUError(f"FMU file '{path}' does not exist")
        try:
            md = read_model_description(str(path))
        except Exception as exc:  # noqa: BLE001 (fmpy raises plain Exception/ValidationError for bad archives)
            lines = [line.strip() for line in str(exc).splitlines() if line.strip()] or [type(exc).__name__]
            more = f" (+{len(lines) - 1} more lines; see fmpy.validation)" if len(lines) > 1 else ""
            raise FMUError(f"'{path}' is not a readable FMU: {lines[0]}{more}") from None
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
        self.states = tuple(self._signal(n) for n in self.state_names)
        self.inputs = tuple(self._signal(n) for n in self.input_names)
        self.outputs = tuple(self._signal(n) for n in self.output_names)
        self._names = tuple(dict.fromkeys(self.state_names + self.output_names))
        self._index = signal_index(self._names)
        self.parameters = dict(parameters or {})
        unknown = [n for n in self.parameters if n not in self.parameter_names]
        if unknown:
            raise FMUError(f"the FMU has no parameter '{unknown[0]}'; "
                           f"expected one of: {', '.join(self.parameter_names)}")
        self.sample_time = math.nan
        self._initialized = False
        self.fixed_step_size = _fixed_step_size(path, md)
        try:
            self._unzipped = extract(str(path))
        except Exception as exc:  # noqa: BLE001 (fmpy/zipfile raise various errors for a damaged archive)
            raise FMUError(f"'{path}' cannot be extracted: {exc}") from None
        cls = FMU2Slave if self.fmi_version == "2.0" else FMU3Slave
        try:
            self._fmu = cls(guid=md.guid, unzipDirectory=self._unzipped,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        except Exception as exc:  # noqa: BLE001 (fmpy raises plain Exception or OSError for a missing binary)
            self._cleanup()
            detail = str(exc).replace(str(self._unzipped), path.name)  # the extracted folder is gone
            raise FMUError(f"'{path}' has no binary this platform can load ({_platform(self.fmi_version)}): "
                           f"{detail}") from None
        self._callbacks = None
        try:
            if self.fmi_version == "2.0":
                self._callbacks = _fmi2_callbacks(self._record)
                self._fmu.instantiate(callbacks=self._callbacks)
            else:
                self._fmu.instantiate(logMessage=lambda env, status, cat, msg: self._record(status, cat, msg))
        except Exception as exc:  # noqa: BLE001 (fmpy raises plain Exception when instantiation returns NULL)
            self._cleanup()
            raise FMUError(f"instantiating '{path}' failed: {exc}; {' '.join(self.messages)}") from None
        self._set = self._fmu.setReal if self.fmi_version == "2.0" else self._fmu.setFloat64
        self._get = self._fmu.getReal if self.fmi_version == "2.0" else self._fmu.getFloat64
        self.time = math.nan
        self._open = True

    # ------------------------------------------------------------------ Plant interface
    def reset(self, x0: Sequence[float] | np.ndarray | None, sample_time: float) -> SignalValues:
        """Start at the states ``x0`` (over :attr:`state_names`, SI units; default the FMU's start
        values) at t = 0 with the construction's parameters, to be advanced in steps of
        ``sample_time`` seconds; returns the states and outputs there.

        A second call resets the instance (``fmi2Reset`` / ``fmi3Reset``) and initialises it again.
        """
        self.sample_time = check_positive("sample_time", sample_time, "seconds")
        step = self.fixed_step_size
        if step is not None and self.sample_time / step > MAX_INTERNAL_STEPS_PER_DO_STEP:
            raise FMUError(f"a sample time of {self.sample_time:g} s needs {self.sample_time / step:.3g} internal "
                           f"steps of the FMU's {step:g} s; at most {MAX_INTERNAL_STEPS_PER_DO_STEP} per doStep")
        start = dict(self.parameters)
        if x0 is not None:
            xv = np.asarray(x0, dtype=float).ravel()
            if xv.size != len(self.state_names):
                raise ParameterError(f"x0 must have {len(self.state_names)} entries "
                                     f"({', '.join(self.state_names)}). Got {xv.size} instead.")
            start.update(zip(self.state_names, xv))
        if self._initialized:
            self._call("reset", self._fmu.reset)
        self.start(start_values=start)
        self._initialized = True
        return self._values()

    def advance(self, u: Sequence[float] | np.ndarray) -> SignalValues:
        """Set the inputs ``u`` (over :attr:`input_names`) and advance one sample; see :class:`plant.simulate.Plant`."""
        self.set(self.input_names, u)
        self.do_step(self.sample_time)
        return self._values()

    def _values(self) -> SignalValues:
        return SignalValues(self._names, self.get(self._names), self._index)

    # ------------------------------------------------------------------ helpers
    def _signal(self, name: str) -> Signal:
        return Signal(name, self.units.get(name, ""), self.descriptions.get(name, ""))

    def _record(self, status: int, category: bytes, message: bytes) -> None:
        if status >= 1:
            self.messages.append((message or b"").decode(errors="replace"))

    def _call(self, what: str, fn: Callable, *args, error: type[FMUError] = FMUError) -> Any:
        try:
            return fn(*args)
        except FMICallException as exc:
            detail = self.messages[-1] if self.messages else "no message logged"
            raise error(f"{what} failed with status {exc.status}: {detail}") from None

    def vr(self, names: Sequence[str]) -> list[int]:
        """Value references of variables by name; ``FMUError`` naming an unknown one."""
        out = []
        for n in names:
            if n not in self._vr:
                raise FMUError(f"the FMU has no variable '{n}'; expected one of: {', '.join(self._vr)}")
            out.append(self._vr[n])
        return out

    # ------------------------------------------------------------------ run
    def start(self, *, start_time: float = 0.0, stop_time: float | None = None,
              start_values: Mapping[str, float] | None = None) -> None:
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

    def set(self, names: Sequence[str], values: Sequence[float] | np.ndarray) -> None:
        """Set variables (inputs, tunable parameters) by name."""
        self._call("setting " + ", ".join(names), self._set, self.vr(names), [float(v) for v in values])

    def get(self, names: Sequence[str]) -> np.ndarray:
        """Values of variables by name, shape (len(names),)."""
        return np.asarray(self._call("getting values", self._get, self.vr(names)), dtype=float)

    def do_step(self, step_size: float) -> None:
        """Advance the FMU from its current time by ``step_size`` seconds.

        Raises
        ------
        FMUStepError
            If the step fails (a :class:`~plant.errors.PlantStepError`: a closed loop ends the run there).
        """
        self._call(f"doStep at t = {self.time!r} s", self._fmu.doStep, self.time, float(step_size),
                   error=FMUStepError)
        self.time += float(step_size)

    def close(self) -> None:
        """Terminate and free the instance and its library; remove the extracted files."""
        if not getattr(self, "_open", False):
            return
        self._open = False
        free_instance(self._fmu)
        self._cleanup()

    def _cleanup(self) -> None:
        shutil.rmtree(self._unzipped, ignore_errors=True)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _platform(fmi_version: str) -> str:
    import fmpy

    return f"binaries/{fmpy.platform if fmi_version == '2.0' else fmpy.platform_tuple}"


def _fixed_step_size(path: Path, md) -> float | None:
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
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )
    from fmpy.logging import addLoggerProxy

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, message: record(status, category, message))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(ctypes.byref(cb))
    return cb
