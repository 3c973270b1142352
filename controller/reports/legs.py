"""Per-leg figures of a mission plan's runs: the summary table, its CSV, and the mission figure.

:func:`leg_summaries` cuts a :class:`~controller.missions.result.MissionResult` at its logged leg changes
and reports per leg (SI units, angles in degrees, energies in Wh):

* ``duration`` (s) and ``distance`` (m over ground, horizontal);
* ``depth_error_rms`` / ``depth_error_max`` (m) against the leg's depth, over the samples its kind counts
  as its depth hold (:meth:`controller.modes.mode.LegKind.depth_hold`; inspect: after the first
  :data:`controller.modes.legs.LEVEL_SETTLE_TIME` s; hover: from when it settled), else NaN;
* ``pitch_error_rms_deg`` against the phase's pitch set point (glides and level flight);
* ``energy_Wh`` (all loads) and ``energy_Wh_per_km`` (NaN over less than :data:`MIN_DISTANCE` m);
* ``pumped_out_L`` (ballast water pumped out), ``piston_travel_mm`` and ``piston_reversals`` (changes
  of the piston's direction by more than :data:`REVERSAL_STEP` each: chatter shows here);
* ``solver_failures`` (steps on a fallback; the baselines have none).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from itertools import pairwise
from pathlib import Path

import numpy as np

from controller.missions.plan import MissionPlan
from controller.missions.result import MissionResult, rms
from controller.modes.legs import leg_kind
from controller.modes.phases import Phase
from controller.reports.mission import csv_name
from plant.files import atomic_file
from plant.plotting import finish_figure, new_figure

MIN_DISTANCE = 10.0
"""m: below this distance a leg's energy per km is not given."""
REVERSAL_STEP = 1e-4
"""m: a change of the piston's direction counts once it has moved this far back."""
J_PER_WH = 3600.0

COLUMNS = (
    ("leg", "", "{:d}"), ("kind", "", "{}"), ("controller", "", "{}"), ("start", "s", "{:.1f}"),
    ("duration", "s", "{:.1f}"), ("distance", "m", "{:.1f}"), ("depth_error_rms", "m", "{:.3f}"),
    ("depth_error_max", "m", "{:.3f}"), ("pitch_error_rms_deg", "deg", "{:.2f}"), ("energy_Wh", "Wh", "{:.3f}"),
    ("energy_Wh_per_km", "Wh/km", "{:.2f}"), ("pumped_out_L", "L", "{:.3f}"), ("piston_travel_mm", "mm", "{:.1f}"),
    ("piston_reversals", "", "{:d}"), ("solver_failures", "", "{:d}"),
)
"""The per-leg figures: ``(name, unit, format)``."""


def reversals(position: np.ndarray, step: float = REVERSAL_STEP) -> int:
    """Changes of direction of a trajectory, each counted once it has moved ``step`` back from its extreme."""
    position = np.asarray(position, dtype=float)
    if position.size == 0:
        return 0
    count, direction, extreme = 0, 0, float(position[0])
    for p in position:
        if direction == 0:
            if abs(p - extreme) > step:
                direction, extreme = (1 if p > extreme else -1), p
        elif direction * (p - extreme) > 0:
            extreme = p
        elif direction * (extreme - p) > step:
            count += 1
            direction, extreme = -direction, p
    return count


def leg_summaries(result: MissionResult, plan: MissionPlan) -> list[dict[str, float | int | str]]:
    """One dict per leg the run reached, keys :data:`COLUMNS` (see the module docstring)."""
    if "leg" not in result.log:
        raise ValueError("the run has no leg log: it is not a mission plan's")
    leg = result.log["leg"].astype(int)
    t, Ts = result.t, result.sample_time
    piston = result.model.params.piston if result.model is not None else None
    area = 2.0 * math.pi * piston.radius ** 2 if piston is not None else math.nan
    out: list[dict[str, float | int | str]] = []
    edges = np.flatnonzero(np.diff(np.r_[-1, leg, -1]) != 0)
    for a, b in pairwise(edges):
        index = int(leg[a])
        spec = plan.legs[index]
        sel = slice(a, b)
        z, x = result["z"][sel], result["x"][sel]
        held = leg_kind(spec.kind).depth_hold(spec, t[sel], z, result["z_dot"][sel])
        error = z[held] - spec["depth"] if held.any() else np.zeros(0)
        pitch_ref = result.log.get("theta_ref", np.full(t.size, math.nan))[sel]  # none: no phase holds a pitch
        has_ref = np.isfinite(pitch_ref)
        pitch_err = (result["theta"][sel] - pitch_ref)[has_ref]
        energy = result["E_total"]
        spent = float(energy[min(int(b), energy.size - 1)] - energy[a]) / J_PER_WH
        distance = float(abs(x[-1] - x[0])) if b - a > 1 else 0.0
        d_p = result["d_p"][a:min(b + 1, t.size)]
        moves = np.diff(d_p)
        fallback = result.log.get("fallback")
        out.append({
            "leg": index, "kind": spec.kind, "controller": result.name, "start": float(t[a]),
            "duration": float((b - a) * Ts), "distance": distance,
            "depth_error_rms": rms(error), "depth_error_max": float(np.max(np.abs(error))) if error.size else math.nan,
            "pitch_error_rms_deg": math.degrees(rms(pitch_err)),
            "energy_Wh": spent,
            "energy_Wh_per_km": spent / (distance / 1000.0) if distance >= MIN_DISTANCE else math.nan,
            "pumped_out_L": float(np.sum(np.maximum(-moves, 0.0)) * area * 1000.0),
            "piston_travel_mm": float(np.sum(np.abs(moves)) * 1000.0),
            "piston_reversals": reversals(d_p),
            "solver_failures": int(np.count_nonzero(fallback[sel] > 0)) if fallback is not None else 0,
        })
    return out


def _cell(value: float | str, fmt: str) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "-"
    return fmt.format(value)


def leg_table(rows: Sequence[dict[str, float | int | str]]) -> str:
    """The per-leg summaries as a Markdown table, one row per leg and controller."""
    head = [f"{name} [{unit}]" if unit else name for name, unit, _ in COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(COLUMNS)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[name], fmt) for name, _, fmt in COLUMNS) + " |")
    return "\n".join(lines)


def write_leg_csv(rows: Sequence[dict[str, float | int | str]], path: str | Path) -> Path:
    """The per-leg summaries as CSV, a header ``name [unit]`` per column."""
    path = Path(path)
    with atomic_file(path, newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow([f"{name} [{unit}]" if unit else name for name, unit, _ in COLUMNS])
        for row in rows:
            values = [row[name] for name, _, _ in COLUMNS]
            writer.writerow(["" if isinstance(v, float) and math.isnan(v) else v for v in values])
    return path


_PANELS = (("z", "depth [m]", 1.0), ("theta", "pitch [deg]", math.degrees(1.0)),
           ("delta", "elevator [deg]", math.degrees(1.0)), ("thrust", "thrust [N]", 1.0),
           ("d_p", "piston d_p [mm]", 1000.0), ("V", "speed [m/s]", 1.0), ("E_total", "energy [Wh]", 1 / J_PER_WH))


def plot_plan_missions(results: Sequence[MissionResult], plan: MissionPlan, path: str | Path | None = None,
                       title: str = ""):
    """Depth, pitch, elevator, thrust, piston, speed and energy of the runs, the first run's legs shaded;
    returns the figure (saved if ``path`` is given)."""
    fig, axes = new_figure(len(_PANELS), 1, figsize=(11, 15), sharex=True)
    first = results[0]
    leg = first.log["leg"].astype(int)
    edges = np.flatnonzero(np.diff(np.r_[-1, leg, -1]) != 0)
    for a, b in pairwise(edges):
        kind = plan.legs[int(leg[a])].kind
        t0, t1 = first.t[a], first.t[b - 1] + first.sample_time
        for ax in axes:
            ax.axvspan(t0, t1, color=leg_kind(kind).colour, alpha=0.08, lw=0)
        axes[0].text(0.5 * (t0 + t1), 0.02, kind, transform=axes[0].get_xaxis_transform(), ha="center",
                     va="bottom", fontsize=8)
    for ax, (name, label, scale) in zip(axes, _PANELS):
        for i, r in enumerate(results):
            if name in r.state_names or name in r.output_names:  # the first run (the MPC) on top
                ax.plot(r.t, r[name] * scale, lw=1.2 if i == 0 else 0.8, label=r.name, zorder=3 if i == 0 else 2)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    deg = math.degrees(1.0)
    if "theta_ref" in first.log:
        axes[1].plot(first.t, first.log["theta_ref"] * deg, "k--", lw=0.8, label="set point")
    if first.depth_envelope is not None:
        axes[0].axhline(first.depth_envelope[0], color="k", lw=0.5)
    axes[0].invert_yaxis()
    axes[0].legend(loc="lower right", fontsize=8)
    axes[1].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    return finish_figure(fig, title, path, dpi=100)


PHASE_NAMES = {int(p): p.name.lower() for p in Phase}
"""Names of the logged phase values."""


def plan_output_names(names: Sequence[str]) -> list[str]:
    """The files :func:`write_plan_outputs` writes for runs of controllers with these names."""
    return [csv_name(name) for name in names] + ["mission.png", "legs.csv", "summary.md"]


def write_plan_outputs(results: Sequence[MissionResult], plan: MissionPlan, out: str | Path,
                       title: str = "") -> list[dict[str, float | int | str]]:
    """A CSV per run, the figure, the per-leg CSV and the summary (Markdown) into ``out``; returns the
    per-leg summaries of every run, run by run."""
    out = Path(out)
    rows = [row for r in results for row in leg_summaries(r, plan)]
    for r in results:
        r.to_csv(out / csv_name(r.name))
    plot_plan_missions(results, plan, out / "mission.png", title)
    write_leg_csv(rows, out / "legs.csv")
    status = "\n".join(f"- {r.name}: {r.status}" for r in results)
    text = (f"# {title}\n\n" if title else "") + status + "\n\n" + leg_table(rows) + "\n"
    with atomic_file(out / "summary.md") as handle:
        handle.write(text)
    return rows
