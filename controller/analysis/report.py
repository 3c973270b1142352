"""Report files of the analysis of a trim point (steady glide, level flight, hover): Markdown, JSON and
PNG figures.

:func:`write_report` writes, into one directory,

* ``analysis.md`` -- trim, mode table, the actuators' authority (where an input has none, as the
  elevator at rest), controllability/observability with the modes lost, transfer functions, margins
  table and a summary of the stability map;
* ``analysis.json`` -- the same numbers (SI units; complex numbers as
  ``[re, im]`` or split ``*_real``/``*_imag`` fields; NaN as ``null``, infinities
  as the strings ``"inf"``/``"-inf"``, so the file is strict JSON);
* ``bode.png`` -- Bode diagrams of the three transfer functions;
* ``poles.png`` -- pole-zero maps of the transfer functions with the open- and
  LQR closed-loop eigenvalues;
* ``stability_map.png`` -- damping ratio of the least-damped eigenvalue over
  glide angle and speed, dive and climb, with the zero-deflection glides.

Transfer functions that are identically zero and loops that do not pass through the vehicle (an
input without authority) are listed with the reason, not plotted or given numbers.

Angles are shown in degrees in the Markdown and on the plot axes only.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from controller.analysis import GlideFamily, StabilityMap, TrimAnalysis, at_rest, bode_data, pole_zero
from controller.analysis.tolerances import clean_eigenvalue, spectral_scale
from plant.plotting import new_figure

REPORT_FILES = ("analysis.md", "analysis.json", "bode.png", "poles.png", "stability_map.png")
"""Files written by :func:`write_report` (the map figure only when maps are given)."""


def _jsonable(value: Any) -> Any:
    """Recursively convert numpy values; NaN -> None, +-inf -> "inf"/"-inf"."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return None
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v
    if isinstance(value, complex):
        return [_jsonable(value.real), _jsonable(value.imag)]
    return value


def report_data(analysis: TrimAnalysis, maps: Sequence[StabilityMap] = (),
                families: Sequence[GlideFamily] = ()) -> dict:
    """Everything of the report as one JSON-ready mapping."""
    data = analysis.to_dict()
    data["stability_maps"] = [m.to_dict() for m in maps]
    data["zero_deflection_glides"] = [f.to_dict() for f in families]
    return _jsonable(data)


# ------------------------------------------------------------------ Markdown
def _num(v: float, fmt: str = ".4g") -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return format(v + 0.0, fmt)  # + 0.0: no "-0"


def _eig(lam: complex, scale: float) -> str:
    """An eigenvalue, pole or zero (1/s) without its round-off relative to the spectral ``scale`` of its
    model (:func:`~controller.analysis.tolerances.clean_eigenvalue`): ``"-0.9358 ± 0.6133j"``."""
    lam = clean_eigenvalue(lam, scale)
    re = lam.real + 0.0  # + 0.0: no "-0"
    if lam.imag > 0.0:
        return f"{re:.4g} ± {lam.imag:.4g}j"
    return f"{re:.4g}"


def _scale(analysis: TrimAnalysis) -> float:
    return spectral_scale(analysis.lin.A, analysis.lin.dt)


def mode_table(analysis: TrimAnalysis) -> str:
    """The mode table in Markdown."""
    lines = ["| mode | eigenvalue [1/s] | ω_n [rad/s] | damping ratio | τ [s] | period [s] | dominant states (share) |",
             "|---|---|---|---|---|---|---|"]
    scale = _scale(analysis)
    for m in analysis.modes:
        shares = ", ".join(f"{n} {m.participation[n]:.2f}" for n in m.dominant)
        lines.append(f"| {m.name} | {_eig(m.eigenvalue, scale)} | {_num(m.natural_frequency)} "
                     f"| {_num(m.damping, '.3f')} | {_num(m.time_constant)} | {_num(m.period)} | {shares} |")
    return "\n".join(lines)


def margins_table(analysis: TrimAnalysis) -> str:
    """The loop-margin table in Markdown."""
    lines = [("| loop | broken at | gain margin [dB] | phase margin [deg] | delay margin [s] | \\|S\\|max "
              "| ω_gc [rad/s] | ω_pc [rad/s] | closed loop stable |"),
             "|---|---|---|---|---|---|---|---|---|"]
    for label, m in analysis.margins.items():
        lines.append(f"| {label} | {m.input} | {_num(m.gain_margin_db, '.3g')} | {_num(m.phase_margin_deg, '.1f')} "
                     f"| {_num(m.delay_margin_s, '.3g')} | {_num(m.sensitivity_peak, '.3f')} "
                     f"| {_num(m.gain_crossover, '.3g')} | {_num(m.phase_crossover, '.3g')} "
                     f"| {'yes' if m.closed_loop_stable else 'NO'} |")
    return "\n".join(lines)


def _rank_rows(tests, scale: float) -> list[str]:
    rows = ["| test | signals | rank | condition | σ_min | missing eigenvalues (PBH) | modes lost |",
            "|---|---|---|---|---|---|---|"]
    for t in tests:
        missing = "; ".join(f"λ={_eig(m['eigenvalue'], scale)} ×{m['count']} ({', '.join(m['states'])})"
                            for m in t.missing) or "none"
        rows.append(f"| {t.kind} | {', '.join(t.signals)} | {t.rank}/{t.n} | {_num(t.condition, '.3g')} "
                    f"| {_num(t.sigma_min, '.3g')} | {missing} | {t.lost_text()} |")
    return rows


_TITLES = {"glide": "a steady {what}", "level": "level flight", "hover": "a hover"}
"""Markdown title of each trim kind."""


def trim_title(trim) -> str:
    """``"a steady dive"``, ``"level flight"`` or ``"a hover"``."""
    return _TITLES.get(trim.kind, "a trim point").format(what="climb" if trim.climb else "dive")


def _trim_rows(analysis: TrimAnalysis) -> list[str]:
    trim, lin = analysis.trim, analysis.lin
    model = trim.model
    rows = ["| quantity | value |", "|---|---|"]
    if trim.kind != "glide":
        rows.append(f"| depth z | {trim['z']:.4g} m |")
    rows += [f"| glide angle ζ | {math.degrees(trim['zeta']) + 0.0:.3f} deg |",
             f"| speed V | {trim['V']:.4g} m/s |",
             f"| pitch θ | {math.degrees(trim['theta']) + 0.0:.3f} deg |",
             f"| angle of attack α | {math.degrees(trim['alpha']) + 0.0:.3f} deg |",
             f"| depth rate | {trim['z_dot'] + 0.0:.4g} m/s |",
             f"| net buoyancy m_0 | {trim['m_0'] + 0.0:.4g} kg |"]
    for s in lin.states[6:]:
        value = trim[s.name]
        shown = f"{math.degrees(value) + 0.0:.3f} deg" if s.unit == "rad" else f"{value + 0.0:.4g} {s.unit}"
        rows.append(f"| {s.description} ({s.name}) | {shown} |")
    if trim.kind != "glide":
        rows += [f"| {sig.description} ({sig.name}) | {trim[sig.name] + 0.0:.4g} {sig.unit} |"
                 for sig in model.outputs if sig.name.startswith("P_")]
    return rows + [f"| trim residual | {trim.residual:.2g} |"]


def _map_summary(m: StabilityMap) -> str:
    ok = m.feasible
    what = "climb" if m.climb else "dive"
    if not ok.any():
        return f"- {what}: no steady glide on the grid"
    i, j = np.unravel_index(np.nanargmin(m.damping), m.damping.shape)
    unstable = int(np.sum(m.eigenvalue.real[ok] >= 0))  # least_damped's eigenvalues carry no round-off
    return (f"- {what}: {int(ok.sum())} of {ok.size} grid points have a steady glide; least damping ratio "
            f"{m.damping[i, j]:.3f} (λ = {_eig(m.eigenvalue[i, j], abs(m.eigenvalue[i, j]))} 1/s) at "
            f"{math.degrees(m.glide_angles[i]):.1f} deg, {m.speeds[j]:.3g} m/s; {unstable} unstable point(s)")


def _family_summary(f: GlideFamily) -> str:
    what = "climb" if f.climb else "dive"
    if f.glide_angles.size == 0:
        return f"- {what}, {f.label}: no steady glide"
    k = int(np.nanargmin(f.damping))
    return (f"- {what}, {f.label}: {f.glide_angles.size} glides from {math.degrees(f.glide_angles.min()):.1f} to "
            f"{math.degrees(f.glide_angles.max()):.1f} deg ({f.speeds.min():.3g}..{f.speeds.max():.3g} m/s); "
            f"least damping ratio {f.damping[k]:.3f} at {math.degrees(f.glide_angles[k]):.1f} deg")


def markdown(analysis: TrimAnalysis, maps: Sequence[StabilityMap] = (), families: Sequence[GlideFamily] = (),
             figures: Sequence[str] = ()) -> str:
    """The Markdown report."""
    trim, lin = analysis.trim, analysis.lin
    model = trim.model
    lines = [f"# Linear analysis of {trim_title(trim)} — {model.params.name}", "", "## Trim point", ""]
    lines += _trim_rows(analysis)
    rest = (" At rest there is no flow over the hull: surge and heave have no damping (drift) and the pitch "
            "oscillation is the undamped pendulum of the gravity moment." if at_rest(lin) else "")
    lines += ["", "## Modes", "",
              ("Participation factors from the left and right eigenvectors. The path states x, z and the "
               "integrating actuators have a structural zero eigenvalue each." + rest), "",
              mode_table(analysis), ""]
    notes = analysis.authority_notes()
    if notes:
        lines += ["## Actuator authority", ""] + [f"- {n[0].upper()}{n[1:]}" for n in notes] + [""]
    lines += ["## Controllability and observability", "",
              ("Kalman matrices of the scaled model (states balanced, inputs to unit columns, time by the norm of A; "
               "condition = σ_max/σ_rank, σ_min relative to σ_max); PBH test for the eigenvalues an input "
               "set cannot move or a measurement set cannot see, and the modes so lost (\"k of (...)\": modes "
               "sharing an eigenvalue of which only combinations are reachable)."), ""]
    lines += _rank_rows(analysis.controllability + [analysis.observability], _scale(analysis))
    lines += ["", "## Transfer functions", "",
              "| transfer function | poles [1/s] | zeros [1/s] | DC gain |", "|---|---|---|---|"]
    scale = _scale(analysis)
    for name, tf in analysis.transfer_functions.items():
        pz = pole_zero(tf)
        poles = ", ".join(_eig(p, scale) for p in pz["poles"] if clean_eigenvalue(p, scale).imag >= 0)
        zeros = ", ".join(_eig(z, scale) for z in pz["zeros"] if clean_eigenvalue(z, scale).imag >= 0) or "none"
        lines.append(f"| {name} | {poles} | {zeros} | {_num(pz['dc_gain'].real, '.4g')} |")
    if analysis.absent_transfer_functions:
        lines += [""] + [f"- {name}: {why} (no frequency response)"
                         for name, why in analysis.absent_transfer_functions.items()]
    lqr = analysis.lqr
    where = ("the pitch actuator input" if trim.kind == "glide"
             else "each input in use in turn (" + ", ".join(analysis.inputs) + ")")
    design = (f"The LQR is continuous-time on states {', '.join(lqr.states)} and inputs {', '.join(lqr.inputs)} "
              "with diagonal Q and R (Bryson's rule)." if lqr is not None
              else f"No LQR: {analysis.lqr_failure}.")
    lines += ["", "## Loop margins", "",
              (f"State feedback `du = -K dx`, loop broken at {where} with every other feedback closed. {design} "
               "A gain margin below 0 dB is the factor by which the gain may fall."), "",
              margins_table(analysis), ""]
    if analysis.absent_loops:
        lines += [f"- {label} at {u}: {why}" for label, (u, why) in analysis.absent_loops.items()] + [""]
    if maps or families:
        lines += ["## Stability map", "",
                  ("Least-damped eigenvalue of the pitch and velocity dynamics (with the elevator servo of the "
                   "htauv; structural zeros excluded) at each steady glide. On the grid the glide angle and speed "
                   "are fixed and the pitch actuator (elevator, or the Slocum's sliding mass) is deflected as the "
                   "glide needs; the zero-deflection glides hold it at 0, which leaves one free quantity, so they "
                   "form a curve swept over the buoyancy actuator."), ""]
        lines += [_map_summary(m) for m in maps] + [_family_summary(f) for f in families] + [""]
    if figures:
        lines += ["## Figures", ""] + [f"![{Path(f).stem}]({Path(f).name})" for f in figures] + [""]
    return "\n".join(lines)


# ------------------------------------------------------------------- figures
def _note_figure(analysis: TrimAnalysis, path: str | Path, text: str) -> Path:
    """A figure that says, in words, why it has nothing to plot."""
    fig, axes = new_figure(1, 1, figsize=(6, 2.5), squeeze=False)
    axes[0, 0].axis("off")
    axes[0, 0].text(0.5, 0.5, f"{trim_title(analysis.trim)}: {text}", ha="center", va="center", wrap=True)
    fig.savefig(path, dpi=110)
    return Path(path)


def plot_bode(analysis: TrimAnalysis, path: str | Path) -> Path:
    """Bode diagrams (``control.frequency_response`` data) of the transfer functions."""
    tfs = analysis.transfer_functions
    if not tfs:
        return _note_figure(analysis, path, "no transfer function: every one is identically zero")
    fig, axes = new_figure(2, len(tfs), figsize=(4.2 * len(tfs), 6), sharex=True, squeeze=False)
    for k, (name, tf) in enumerate(tfs.items()):
        data = bode_data(tf)
        axes[0, k].semilogx(data["omega"], data["magnitude_db"])
        axes[1, k].semilogx(data["omega"], data["phase_deg"])
        axes[0, k].set_title(name, fontsize=10)
        axes[1, k].set_xlabel("frequency [rad/s]")
        for ax in axes[:, k]:
            ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel("magnitude [dB]")
    axes[1, 0].set_ylabel("phase [deg]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return Path(path)


def plot_poles(analysis: TrimAnalysis, path: str | Path) -> Path:
    """Pole-zero maps of the transfer functions and the open/closed-loop eigenvalues."""
    tfs = analysis.transfer_functions
    fig, axes = new_figure(1, len(tfs) + 1, figsize=(4.2 * (len(tfs) + 1), 4), squeeze=False)
    for ax, (name, tf) in zip(axes[0], tfs.items()):
        pz = pole_zero(tf)
        ax.plot(pz["poles"].real, pz["poles"].imag, "x", ms=8, label="poles")
        ax.plot(pz["zeros"].real, pz["zeros"].imag, "o", mfc="none", ms=8, label="zeros")
        ax.set_title(name, fontsize=10)
    ax = axes[0, -1]
    eig = np.array([m.eigenvalue for m in analysis.modes])
    eig = np.concatenate([eig, eig[eig.imag > 0].conj()])
    ax.plot(eig.real, eig.imag, "x", ms=8, label="open loop")
    if analysis.lqr is not None:
        cl = analysis.lqr.closed_loop_poles
        ax.plot(cl.real, cl.imag, "+", ms=10, label="LQR closed loop")
    ax.set_title("eigenvalues", fontsize=10)
    for ax in axes[0]:
        ax.axvline(0.0, color="k", lw=0.6)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("real [1/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[0, 0].set_ylabel("imaginary [1/s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return Path(path)


def plot_stability_map(maps: Sequence[StabilityMap], families: Sequence[GlideFamily],
                       path: str | Path, point: tuple[float, float, bool] | None = None) -> Path:
    """Damping ratio of the least-damped eigenvalue over glide angle and speed, one panel per map.

    ``point`` = (glide angle rad, speed m/s, climb) marks the analysed glide.
    """
    fig, axes = new_figure(1, len(maps), figsize=(5.5 * len(maps), 4.5), squeeze=False)
    finite = [m.damping[m.feasible] for m in maps] + [f.damping for f in families]
    values = np.concatenate([v.ravel() for v in finite]) if finite else np.array([])
    values = values[np.isfinite(values)]
    vmin, vmax = (float(values.min()), float(values.max())) if values.size else (0.0, 1.0)
    if vmax - vmin < 1e-6:
        vmin, vmax = vmin - 0.05, vmax + 0.05
    image = None
    for ax, m in zip(axes[0], maps):
        angles = np.degrees(m.glide_angles)
        if m.feasible.any():
            image = ax.pcolormesh(angles, m.speeds, np.ma.masked_invalid(m.damping).T, shading="nearest",
                                  vmin=vmin, vmax=vmax, cmap="viridis")
        for f in families:
            if f.climb == m.climb and f.glide_angles.size:
                ax.plot(np.degrees(f.glide_angles), f.speeds, "-", color="0.3", lw=1)
                image = ax.scatter(np.degrees(f.glide_angles), f.speeds, c=f.damping, vmin=vmin, vmax=vmax,
                                   cmap="viridis", edgecolors="k", s=30, label=f.label)
                ax.legend(fontsize=8, loc="upper left")
        if point is not None and point[2] == m.climb:
            ax.plot(math.degrees(point[0]), point[1], "r*", ms=14)
        shown = [angles] + [np.degrees(f.glide_angles) for f in families if f.climb == m.climb]
        lo, hi = min(a.min() for a in shown if a.size), max(a.max() for a in shown if a.size)
        ax.set_xlim(lo - 1, hi + 1)
        ax.set_title(f"{'climb' if m.climb else 'dive'}: least damping ratio (blank: no steady glide)", fontsize=10)
        ax.set_xlabel("glide angle |ζ| [deg]")
        ax.set_ylabel("speed [m/s]")
        ax.grid(True, alpha=0.3)
    if image is not None:
        fig.colorbar(image, ax=axes[0].tolist(), label="damping ratio")
    fig.savefig(path, dpi=110)
    return Path(path)


# -------------------------------------------------------------------- writer
def write_report(analysis: TrimAnalysis, out_dir: str | Path, *, maps: Sequence[StabilityMap] = (),
                 families: Sequence[GlideFamily] = ()) -> dict[str, Path]:
    """Write the Markdown report, the JSON file and the PNG figures.

    Parameters
    ----------
    analysis : TrimAnalysis
    out_dir : str or Path
        Created if missing.
    maps, families : sequences
        Stability maps and zero-deflection glide families; without them no map figure is written.

    Returns
    -------
    dict of str to Path
        ``{"markdown", "json", "bode", "poles"[, "stability_map"]}``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"bode": plot_bode(analysis, out / "bode.png"), "poles": plot_poles(analysis, out / "poles.png")}
    if maps:
        trim = analysis.trim
        point = (abs(trim["zeta"]), trim["V"], trim.climb) if trim.kind == "glide" else None
        paths["stability_map"] = plot_stability_map(maps, families, out / "stability_map.png", point)
    paths["json"] = out / "analysis.json"
    paths["json"].write_text(json.dumps(report_data(analysis, maps, families), indent=1, allow_nan=False) + "\n",
                             encoding="utf-8")
    paths["markdown"] = out / "analysis.md"
    figures = [paths[k].name for k in ("bode", "poles", "stability_map") if k in paths]
    paths["markdown"].write_text(markdown(analysis, maps, families, figures), encoding="utf-8")
    return paths
