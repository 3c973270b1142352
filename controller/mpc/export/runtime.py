"""The compiled C core called from Python (ctypes): :class:`CoreInstance`, one ``htauv_mpc`` workspace, and
:class:`CoreStepper`, the ``[mpc] backend = "c"`` step of an :class:`~controller.mpc.controller.MpcController`.

The Python controller keeps its mission (a plan's legs, a sawtooth's cycles), its measurement handling and its
log; each step it runs the core's two halves around the mission's update, as its own step does
(``htauv_mpc_estimate``, the mission on the core's view, ``htauv_mpc_control`` on the mission's phase).
"""

from __future__ import annotations

import ctypes
import threading
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from controller.disturbances import DISTURBANCE_NAMES
from controller.modes.interface import Measurement
from controller.modes.phases import Navigation
from controller.mpc.export.commanded import CommandedMission
from plant.errors import ParameterError, SolverError

if TYPE_CHECKING:
    from controller.mpc.controller import MpcController

_LOCKS: dict[str, threading.Lock] = {}
"""One lock per loaded core: its instances share each phase's static solver workspace, and ctypes releases
the GIL during a call, so two threads must not step instances of one core at once."""

def _release(lib: ctypes.CDLL, workspace: ctypes.Array, lock: threading.Lock) -> None:
    """``htauv_mpc_release`` of a workspace about to be freed."""
    with lock:
        lib.htauv_mpc_release(ctypes.cast(workspace, ctypes.c_void_p))


ERRORS = {-1: "argument", -2: "mode", -3: "setpoint", -4: "phase", -5: "sequence", -6: "solver"}
"""The core's return codes (``HTAUV_MPC_ERR_*``) by value."""


class Nav(ctypes.Structure):
    _fields_ = [("t", ctypes.c_double), ("depth", ctypes.c_double), ("depth_rate", ctypes.c_double),
                ("distance", ctypes.c_double)]


def status_type(nx: int, nu: int, nd: int) -> type[ctypes.Structure]:
    """The ``htauv_mpc_status`` struct of a core's sizes."""
    d = ctypes.c_double
    fields = [("phase", ctypes.c_int), ("phase_index", ctypes.c_int), ("qp_status", ctypes.c_int),
              ("iterations", ctypes.c_int), ("solve_time", d), ("fallback", ctypes.c_int),
              ("dropouts", ctypes.c_int), ("qp_u", d * nu), ("elevator_low", d), ("elevator_high", d),
              ("slack_pitch", d), ("slack_depth", d), ("x_hat", d * nx), ("d_hat", d * nd), ("x_pred", d * nx),
              ("nav", Nav)]
    return type("Status", (ctypes.Structure,), {"_fields_": fields})


@dataclass(frozen=True)
class StepResult:
    """What one core step gave: the commands and the status fields the log keeps."""

    u: np.ndarray
    qp_u: np.ndarray
    phase: int
    phase_index: int
    qp_status: int
    iterations: int
    solve_time: float
    fallback: int
    dropouts: int
    elevator_bounds: tuple[float, float]
    slacks: tuple[float, float]
    x_hat: np.ndarray
    d_hat: np.ndarray
    x_pred: np.ndarray


class CoreInstance:
    """One controller instance of a compiled core.

    Parameters
    ----------
    library : Path
        The shared library (:func:`controller.mpc.export.build.core_library`).
    nx, nu, ny, nd : int
        Its sizes (prediction states, inputs, measurements, disturbances).
    """

    def __init__(self, library: Path, nx: int, nu: int, ny: int, nd: int) -> None:
        lib = ctypes.CDLL(str(library))
        self._lib = lib
        self._lock = _LOCKS.setdefault(str(library), threading.Lock())
        self.nx, self.nu, self.ny, self.nd = nx, nu, ny, nd
        self._Status = status_type(nx, nu, nd)
        P, D, I = ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
        lib.htauv_mpc_size.restype = ctypes.c_ulong
        lib.htauv_mpc_init.argtypes = [P]
        lib.htauv_mpc_release.argtypes = [P]
        lib.htauv_mpc_reset.argtypes = [P, D]
        lib.htauv_mpc_estimate.argtypes = [P, ctypes.c_double, D, I, ctypes.POINTER(Nav)]
        lib.htauv_mpc_control.argtypes = [P, ctypes.c_int, D, ctypes.POINTER(self._Status)]
        lib.htauv_mpc_step.argtypes = [P, ctypes.c_double, D, I, ctypes.c_int, D, D, ctypes.POINTER(self._Status)]
        lib.htauv_mpc_failures.argtypes = [P]
        lib.htauv_mpc_failures.restype = ctypes.c_long
        lib.htauv_mpc_message.argtypes = [ctypes.c_int]
        lib.htauv_mpc_message.restype = ctypes.c_char_p
        self._buffer = ctypes.create_string_buffer(int(lib.htauv_mpc_size()))
        self._c = ctypes.cast(self._buffer, P)
        with self._lock:
            self._check(lib.htauv_mpc_init(self._c), "htauv_mpc_init")
        weakref.finalize(self, _release, lib, self._buffer, self._lock)  # keeps the workspace until released
        self._y = (ctypes.c_double * ny)()
        self._u = (ctypes.c_double * nu)()
        self._status = self._Status()
        self._nav = Nav()

    def _check(self, code: int, call: str) -> None:
        if code != 0:
            message = self._lib.htauv_mpc_message(code).decode()
            kind = ERRORS.get(code, "")
            error = ParameterError if kind in ("mode", "setpoint", "phase") else SolverError
            raise error(f"{call} refused the step ({code}): {message}")

    def reset(self, x0: np.ndarray | None = None) -> None:
        """``htauv_mpc_reset``: from the prediction states ``x0`` (nx), or the exported mission's start."""
        arg = None if x0 is None else (ctypes.c_double * self.nx)(*np.asarray(x0, dtype=float))
        self._lib.htauv_mpc_reset(self._c, arg)

    @property
    def failures(self) -> int:
        return int(self._lib.htauv_mpc_failures(self._c))

    def _load_y(self, y: np.ndarray) -> None:
        for i, v in enumerate(np.asarray(y, dtype=float)):
            self._y[i] = v  # a NaN is a dropout: the core checks finiteness

    def estimate(self, t: float, y: np.ndarray) -> Navigation:
        """``htauv_mpc_estimate``: the measurement update; the phase logic's view."""
        self._load_y(y)
        with self._lock:
            code = self._lib.htauv_mpc_estimate(self._c, t, self._y, None, ctypes.byref(self._nav))
        self._check(code, "htauv_mpc_estimate")
        n = self._nav
        return Navigation(n.t, n.depth, n.depth_rate, n.distance)

    def control(self, phase_index: int) -> StepResult:
        """``htauv_mpc_control`` in the baked phase ``phase_index``."""
        with self._lock:
            code = self._lib.htauv_mpc_control(self._c, phase_index, self._u, ctypes.byref(self._status))
        self._check(code, "htauv_mpc_control")
        return self._result()

    def step(self, t: float, y: np.ndarray, mode: int, setpoints: np.ndarray) -> StepResult:
        """``htauv_mpc_step``: a whole step with the core's own phase rule for ``mode`` and ``setpoints``."""
        self._load_y(y)
        sp = (ctypes.c_double * len(setpoints))(*np.asarray(setpoints, dtype=float))
        with self._lock:
            code = self._lib.htauv_mpc_step(self._c, t, self._y, None, int(mode), sp, self._u,
                                            ctypes.byref(self._status))
        self._check(code, "htauv_mpc_step")
        return self._result()

    def _result(self) -> StepResult:
        s = self._status
        return StepResult(u=np.array(self._u[:]), qp_u=np.array(s.qp_u[:]), phase=s.phase,
                          phase_index=s.phase_index, qp_status=s.qp_status, iterations=s.iterations,
                          solve_time=s.solve_time, fallback=s.fallback, dropouts=s.dropouts,
                          elevator_bounds=(s.elevator_low, s.elevator_high), slacks=(s.slack_pitch, s.slack_depth),
                          x_hat=np.array(s.x_hat[:]), d_hat=np.array(s.d_hat[:]), x_pred=np.array(s.x_pred[:]))


def core_instance(ctrl: MpcController, compiler: str | None = None) -> CoreInstance:
    """A new instance of ``ctrl``'s compiled core (built, or taken from the cache)."""
    from controller.mpc.export.build import core_library

    library = core_library(ctrl, compiler)
    return CoreInstance(library, len(ctrl.states), ctrl.model.nu, len(ctrl.measured), len(DISTURBANCE_NAMES))


class CoreStepper:
    """The ``"c"`` backend of an :class:`~controller.mpc.controller.MpcController`: its steps on the compiled
    core, with the same mission, measurement handling and log as the Python backend."""

    def __init__(self, ctrl: MpcController) -> None:
        self.ctrl = ctrl
        self.core = core_instance(ctrl)
        self.index = {key: i for i, key in enumerate(ctrl.mission.phases)}
        self.last: StepResult | None = None

    def reset(self) -> None:
        self.core.reset()
        self.last = None

    def step(self, t: float, y: Measurement) -> np.ndarray:
        """One step (the same arguments and result as :meth:`MpcController.step`)."""
        ctrl = self.ctrl
        ym = ctrl.measurement(y)
        mission = ctrl.mission
        if isinstance(mission, CommandedMission) and mission.mode is not None:  # the core's own phase rule
            r = self.core.step(t, ym, mission.mode, mission.setpoints)
            mission.follow(r.phase_index)
        else:
            mission.update(self.core.estimate(t, ym))
            r = self.core.control(self.index[mission.key])
        self.last = r
        spec = ctrl.mission.spec
        ctrl._rows.append([*ctrl._reference_row(t, spec, r.u), *r.qp_u, *r.elevator_bounds, *r.slacks,
                           r.qp_status, r.iterations, r.solve_time, r.fallback, *ym, *r.x_hat, *r.d_hat,
                           *(r.x_pred if ctrl.command_delay else ())])
        ctrl._u_prev = r.u
        ctrl._failures = self.core.failures
        return r.u

