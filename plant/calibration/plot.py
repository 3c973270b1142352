"""Figure of a calibration: each quantity of every segment, modelled against measured, before and after."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from plant.calibration.result import QUANTITY_NAMES, Calibration

if TYPE_CHECKING:  # pragma: no cover - typing only
    from plant.calibration.dynamic import DynamicFit

_SHOWN = {"rate": ("cm/s", 100.0), "speed": ("cm/s", 100.0), "pitch": ("deg", math.degrees(1.0))}
"""The plotted unit of each quantity and its factor from SI."""


def plot_calibration(calibration: Calibration, path: str | Path | None = None) -> Any:
    """One column per quantity: the model's value of each segment against the measured one, and their difference.

    Parameters
    ----------
    calibration : Calibration
    path : str or Path, optional
        If given, the figure is saved there (PNG, 120 dpi).

    Returns
    -------
    matplotlib.figure.Figure
        Top row: hollow markers at the starting values, filled ones at the fitted values, the line of
        equality; bottom row: the same as model minus measured over the log's time. Dives and climbs in their
        own colours; vertical speed positive down.
    """
    from matplotlib.figure import Figure

    c = calibration
    fig = Figure(figsize=(4.2 * len(c.quantities), 7.0), layout="constrained")
    grid = fig.subplots(2, len(c.quantities), squeeze=False, height_ratios=(3, 2))
    axes = grid[0]
    climb = np.array([s.climb for s in c.segments])
    hours = np.array([0.5 * (s.start + s.end) for s in c.segments]) / 3600.0
    before, after = c.rms_before, c.rms_after
    for j, (ax, low, q) in enumerate(zip(axes, grid[1], c.quantities)):
        unit, factor = _SHOWN[q]
        measured = factor * c.measured[:, j]
        for sel, color, label in ((~climb, "C0", "dives"), (climb, "C3", "climbs")):
            if not np.any(sel):
                continue
            ax.plot(measured[sel], factor * c.before[sel, j], "o", mfc="none", color=color, ms=5,
                    label=f"{label}, starting values")
            ax.plot(measured[sel], factor * c.after[sel, j], "o", color=color, ms=4, label=f"{label}, fitted")
        finite = np.concatenate([measured, factor * c.before[:, j], factor * c.after[:, j]])
        finite = finite[np.isfinite(finite)]
        lo, hi = float(finite.min()), float(finite.max())
        pad = 0.05 * (hi - lo or 1.0)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k-", lw=0.8)
        ax.set_xlabel(f"measured {QUANTITY_NAMES[q]} [{unit}]")
        ax.set_ylabel(f"model {QUANTITY_NAMES[q]} [{unit}]")
        ax.set_title(f"RMS {factor * before[q]:.3g} -> {factor * after[q]:.3g} {unit}", fontsize=10)
        ax.grid(True, alpha=0.3)
        for values, hollow in ((c.before[:, j], True), (c.after[:, j], False)):
            for sel, color in ((~climb, "C0"), (climb, "C3")):
                low.plot(hours[sel], factor * (values[sel] - c.measured[sel, j]), "o", color=color,
                         mfc="none" if hollow else color, ms=5 if hollow else 4)
        low.axhline(0.0, color="k", lw=0.8)
        low.set_xlabel("segment's mid-time [h]")
        low.set_ylabel(f"model - measured [{unit}]")
        low.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(f"Steady segments of {Path(c.source).name}: model against log, fitting {', '.join(c.names)}",
                 fontsize=10)
    if path is not None:
        fig.savefig(Path(path), dpi=120)
    return fig


def plot_dynamic(fit: DynamicFit, path: str | Path | None = None, windows: int = 4) -> Any:
    """The logged pitch of the first ``windows`` transitions against the simulations before and after the fit.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per transition, time from its start (s), pitch in degrees.
    """
    from matplotlib.figure import Figure

    shown = fit.windows[:windows]
    fig = Figure(figsize=(3.6 * len(shown), 3.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(shown), sharey=True))
    j = fit.quantities.index("pitch")
    deg = math.degrees(1.0)
    for ax, (start, end) in zip(axes, shown):
        sel = (fit.t > start) & (fit.t <= end)
        t = fit.t[sel] - start
        ax.plot(t, deg * fit.measured[sel, j], ".", color="0.6", ms=2, label="log")
        ax.plot(t, deg * fit.before[sel, j], "--", color="C1", lw=1.2, label="starting values")
        ax.plot(t, deg * fit.after[sel, j], "-", color="C0", lw=1.2, label="fitted")
        ax.set_xlabel(f"time from {start / 3600:.2f} h [s]")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("pitch [deg]")
    axes[0].legend(fontsize=7, loc="best")
    rms = (deg * fit.rms_before["pitch"], deg * fit.rms_after["pitch"])
    fig.suptitle(f"Transitions of {Path(fit.source).name}: pitch RMS {rms[0]:.3g} -> {rms[1]:.3g} deg, fitting "
                 f"{', '.join(fit.names)}", fontsize=10)
    if path is not None:
        fig.savefig(Path(path), dpi=120)
    return fig
