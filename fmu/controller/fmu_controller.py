"""A controller FMU as a mission controller: :class:`FmuController` drives the FMU through FMPy.

It keeps the :class:`~controller.modes.interface.MissionController` interface, so the one closed-loop
master flies the exported controller against the CasADi plant or the plant FMU::

    ctrl = FmuController("mpc.fmu", model)
    result = run_mission(ctrl, plant=FmuPlant("htauv.fmu"))

Each :meth:`~FmuController.step` sets the measurements, the mode and the set points, advances the FMU one
sample and reads the command. The mission's phase logic is the FMU's: a sawtooth is the core's glide mode
between the mission's depth limits (the core's turn rule), and the Python mission follows the FMU's
navigation outputs to know when it is over. A plan's legs reach the FMU as the current phase's mode and set
points, their completion judged in Python on the FMU's navigation outputs, which come with the step: a
leg that ends on the vehicle's state switches one sample after the Python controller's would.

The FMU's command takes effect as its ``command_delay`` (baked) says: with a one-step delay (the default of
a controller FMU) the closed loop applies it over the next sample, as a fixed-step Jacobi master does.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from controller.disturbances import DISTURBANCES
from controller.modes.interface import Measurement, MissionController
from controller.modes.phases import Mission, Navigation, Phase
from controller.modes.sawtooth import SawtoothMission
from controller.mpc.controller import mpc_log_columns
from controller.settings import Settings
from fmu.controller.core import MODES, mission_setpoints
from fmu.controller.schedule import Schedule
from fmu.cosim import _fmi2_callbacks, free_instance
from fmu.errors import FMUError
from plant.errors import ParameterError
from plant.model import GliderModel

if TYPE_CHECKING:
    from typing_extensions import Self  # typing.Self from Python 3.11

STATUS_OUTPUTS = ("qp_status", "iterations", "fallback", "dropouts", "phase")
"""The FMU's integer outputs, in the order :class:`FmuController` reads them."""


class FmuController(MissionController):
    """A controller FMU of ``htauv fmu build --controller`` flying a mission.

    Parameters
    ----------
    path : str or Path
        The controller FMU (FMI 2.0 or 3.0 Co-Simulation).
    model : GliderModel
        The controller's model (the parameter set the FMU was built for).
    settings : Settings, optional
        The settings the FMU was built with (its measurements and sample time are checked against them).
    mission : Mission, optional
        Default the settings' sawtooth.
    instance_name : str
    schedule : Schedule, optional
        Modes and set points as functions of time (:func:`fmu.controller.schedule.record_schedule`): the FMU
        is given those instead of the mission's current phase, replaying a recorded run's phase sequence
        (the mission still follows the FMU's navigation outputs to know when it is over).
    extracted : str or Path, optional
        A folder the FMU is already extracted to (:func:`fmpy.extract`): controllers given the same folder
        share one loaded library, as the instances of one FMU in a master do (the folder is theirs to keep).

    Raises
    ------
    FMUError
        If the file is no readable controller FMU or cannot be instantiated.
    ParameterError
        If the FMU measures other signals or samples at another rate than the settings say.
    """

    name = "mpc-fmu"

    def __init__(self, path: str | Path, model: GliderModel, settings: Settings | None = None,
                 mission: Mission | None = None, *, instance_name: str = "controller",
                 schedule: Schedule | None = None, extracted: str | Path | None = None) -> None:
        super().__init__(model, settings, mission)
        self.schedule = schedule
        self.path = Path(path)
        if not self.path.is_file():
            raise FMUError(f"controller FMU file '{self.path}' does not exist")
        try:
            md = read_model_description(str(self.path))
        except Exception as exc:  # noqa: BLE001 (fmpy raises plain Exception/ValidationError for bad archives)
            raise FMUError(f"'{self.path}' is not a readable FMU: {str(exc).splitlines()[0]}") from None
        self._vr = {v.name: v.valueReference for v in md.modelVariables}
        self._start = {v.name: v.start for v in md.modelVariables}
        missing = [n for n in ("mode", "reset", *model.input_names, "nav.depth", "elevator_low") if n not in self._vr]
        if md.coSimulation is None or missing:
            raise FMUError(f"'{self.path}' is no controller FMU of 'htauv fmu build --controller' (it lacks "
                           f"{', '.join(missing) or 'a Co-Simulation interface'})")
        measured = tuple(v.name for v in md.modelVariables if v.causality == "input" and v.type in ("Real", "Float64")
                         and not v.name.startswith("setpoint."))
        if measured != self.measured:
            raise ParameterError(f"the controller FMU '{self.path.name}' measures {', '.join(measured)}; the "
                                 f"settings' 'estimator.measurements' name {', '.join(self.measured)}")
        step = md.defaultExperiment.stepSize if md.defaultExperiment is not None else None
        if step is None or abs(float(step) - self.sample_time) > 1e-12 * self.sample_time:
            raise ParameterError(f"the controller FMU '{self.path.name}' samples every {step} s; the settings' "
                                 f"'mpc.sample_time' is {self.sample_time:g} s")
        self.command_delay = int(float(self._start.get("baked.command_delay") or 0))
        self.setpoint_inputs = tuple(v.name for v in md.modelVariables if v.name.startswith("setpoint."))
        self.fmi_version = md.fmiVersion
        self.messages: list[str] = []
        self._owns_folder = extracted is None
        self._unzipped = extract(str(self.path)) if extracted is None else str(extracted)
        cls = FMU2Slave if md.fmiVersion == "2.0" else FMU3Slave
        try:
            self._fmu = cls(guid=md.guid, unzipDirectory=self._unzipped,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
            if md.fmiVersion == "2.0":
                self._callbacks = _fmi2_callbacks(self._record)
                self._fmu.instantiate(callbacks=self._callbacks)
            else:
                self._fmu.instantiate(logMessage=lambda env, status, cat, msg: self._record(status, cat, msg))
        except Exception as exc:  # noqa: BLE001 (fmpy raises plain Exception or OSError for a missing binary)
            if self._owns_folder:
                shutil.rmtree(self._unzipped, ignore_errors=True)
            raise FMUError(f"instantiating '{self.path}' failed: {exc}; {' '.join(self.messages)}") from None
        fmi2 = md.fmiVersion == "2.0"
        self._set_real = self._fmu.setReal if fmi2 else self._fmu.setFloat64
        self._get_real = self._fmu.getReal if fmi2 else self._fmu.getFloat64
        self._set_int = self._fmu.setInteger if fmi2 else self._fmu.setInt32
        self._get_int = self._fmu.getInteger if fmi2 else self._fmu.getInt32
        self._in_real = [self._vr[n] for n in (*self.measured, *self.setpoint_inputs)]
        self._in_int = [self._vr["mode"], self._vr["reset"]]
        self.states = tuple(n.removeprefix("x_hat.") for n in self._vr if n.startswith("x_hat."))
        """The prediction states the FMU estimates (``x_hat.<state>``)."""
        # in the order of the Python controller's log row: command, QP, filter, then the phase logic's view
        self._outputs = {
            "u": list(model.input_names), "qp": [f"qp.{n}" for n in model.input_names],
            "bounds": ["elevator_low", "elevator_high", "slack_pitch", "slack_depth"], "solve_time": ["solve_time"],
            "x_hat": [f"x_hat.{n}" for n in self.states], "d_hat": [f"d_hat.{d.name}" for d in DISTURBANCES],
            "x_pred": [f"x_pred.{n}" for n in self.states], "nav": ["nav.depth", "nav.depth_rate", "nav.distance"]}
        self._out_real = [self._vr[n] for names in self._outputs.values() for n in names]
        self._out_int = [self._vr[n] for n in STATUS_OUTPUTS]
        self._open = True
        self._initialized = False
        self.reset()

    # ------------------------------------------------------------------ FMU calls
    def _record(self, status: int, category: bytes, message: bytes) -> None:
        if status >= 1:
            self.messages.append((message or b"").decode(errors="replace"))

    def _call(self, what: str, fn: Callable, *args) -> Any:
        try:
            return fn(*args)
        except FMICallException as exc:
            detail = self.messages[-1] if self.messages else "no message logged"
            raise FMUError(f"the controller FMU: {what} failed with status {exc.status}: {detail}") from None

    def _initialize(self) -> None:
        if self._initialized:
            self._call("reset", self._fmu.reset)
        if self.fmi_version == "2.0":
            self._call("fmi2SetupExperiment", self._fmu.setupExperiment, None, 0.0, None)
            self._call("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)
        else:
            self._call("fmi3EnterInitializationMode", self._fmu.enterInitializationMode, None, 0.0, None)
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)
        self._initialized = True

    # ------------------------------------------------------------------ interface
    def reset(self) -> None:
        """Restart the mission, the FMU (reset and initialised again) and the log."""
        self.mission.reset()
        self._rows = []
        self._dropouts = 0
        self._initialize()
        self._initial = np.asarray(self._call("getting the initial command", self._get_real,
                                              [self._vr[n] for n in self.model.input_names]), dtype=float)

    @property
    def initial_command(self) -> np.ndarray:
        """The FMU's command outputs before its first step (what acts until its first command does)."""
        return self._initial.copy()

    def mode_inputs(self, t: float) -> tuple[int, tuple[float, ...]]:
        """The FMU's mode and set points at ``t``: the schedule's if given; else for the mission's current
        phase (a sawtooth is the glide mode between its depth limits, a plan's phase its own mode)."""
        if self.schedule is not None:
            return self.schedule.at(t)
        if isinstance(self.mission, SawtoothMission):
            return MODES["glide"], mission_setpoints(self.mission.phases[Phase.DIVE], self.mission.settings)
        spec = self.mission.spec
        return int(spec.phase), mission_setpoints(spec)

    def step(self, t: float, y: Measurement) -> np.ndarray:
        """One sample: set the FMU's inputs, advance it by the sample time from ``t``, read its command.

        Returns
        -------
        numpy.ndarray, shape (nu,)
            The command (htauv: ``delta_cmd [rad], piston_speed_cmd [m/s], thrust_cmd [N]``).

        Raises
        ------
        FMUError
            If the FMU refuses the step (its message says why: an unknown mode, set points it has no phase for).
        """
        ym = self.measurement(y)
        mode, setpoints = self.mode_inputs(t)
        self._call("setting the inputs", self._set_real, self._in_real, [*ym.tolist(), *setpoints])
        self._call("setting the mode", self._set_int, self._in_int, [mode, 0])
        self._call(f"doStep at t = {t!r} s", self._fmu.doStep, float(t), self.sample_time)
        values = np.asarray(self._call("getting the outputs", self._get_real, self._out_real), dtype=float)
        status = [int(v) for v in self._call("getting the status", self._get_int, self._out_int)]
        out, k = {}, 0
        for key, names in self._outputs.items():
            out[key] = values[k:k + len(names)]
            k += len(names)
        u = out["u"]
        depth, rate, distance = out["nav"]
        nav_t = t + self.command_delay * self.sample_time
        spec = self.mission.spec  # the phase the FMU was given (a plan's)
        self.mission.update(Navigation(nav_t, float(depth), float(rate), float(distance)))
        if isinstance(self.mission, SawtoothMission) and not self.mission.done and self.schedule is None:
            self.mission.phase = Phase(status[4])  # the core's turn (the same rule on the same view)
            spec = self.mission.spec  # the phase the FMU flew
        qp_status, iterations, fallback = status[:3]
        self._rows.append([*self._reference_row(t, spec, u), *out["qp"], *out["bounds"], qp_status, iterations,
                           *out["solve_time"], fallback, *ym, *out["x_hat"], *out["d_hat"],
                           *(out["x_pred"] if self.command_delay else ())])
        return u.copy()

    @property
    def log_columns(self) -> tuple[tuple[str, str], ...]:
        """``(name, unit)`` of the log, the Python MPC's columns (:attr:`MpcController.log_columns`): the
        references and commands, the QP's first input, the elevator bounds and envelope slacks, the QP's
        status, iterations, solve time and fallback, the measurements, the filtered states and disturbances,
        and with the computational delay the one-step prediction."""
        return mpc_log_columns(self, self.measured, self.states, self.command_delay)

    def close(self) -> None:
        """Terminate and free the instance and its library; remove the extracted files."""
        if not getattr(self, "_open", False):
            return
        self._open = False
        free_instance(self._fmu)
        if self._owns_folder:
            shutil.rmtree(self._unzipped, ignore_errors=True)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()

