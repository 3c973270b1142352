"""The elevator-effect study (the source paper's figs 13-15).

At one net buoyancy (one piston displacement) the HTAUV is released from its
steady glide with the elevator at 0, the elevator then held at 0 and at several
deflections: positive (trailing edge down) while diving, negative while surfacing.
(A slow start -- a level glide at 0.1 m/s, or rest -- sinks the vehicle at up to
90 deg of incidence first; where the Munk moment outweighs the cross-flow moment
there -- as for the geometry's twin-hull vehicle with the whole Munk moment kept in
separated flow, ``hydrodynamics.KMsep = 0`` -- it settles in a deep stall, a steady
descent at about 45 deg of incidence where the elevator has no authority, instead
of the glide.) The study
records pitch, glide speed and depth over time and the final values, so the
paper's finding -- larger pitch, glide speed and depth with the elevator
deflected -- comes out of the model rather than being assumed.

With ``from_rest=True`` each run has the paper's own set-up instead: the vehicle is suspended at
rest with neutral buoyancy and the piston is driven at its speed limit to the displacement, the
elevator held at its deflection from the start. For a vehicle that pitches over into the glide, the glide
it ends in is the same.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plant.errors import ParameterError
from plant.model import GliderModel
from plant.simulate import SimulationResult, simulate
from plant.trim import steady_glide

DEFAULT_DEFLECTIONS_DEG = (0.0, 5.0, 10.0, 15.0)
CLIMB_START_DEPTH = 300.0
"""Depth (m) the climbs start from, deep enough not to surface within the default 300 s."""


@dataclass(frozen=True)
class StudyRun:
    """One run of the study: phase, elevator angle (rad) and the simulation."""

    climb: bool
    elevator: float
    result: SimulationResult

    def final(self) -> dict[str, float]:
        """Final pitch (rad), glide angle (rad), speed (m/s), depth (m) and depth change (m)."""
        r = self.result
        return {"climb": self.climb, "elevator": self.elevator, "theta": float(r["theta"][-1]),
                "zeta": float(r["zeta"][-1]), "V": float(r["V"][-1]), "z": float(r["z"][-1]),
                "depth_change": float(r["z"][-1] - r["z"][0]), "alpha": float(r["alpha"][-1])}


def piston_run_in(model: GliderModel, t: np.ndarray, target: float) -> np.ndarray:
    """Piston speed command of each interval ``[t_k, t_k+1)`` (m/s), shape (n,): the speed limit toward
    ``target`` (m) from the neutral position, the last interval's share so that the piston stops there."""
    start = model.rest_state()[model.state_index("d_p")]
    vmax = model.actuator("piston_speed_cmd").high
    dt = np.diff(t, append=t[-1] + 1.0)
    travelled = np.minimum(vmax * (t - t[0]), abs(target - start))
    step = np.clip(abs(target - start) - travelled, 0.0, vmax * dt) / dt
    return np.sign(target - start) * step


def run_study(model: GliderModel, *, piston: float = 0.05,
              deflections_deg: Sequence[float] = DEFAULT_DEFLECTIONS_DEG, duration: float = 300.0,
              dt: float = 1.0, from_rest: bool = False) -> list[StudyRun]:
    """Dive and climb at ``+-piston`` with the elevator at each ``+-deflection``.

    Parameters
    ----------
    model : GliderModel
        A model with an elevator and a piston (the htauv; the Slocum-like glider has neither).
    piston : float
        Piston displacement magnitude (m): ``+piston`` dives, ``-piston`` climbs.
    deflections_deg : sequence of float
        Elevator magnitudes (deg), applied positive while diving and negative while climbing.
    duration, dt : float
        Length of each run and output sample time (s).
    from_rest : bool, default False
        Start suspended at rest with neutral buoyancy and drive the piston at its speed limit to
        ``+-piston`` (the paper's set-up), instead of from the zero-elevator steady glide at ``+-piston``.

    Returns
    -------
    list of StudyRun
        Dives first, then climbs, each in the order of ``deflections_deg``.
    """
    elevator = model.params.elevator
    if elevator is None or model.params.piston is None:
        lacks = ", ".join(f"no {name}" for name, section in (("elevator", elevator), ("piston", model.params.piston))
                          if section is None)
        raise ParameterError("the elevator study needs an elevator and a piston; "
                             f"'{model.params.name}' is of kind '{model.kind}' ({lacks})")
    lo, hi = model.actuator_state_bounds["d_p"]
    if not 0 < piston <= min(hi, -lo):
        raise ParameterError(f"The 'piston' argument must be in (0, {min(hi, -lo)}] m. Got {piston!r} instead.")
    max_deg = math.degrees(elevator.max_angle)
    for d in deflections_deg:
        if not (math.isfinite(d) and 0 <= d <= max_deg):
            raise ParameterError(f"Elevator deflections must be in [0, {max_deg:.4g}] deg. Got {d!r} instead.")
    if not (math.isfinite(duration) and duration > 0 and math.isfinite(dt) and 0 < dt <= duration):
        raise ParameterError(f"Need 0 < dt <= duration. Got dt = {dt!r}, duration = {duration!r} instead.")
    t = np.arange(0.0, duration + dt / 2, dt)
    runs = []
    for climb in (False, True):
        sign = -1.0 if climb else 1.0
        for deg in deflections_deg:
            delta = sign * math.radians(deg)
            depth = CLIMB_START_DEPTH if climb else 0.0
            U = np.zeros((t.size, model.nu))
            U[:, model.input_index("delta_cmd")] = delta
            if from_rest:
                x0 = model.rest_state(depth)
                x0[model.state_index("delta")] = delta
                U[:, model.input_index("piston_speed_cmd")] = piston_run_in(model, t, sign * piston)
            else:
                x0 = steady_glide(model, piston=sign * piston, elevator=0.0, climb=climb, depth=depth).x.copy()
                x0[model.state_index("delta")] = delta
            result = simulate(model, x0, t, U)
            runs.append(StudyRun(climb, delta, result))
    return runs


def summary_rows(runs: Sequence[StudyRun]) -> list[dict[str, float]]:
    """The final values of every run (SI units)."""
    return [run.final() for run in runs]


def format_table(runs: Sequence[StudyRun]) -> str:
    """A plain-text table of final values, angles in degrees."""
    head = f"{'phase':<6} {'elevator':>9} {'pitch':>8} {'glide':>8} {'alpha':>7} {'speed':>7} {'depth':>8} {'dz':>8}"
    units = f"{'':<6} {'[deg]':>9} {'[deg]':>8} {'[deg]':>8} {'[deg]':>7} {'[m/s]':>7} {'[m]':>8} {'[m]':>8}"
    lines = [head, units]
    for row in summary_rows(runs):
        lines.append(f"{'climb' if row['climb'] else 'dive':<6} {math.degrees(row['elevator']) + 0.0:9.1f} "
                     f"{math.degrees(row['theta']):8.2f} {math.degrees(row['zeta']):8.2f} "
                     f"{math.degrees(row['alpha']):7.2f} {row['V']:7.3f} {row['z']:8.1f} {row['depth_change']:8.1f}")
    return "\n".join(lines)


def plot_study(runs: Sequence[StudyRun], path: str | Path | None = None):
    """Pitch, glide speed and depth over time, dive (left) and climb (right). Returns the figure."""
    from plant.plotting import finish_figure, new_figure

    fig, axes = new_figure(3, 2, figsize=(11, 8), sharex=True)
    for run in runs:
        col = 1 if run.climb else 0
        r = run.result
        label = f"elevator {math.degrees(run.elevator) + 0.0:+.0f} deg"  # + 0.0 turns -0 into 0
        axes[0, col].plot(r.t, np.degrees(r["theta"]), label=label)
        axes[1, col].plot(r.t, r["V"], label=label)
        axes[2, col].plot(r.t, r["z"], label=label)
    for col, title in enumerate(("dive (elevator >= 0)", "climb (elevator <= 0)")):
        axes[0, col].set_title(title)
        axes[0, col].set_ylabel("pitch [deg]")
        axes[1, col].set_ylabel("glide speed [m/s]")
        axes[2, col].set_ylabel("depth [m]")
        axes[2, col].invert_yaxis()
        axes[2, col].set_xlabel("time [s]")
        axes[0, col].legend(fontsize=8)
        for ax in axes[:, col]:
            ax.grid(True, alpha=0.3)
    return finish_figure(fig, "Elevator effect at equal net buoyancy", path, dpi=120)
