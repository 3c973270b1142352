"""Time histories of a run, looked up by signal name, and their CSV form."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from plant.model import GliderModel, SignalNames
from plant.simulate.excursion import FittedRangeExcursion, fitted_range_excursion
from plant.tables import write_columns_csv


def signal_history(names: SignalNames, t: np.ndarray, x: np.ndarray, u: np.ndarray, y: np.ndarray,
                   name: str) -> np.ndarray | None:
    """The column of ``t``, an output, a state or an input by name (in that order), or None.

    ``x``, ``u``, ``y`` have shapes (n, nx), (n, nu), (n, ny) in the order of ``names``' states,
    inputs and outputs.
    """
    if name == "t":
        return t
    if name in names.output_names:
        return y[:, names.output_names.index(name)]
    if name in names.state_names:
        return x[:, names.state_names.index(name)]
    if name in names.input_names:
        return u[:, names.input_names.index(name)]
    return None


def signal_columns(names: SignalNames) -> list[tuple[str, str]]:
    """``(name, unit)`` of time, the states, the inputs and the outputs that are not states."""
    cols = [("t", "s")] + [(s.name, s.unit) for s in names.states] + [(s.name, s.unit) for s in names.inputs]
    cols += [(s.name, s.unit) for s in names.outputs if s.name not in names.state_names]
    return cols


def unknown_signal(names: SignalNames, name: str, extra: tuple[str, ...] = ()) -> KeyError:
    """The ``KeyError`` of a look-up by an unknown name, listing the names there are."""
    known = dict.fromkeys(names.output_names + names.state_names + names.input_names + extra)
    return KeyError(f"unknown signal '{name}'; expected t or one of: {', '.join(known)}")


@dataclass
class SimulationResult:
    """Time histories of one run.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times (s), shape (n,).
    x : numpy.ndarray
        States at the sample times, shape (n, nx).
    u : numpy.ndarray
        Inputs held from ``t[k]`` to ``t[k+1]``, shape (n, nu) (the last row repeats the one before).
    y : numpy.ndarray
        Outputs at the sample times, shape (n, ny).
    surfaced : bool
        True if the run ended early because the vehicle reached the surface.
    """

    model: GliderModel
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    surfaced: bool = False
    meta: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        """Time history of an output, state or input by name, shape (n,)."""
        found = signal_history(self.model, self.t, self.x, self.u, self.y, name)
        if found is None:
            raise unknown_signal(self.model, name)
        return found

    @property
    def columns(self) -> list[tuple[str, str]]:
        """``(name, unit)`` of every CSV column: time, states, inputs, then outputs not already states."""
        return signal_columns(self.model)

    def to_csv(self, path: str | Path) -> Path:
        """Write the run as CSV with a header ``name [unit]``, SI units. Returns the path."""
        return write_columns_csv(path, self.columns, self.__getitem__)

    @property
    def fitted_range(self) -> FittedRangeExcursion:
        """Time spent, and the largest |alpha| and extreme speeds reached, outside the range the
        hydrodynamic coefficients were fitted over (:mod:`plant.simulate.excursion`)."""
        return fitted_range_excursion(self.model.params, self.t, self["alpha"], self["V"])

    def final(self) -> dict[str, float]:
        """The last sample of every state, input and output, by name."""
        return {name: float(self[name][-1]) for name, _ in self.columns}

    def plot(self, path: str | Path | None = None, *, label: str = "", fig: Any = None) -> Any:
        """Standard multi-panel figure: depth, pitch, speed, angle of attack, elevator, piston/buoyancy.

        Passing the ``fig`` of an earlier call overlays this run on it. Returns the figure.
        """
        from plant.plotting import plot_runs

        fig = plot_runs([(label, self)], fig=fig)
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig
