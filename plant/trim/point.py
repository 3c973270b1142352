"""A trim point of the model (steady glide, level flight or hover), addressed by signal name."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from plant.model import GliderModel

TRIM_RESIDUAL_TOL = 1e-9
"""Largest accepted rate of the velocity, attitude and actuator states at a trim point."""


@dataclass(frozen=True)
class TrimPoint:
    """One steady glide.

    Attributes
    ----------
    x : numpy.ndarray
        State, shape (nx,), in the model's state order (SI units).
    u : numpy.ndarray
        Input holding the glide, shape (nu,).
    y : numpy.ndarray
        Outputs, shape (ny,).
    residual : float
        Largest absolute rate of the velocity, attitude and actuator states.
    climb : bool
        True for a climb (net buoyancy negative), False for a dive (and for level flight and hover).
    kind : {"glide", "level", "hover"}
        A steady glide, propelled level flight (:func:`plant.trim.steady_level`) or hover
        (:func:`plant.trim.hover`).
    """

    model: GliderModel
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    residual: float
    climb: bool
    kind: str = "glide"

    def __getitem__(self, name: str) -> float:
        """A state, input or output by name, e.g. ``trim["alpha"]``."""
        m = self.model
        if name in m.output_names:
            return float(self.y[m.output_index(name)])
        if name in m.state_names:
            return float(self.x[m.state_index(name)])
        if name in m.input_names:
            return float(self.u[m.input_index(name)])
        raise KeyError(f"unknown signal '{name}'; expected one of: "
                       f"{', '.join(dict.fromkeys(m.output_names + m.state_names + m.input_names))}")

    def as_dict(self) -> dict[str, float]:
        """``{name: value}`` of every state, input and output (SI units), plus the residual."""
        m = self.model
        out = {n: float(v) for n, v in zip(m.state_names, self.x)}
        out.update({n: float(v) for n, v in zip(m.output_names, self.y)})
        out.update({n: float(v) for n, v in zip(m.input_names, self.u)})
        out["residual"] = self.residual
        out["climb"] = self.climb
        return out
