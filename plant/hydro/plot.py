"""Figure of a hydrodynamic fit against its table: L, D and M vs alpha, one curve per delta."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from plant.hydro import FORCES
from plant.hydro.table import FORCE_UNITS, HydroTable

if TYPE_CHECKING:  # pragma: no cover - typing only; plant.hydro.fit imports this module
    from plant.hydro.fit import HydroFit

_FORCE_NAMES = {"L": "lift", "D": "drag", "M": "pitching moment"}


def plot_fit(fit: HydroFit, table: HydroTable, path: str | Path | None = None,
             speed: float | None = None) -> Any:
    """Plot the table against the fitted model: L, D and M vs alpha, one curve per delta.

    Parameters
    ----------
    fit : HydroFit
    table : HydroTable
    path : str or Path, optional
        If given, the figure is saved there (PNG, 120 dpi).
    speed : float, optional
        Speed (m/s) of the rows shown; default the table speed closest to 1 m/s.

    Returns
    -------
    matplotlib.figure.Figure
        Three panels; markers are table rows, lines the fitted model (its moment with the Munk moment
        that was subtracted, as the table holds it); angles in degrees.
    """
    # The object-oriented API leaves pyplot and the user's backend alone.
    from matplotlib.figure import Figure

    speeds = np.unique(table.V)
    target = 1.0 if speed is None else speed
    V = float(speeds[np.argmin(np.abs(speeds - target))])
    rows = np.isclose(table.V, V)
    deltas = np.unique(table.delta[rows])
    alpha_line = np.linspace(table.alpha[rows].min(), table.alpha[rows].max(), 100)

    fig = Figure(figsize=(12, 4), layout="constrained")
    axes = fig.subplots(1, len(FORCES))
    colors = [f"C{i % 10}" for i in range(deltas.size)]
    for ax, force in zip(axes, FORCES):
        values = getattr(table, force)
        for delta, color in zip(deltas, colors):
            sel = rows & (table.delta == delta)
            fitted = fit.predict(V, alpha_line, delta, munk=True)[FORCES.index(force)]
            ax.plot(np.degrees(table.alpha[sel]), values[sel], "o", ms=3.5, color=color)
            ax.plot(np.degrees(alpha_line), fitted, "-", lw=1.2, color=color,
                    label=f"delta = {np.degrees(delta):.0f} deg")
        ax.set_xlabel("angle of attack alpha [deg]")
        ax.set_ylabel(f"{_FORCE_NAMES[force]} {force} [{FORCE_UNITS[force]}]")
        ax.set_title(f"{force}: R^2 = {fit.r2[force]:.4f}")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(f"Fitted model (lines) vs table (markers) at V = {V:g} m/s: {Path(fit.source).name}",
                 fontsize=10)
    if path is not None:
        fig.savefig(Path(path), dpi=120)
    return fig
