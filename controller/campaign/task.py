"""One campaign task: a pure function of (campaign, run id, controller) that flies one mission.

:func:`run_task` derives everything from its arguments -- the run's quantity values and noise seed
(:mod:`controller.campaign.sampling`), the plant's and the controller's parameter sets, the
controller, the plant with its faults -- flies the mission with
:func:`controller.missions.closed_loop.run_mission` and returns one row. Nothing is shared between tasks, so
any executor, in any order, on any number of workers, gives the same rows. A run that raises is a
row with status ``"error"`` and the error's text, never an exception; a plant failure is a row with
its status and the metrics of the run so far.

The plant: the base parameter set's model with the run's parameter values, integrated by the
campaign's integrator (CVODES, or RK4 of a fixed step); a pitch-moment burst raises
``hydrodynamics.KM0`` over its interval (:func:`controller.missions.faults.parameter_burst`); a stuck elevator
and a slowed piston wrap it (:class:`controller.missions.faults.StuckActuator`,
:class:`controller.missions.faults.SlowedActuator`). The controller: its kind and settings on the base set's
model (with the run's ``known_to_controller`` parameters).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from controller.campaign.metrics import METRIC_NAMES, mission_metrics
from controller.campaign.quantities import FAULT_PREFIX
from controller.campaign.sampling import case_values, run_seed
from controller.campaign.spec import CampaignSpec, ControllerSpec
from controller.kinds import make_controller
from controller.missions.closed_loop import run_mission
from controller.missions.faults import SlowedActuator, StuckActuator, parameter_burst
from controller.missions.result import STATUS_COMPLETED, STATUS_PLANT_FAILURE, STATUS_TIME_LIMIT, MissionResult
from controller.modes.interface import MissionController
from plant.model import GliderModel
from plant.params import Params, parameter_specs, replace_params
from plant.simulate import CasadiPlant, Plant

STATUS_ERROR = "error"
"""Status of a run that raised (its ``error`` column holds the text)."""
STATUSES = (STATUS_COMPLETED, STATUS_TIME_LIMIT, STATUS_PLANT_FAILURE, STATUS_ERROR)
"""The values of the ``status`` column."""

KEY_COLUMNS = ("run_id", "controller")
"""Columns that identify a row."""

BURST_PARAMETER = "hydrodynamics.KM0"
"""The parameter a pitch-moment burst raises (kg: a moment of the raise times V^2)."""


@dataclass
class TaskResult:
    """What a task sends back: its row, and the run's time series if the campaign keeps them.

    Attributes
    ----------
    row : dict
        ``run_id``, ``controller``, ``seed``, ``status``, ``completed``, ``error``, every quantity by name and every
        metric of :data:`controller.campaign.metrics.METRICS`.
    series : dict of str to numpy.ndarray or None
        Every signal and log column of the run (shape (n,) each), for a run id in ``timeseries``.
    units : dict of str to str
        Units of ``series``.
    """

    row: dict[str, Any]
    series: dict[str, np.ndarray] | None = None
    units: dict[str, str] | None = None


def _with_values(params: Params, values: Mapping[str, float]) -> Params:
    """``params`` with the given ``section.key`` values (validated again)."""
    changes: dict[str, dict[str, float]] = {}
    for name, value in values.items():
        section, _, key = name.partition(".")
        changes.setdefault(section, {})[key] = value
    return replace_params(params, **changes) if changes else params


def build_controller(spec: CampaignSpec, controller: ControllerSpec,
                     values: Mapping[str, float] | None = None) -> MissionController:
    """The controller of a run (``values``: the run's quantities; None: the base set's model)."""
    known = {q.name: values[q.name] for q in spec.quantities
             if values is not None and q.is_parameter and q.known_to_controller}
    model = GliderModel(_with_values(spec.params, known))
    kind = controller.entry if controller.entry is not None else controller.kind
    return make_controller(kind, model, controller.settings, spec.plan, file=controller.file)


def close_controller(ctrl: MissionController | None) -> None:
    """Release what a controller holds outside Python (a controller FMU's instance and extracted files)."""
    close = getattr(ctrl, "close", None)
    if callable(close):
        close()


def _plant(spec: CampaignSpec, model: GliderModel, values: Mapping[str, float]) -> tuple[Plant, np.ndarray]:
    """The run's plant (with its faults) and its parameter vector outside a burst."""
    params = _with_values(spec.params, {q.name: values[q.name] for q in spec.quantities if q.is_parameter})
    p = np.array([s.value for s in parameter_specs(params)], dtype=float)
    f = f"{FAULT_PREFIX}."
    method = "rk4" if spec.integrator == "rk4" else "cvodes"
    if f"{f}pitch_burst.start" in values:
        burst = parameter_burst(model, p, BURST_PARAMETER, start=values[f"{f}pitch_burst.start"],
                                duration=values[f"{f}pitch_burst.duration"],
                                increase=values[f"{f}pitch_burst.moment_coefficient"])
        plant: Plant = CasadiPlant(model, method=method, rk4_step=spec.rk4_step, disturbance=burst,
                                  compiled=spec.compiled)
    else:
        plant = CasadiPlant(model, method=method, rk4_step=spec.rk4_step, params=p, compiled=spec.compiled)
    if f"{f}stuck_elevator.time" in values:
        plant = StuckActuator(plant, "delta_cmd", time=values[f"{f}stuck_elevator.time"],
                              value=values[f"{f}stuck_elevator.angle"])
    if f"{f}slow_piston.time" in values:
        plant = SlowedActuator(plant, "piston_speed_cmd", time=values[f"{f}slow_piston.time"],
                               fraction=values[f"{f}slow_piston.fraction"])
    return plant, p


def _status(result: MissionResult) -> str:
    if result.failed:
        return STATUS_PLANT_FAILURE
    return STATUS_COMPLETED if result.completed else STATUS_TIME_LIMIT


def fly(spec: CampaignSpec, run_id: int, controller_name: str) -> tuple[dict[str, Any], MissionResult | None]:
    """Fly one run: its row and its :class:`MissionResult` (None if the run raised).

    The run uses one BLAS thread (``threadpoolctl``), whatever the process it runs in: a
    multi-threaded BLAS adds in another order, and the last bits of a result, amplified over a
    mission, would then depend on the executor (Dask's workers start with one thread, a pool's and
    this process with one per core).
    """
    with threadpool_limits(limits=1):
        return _fly(spec, run_id, controller_name)


def _fly(spec: CampaignSpec, run_id: int, controller_name: str) -> tuple[dict[str, Any], MissionResult | None]:
    values = case_values(spec, run_id)
    seed = run_seed(spec, run_id)
    row: dict[str, Any] = {"run_id": int(run_id), "controller": controller_name, "seed": seed,
                           "status": STATUS_ERROR, "completed": False, "error": None, **values}
    row.update({name: math.nan for name in METRIC_NAMES})
    ctrl = None
    try:
        ctrl = build_controller(spec, spec.controller(controller_name), values)
        plant, p = _plant(spec, ctrl.model, values)
        f = f"{FAULT_PREFIX}."
        std = (values.get(f"{f}noise_scale", 1.0) * np.asarray(ctrl.noise_std, dtype=float)).tolist()
        result = run_mission(ctrl, plant, noise_std=std, dropout=values.get(f"{f}dropout", 0.0), seed=seed)
        result.name = controller_name
        row.update(mission_metrics(result, ctrl.model, p))
        row["status"] = _status(result)
        row["completed"] = result.completed
        row["error"] = result.status if result.failed else None
        return row, result
    except Exception as exc:  # noqa: BLE001 (a run that raises is a recorded row, never fatal to the campaign)
        text = " ".join(str(exc).split())
        row["error"] = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
        return row, None
    finally:
        close_controller(ctrl)


def run_task(spec: CampaignSpec, run_id: int, controller_name: str) -> TaskResult:
    """The task the executors run: one row, plus the time series if ``run_id`` is in ``spec.timeseries``."""
    row, result = fly(spec, run_id, controller_name)
    if result is None or run_id not in spec.timeseries:
        return TaskResult(row)
    columns = result.columns()
    return TaskResult(row, {name: np.asarray(result[name], dtype=float) for name, _ in columns},
                      dict(columns))
