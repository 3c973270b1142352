"""Figures of the toolkit: the standard figure of a glide run, and :func:`new_figure` for all.

Figures are made as :class:`matplotlib.figure.Figure` objects, not through pyplot, so plotting never
changes the caller's backend or keeps figures alive in pyplot's registry; they save with
``fig.savefig`` and display in notebooks as usual.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from matplotlib.figure import Figure

if TYPE_CHECKING:
    from plant.simulate import SimulationResult


def new_figure(nrows: int, ncols: int, *, figsize: tuple[float, float], **subplots: Any) -> tuple[Figure, Any]:
    """A figure and its grid of axes, ``Figure(figsize).subplots(nrows, ncols, **subplots)``."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **subplots)


def finish_figure(fig: Figure, title: str = "", path: str | Path | None = None, dpi: int = 110) -> Figure:
    """Give ``fig`` its title (if any) and a tight layout, and save it to ``path`` (if given) at ``dpi``."""
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig


def plot_runs(runs: Sequence[tuple[str, SimulationResult]], fig: Figure | None = None, title: str = "") -> Figure:
    """Plot one or more :class:`~plant.simulate.SimulationResult` on the standard six panels (the vehicle's
    :attr:`~plant.params.vehicles.Vehicle.plot_panels`).

    Parameters
    ----------
    runs : sequence of (label, SimulationResult)
    fig : matplotlib.figure.Figure, optional
        A figure from an earlier call to draw on.
    title : str
        Figure title.
    """
    model = runs[0][1].model
    panels = model.vehicle.plot_panels
    if fig is None:
        fig, _ = new_figure(3, 2, figsize=(11, 8), sharex=True)
    axes = fig.axes
    for label, res in runs:
        for ax, (name, ylabel, scale) in zip(axes, panels):
            ax.plot(res.t, res[name] * scale, label=label or None)
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
    axes[0].invert_yaxis()
    for ax in axes[-2:]:
        ax.set_xlabel("time [s]")
    if any(label for label, _ in runs):
        axes[0].legend(loc="best", fontsize=8)
    return finish_figure(fig, title)
