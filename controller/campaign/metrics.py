"""The metrics of one campaign run, from its :class:`~controller.missions.result.MissionResult` (SI units).

:data:`METRICS` lists them with units; :func:`mission_metrics` computes them. Limit and envelope
violations, dropouts and solver failures are those of :meth:`MissionResult.summary`; the others:

- ``pitch_rms`` (and per phase), ``pitch_error_max``: true pitch against the phase's reference (rad);
- ``elevator_travel``: total angle the elevator swept, sum of |delta change| (rad); ``elevator_rate_max``
  and ``elevator_rate_rms``: of its rate (rad/s);
- ``piston_travel``: total distance the piston moved (m);
- ``pumping_energy``: hydrostatic work of the buoyancy engine, pumping water out against the pressure
  at depth: the sum over samples of ``rho g max(z, 0) * 2 pi r^2 * max(-delta d_p, 0)`` (J; the plant's
  density, gravity and piston radius, both hulls);
- ``energy_buoyancy``, ``energy_total``: electric energy the buoyancy engine, and all loads, spent (J;
  the plant's energy outputs, the pump's efficiency and the hotel load included);
- ``time_outside_fitted_range``: time (s) at an angle of attack or speed outside the range the
  controller model's hydrodynamic coefficients were fitted over (``hydrodynamics.fit_alpha_max``,
  ``fit_speed_min``, ``fit_speed_max``; :meth:`MissionResult.fitted_range`);
- ``wall_time``: the run's wall time (s): the one metric that differs between two runs of a case.
"""

from __future__ import annotations

import math

import numpy as np

from controller.missions.result import MissionResult, rms
from controller.modes.phases import GLIDE_PHASES
from plant.model import GliderModel

METRICS: tuple[tuple[str, str], ...] = (
    ("duration", "s"),
    ("steps", "-"),
    ("pitch_rms", "rad"),
    ("pitch_rms_dive", "rad"),
    ("pitch_rms_climb", "rad"),
    ("pitch_error_max", "rad"),
    ("depth_envelope_violation", "m"),
    ("depth_max", "m"),
    ("elevator_travel", "rad"),
    ("elevator_rate_max", "rad/s"),
    ("elevator_rate_rms", "rad/s"),
    ("elevator_sign_violation", "rad"),
    ("elevator_angle_violation", "rad"),
    ("elevator_rate_violation", "rad/s"),
    ("elevator_cmd_rate_violation", "rad/s"),
    ("piston_travel", "m"),
    ("piston_speed_violation", "m/s"),
    ("piston_stroke_violation", "m"),
    ("pumping_energy", "J"),
    ("energy_buoyancy", "J"),
    ("energy_total", "J"),
    ("solver_failures", "-"),
    ("dropouts", "-"),
    ("time_outside_fitted_range", "s"),
    ("glide_angle_dive", "rad"),
    ("glide_angle_climb", "rad"),
    ("speed_dive", "m/s"),
    ("speed_climb", "m/s"),
    ("wall_time", "s"),
)
"""``(name, SI unit)`` of every metric column, in row order."""

METRIC_NAMES: tuple[str, ...] = tuple(n for n, _ in METRICS)

TIMING = ("wall_time",)
"""Metrics that measure the machine, not the run: left out when two datasets are compared."""

_FROM_SUMMARY = ("depth_envelope_violation", "depth_max", "elevator_sign_violation", "elevator_angle_violation",
                 "elevator_rate_violation", "elevator_cmd_rate_violation", "piston_speed_violation",
                 "piston_stroke_violation", "duration", "steps")


def mission_metrics(result: MissionResult, model: GliderModel, plant_params: np.ndarray) -> dict[str, float]:
    """Every metric of :data:`METRICS` for one run (NaN where a phase never came).

    Parameters
    ----------
    result : MissionResult
        A mission controller's run (complete or ended early).
    model : GliderModel
        The plant's model (its parameter names locate density, gravity and piston radius).
    plant_params : numpy.ndarray, shape (n_params,)
        The plant's parameter vector outside any burst.
    """
    summary = result.summary()
    out = {name: math.nan for name in METRIC_NAMES}
    for name in _FROM_SUMMARY:
        out[name] = float(summary[name])
    Ts = result.sample_time
    err = result.pitch_error()
    phase = result.log["phase"].astype(int)
    out["pitch_rms"] = rms(err)
    out["pitch_error_max"] = float(np.max(np.abs(err[np.isfinite(err)]), initial=0.0))
    for ph in GLIDE_PHASES:
        out[f"pitch_rms_{ph.name.lower()}"] = rms(err[phase == int(ph)])
    delta = result["delta"]
    elevator_steps = np.abs(np.diff(delta))
    out["elevator_travel"] = float(np.sum(elevator_steps))
    out["elevator_rate_max"] = float(np.max(elevator_steps, initial=0.0) / Ts)
    out["elevator_rate_rms"] = rms(elevator_steps / Ts)
    d_p = result["d_p"]
    out["piston_travel"] = float(np.sum(np.abs(np.diff(d_p))))
    p = {name: float(plant_params[model.parameter_index(name)])
         for name in ("environment.rho", "environment.g", "piston.radius")}
    area = 2.0 * math.pi * p["piston.radius"] ** 2
    pressure = p["environment.rho"] * p["environment.g"] * np.maximum(result["z"][:-1], 0.0)
    out["pumping_energy"] = float(np.sum(pressure * area * np.maximum(-np.diff(d_p), 0.0)))
    out["solver_failures"] = float(summary.get("solver_failures", 0))
    out["dropouts"] = float(summary.get("dropouts", 0))
    out["energy_buoyancy"] = float(result["E_buoyancy"][-1] - result["E_buoyancy"][0])
    out["energy_total"] = float(result["E_total"][-1] - result["E_total"][0])
    out["time_outside_fitted_range"] = float(summary["fit_range_time_s"])
    for name in ("dive", "climb"):
        if f"glide_angle_{name}_deg" in summary:
            out[f"glide_angle_{name}"] = math.radians(summary[f"glide_angle_{name}_deg"])
            out[f"speed_{name}"] = float(summary[f"speed_{name}"])
    out["wall_time"] = float(result.wall_time)
    return out
