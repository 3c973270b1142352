"""The standard mission figure and summary table of closed-loop runs.

:func:`plot_missions` draws depth profile, pitch against its reference,
elevator command and angle within the phase's sign bounds, piston position
and glide speed for one or more :class:`~controller.missions.result.MissionResult`
(the first one's reference and bounds are drawn). :func:`summary_table`
formats :meth:`~controller.missions.result.MissionResult.summary` side by side.
Angles are shown in degrees (plot axes and table only).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from controller.missions.result import MissionResult
from plant.plotting import finish_figure, new_figure

TABLE_ROWS = (
    ("pitch_rms_deg", "pitch RMS error, whole mission [deg]", "{:.3f}"),
    ("pitch_rms_dive_deg", "pitch RMS error, dive [deg]", "{:.3f}"),
    ("pitch_rms_climb_deg", "pitch RMS error, climb [deg]", "{:.3f}"),
    ("glide_angle_dive_deg", "glide angle, steady dive [deg]", "{:.2f}"),
    ("glide_angle_climb_deg", "glide angle, steady climb [deg]", "{:.2f}"),
    ("speed_dive", "glide speed, steady dive [m/s]", "{:.3f}"),
    ("speed_climb", "glide speed, steady climb [m/s]", "{:.3f}"),
    ("depth_rate_dive", "depth rate, steady dive [m/s]", "{:.3f}"),
    ("depth_rate_climb", "depth rate, steady climb [m/s]", "{:.3f}"),
    ("depth_max", "deepest point [m]", "{:.2f}"),
    ("depth_envelope_violation", "depth envelope violation [m]", "{:.3f}"),
    ("elevator_sign_violation", "elevator sign violation [rad]", "{:.2e}"),
    ("elevator_angle_violation", "elevator angle violation [rad]", "{:.2e}"),
    ("elevator_cmd_rate_violation", "elevator command rate violation [rad/s]", "{:.2e}"),
    ("elevator_rate_violation", "elevator rate violation [rad/s]", "{:.2e}"),
    ("piston_speed_violation", "piston speed violation [m/s]", "{:.2e}"),
    ("piston_stroke_violation", "piston stroke violation [m]", "{:.2e}"),
    ("fit_range_time_s", "time outside the fitted hydrodynamic range [s]", "{:.1f}"),
    ("fit_range_alpha_max_deg", "largest |alpha| beyond the fitted range [deg]", "{:.1f}"),
    ("fit_range_speed_min", "lowest speed below the fitted range [m/s]", "{:.3f}"),
    ("fit_range_speed_max", "highest speed above the fitted range [m/s]", "{:.3f}"),
    ("solver_failures", "solver failures (fallback steps)", "{:d}"),
    ("solve_time_median_ms", "solve time median [ms]", "{:.3f}"),
    ("solve_time_p95_ms", "solve time p95 [ms]", "{:.3f}"),
    ("solve_time_max_ms", "solve time max [ms]", "{:.3f}"),
    ("duration", "mission duration [s]", "{:.1f}"),
    ("wall_time_s", "wall time [s]", "{:.2f}"),
)


def summary_table(results: Sequence[MissionResult]) -> str:
    """A Markdown table: one row per figure of :data:`TABLE_ROWS`, one column per run."""
    sums = [r.summary() for r in results]
    head = "| quantity | " + " | ".join(r.name for r in results) + " |"
    lines = [head, "|" + "---|" * (len(results) + 1)]
    for key, label, fmt in TABLE_ROWS:
        cells = []
        for s in sums:
            v = s.get(key)
            if v is None or (isinstance(v, float) and math.isnan(v)):
                cells.append("-")
            else:
                cells.append(fmt.format(int(v)) if "d}" in fmt else fmt.format(v))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot_missions(results: Sequence[MissionResult], path: str | Path | None = None, title: str = ""):
    """The standard five-panel mission figure; returns the figure (saved if ``path`` is given)."""
    fig, axes = new_figure(5, 1, figsize=(11, 12), sharex=True)
    first = results[0]
    deg = math.degrees(1.0)
    ax = axes[0]
    if first.depth_envelope is not None:
        top, bottom = first.depth_envelope
        ax.axhspan(bottom, bottom + 5, color="r", alpha=0.1, lw=0)
        ax.axhline(top, color="k", lw=0.5)
    for r in results:
        ax.plot(r.t, r["z"], label=r.name)
    ax.invert_yaxis()
    ax.set_ylabel("depth [m]")
    ax.legend(loc="best", fontsize=8)
    ax = axes[1]
    if "theta_ref" in first.log:  # none in a mission whose phases hold no pitch (hovers alone)
        ax.plot(first.t, first.log["theta_ref"] * deg, "k--", lw=1, label="reference")
    for r in results:
        ax.plot(r.t, r["theta"] * deg, label=r.name)
    ax.set_ylabel("pitch [deg]")
    ax.legend(loc="best", fontsize=8)
    ax = axes[2]
    ax.fill_between(first.t, first.log["elevator_low"] * deg, first.log["elevator_high"] * deg,
                    color="g", alpha=0.12, lw=0, label=f"{first.name} phase bounds")
    for i, r in enumerate(results):
        z = 3 if i == 0 else 2  # the first run (the MPC) on top
        line, = ax.plot(r.t, r["delta_cmd"] * deg, lw=0.8, label=f"{r.name} command", zorder=z)
        ax.plot(r.t, r["delta"] * deg, color=line.get_color(), lw=1.5, alpha=0.5, zorder=z)
    ax.set_ylabel("elevator [deg]")
    ax.legend(loc="best", fontsize=8)
    ax = axes[3]
    for r in results:
        ax.plot(r.t, r["d_p"] * 1e3, label=r.name)
    ax.set_ylabel("piston d_p [mm]")
    ax = axes[4]
    for r in results:
        ax.plot(r.t, r["V"], label=r.name)
    ax.set_ylabel("glide speed [m/s]")
    ax.set_xlabel("time [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    return finish_figure(fig, title, path)


def csv_name(name: str) -> str:
    """File name of a run's CSV: ``mission_<controller name, lower case, words joined by _>.csv``."""
    return f"mission_{name.lower().replace(' ', '_').replace('-', '_')}.csv"


def mission_output_names(runs: Sequence[object]) -> list[str]:
    """The files :func:`write_mission_outputs` writes for runs (or controllers) with these ``name``s."""
    return [csv_name(str(getattr(r, "name", ""))) for r in runs] + ["mission.png", "summary.md"]


def write_mission_outputs(results: Sequence[MissionResult], out: str | Path, title: str = "") -> dict[str, Path]:
    """CSV per run, the figure and the summary table (Markdown) into one directory.

    Returns the written paths by role (``csv:<name>``, ``figure``, ``summary``).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for r in results:
        paths[f"csv:{r.name}"] = r.to_csv(out / csv_name(r.name))
    plot_missions(results, out / "mission.png", title)
    paths["figure"] = out / "mission.png"
    table = summary_table(results)
    (out / "summary.md").write_text((f"# {title}\n\n" if title else "") + table + "\n", "utf-8")
    paths["summary"] = out / "summary.md"
    return paths
