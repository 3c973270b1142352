"""Steady loads of the full model at a grid of speeds, angles of attack and elevator angles.

What a steady CFD computation of the vehicle would report is the model's hydrodynamic force and
viscous moment plus the Munk moment ``(m_f3 - m_f1) v1 v3`` (potential flow about a body at
incidence), which the equations of motion carry separately (:mod:`plant.model`). Both come from
:attr:`~plant.model.GliderModel.hydro_loads`, so the tables built here are the model itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from plant.hydro.table import HydroTable
from plant.model import GliderModel


def _states(model: GliderModel, V: np.ndarray, alpha: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """States (nx, n) of steady flow at ``V``, ``alpha`` and ``delta``: body at rest in pitch, q = 0."""
    X = np.zeros((model.nx, V.size))
    X[model.state_index("v1")] = V * np.cos(alpha)
    X[model.state_index("v3")] = V * np.sin(alpha)
    if "delta" in model.state_names:
        X[model.state_index("delta")] = delta
    return X


def steady_loads(model: GliderModel, V: Any, alpha: Any, delta: Any = 0.0) -> dict[str, np.ndarray]:
    """Lift ``L`` (N), drag ``D`` (N), viscous moment ``M`` (N m) and Munk moment ``M_munk`` (N m) of the
    model in steady flow, arrays of the broadcast shape of ``V`` (m/s), ``alpha``, ``delta`` (rad)."""
    V, alpha, delta = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (V, alpha, delta)))
    shape = V.shape
    V, alpha, delta = V.ravel(), alpha.ravel(), delta.ravel()
    X = _states(model, V, alpha, delta)
    U = np.zeros((model.nu, V.size))
    F1, F3, M, munk = (np.asarray(v).ravel() for v in model.hydro_loads.map(V.size)(X, U, model.p0))
    s, c = np.sin(alpha), np.cos(alpha)
    lift, drag = F1 * s - F3 * c, -F1 * c - F3 * s
    return {"L": lift.reshape(shape), "D": drag.reshape(shape), "M": M.reshape(shape),
            "M_munk": munk.reshape(shape)}


def munk_moment(model: GliderModel, V: Any, alpha: Any) -> np.ndarray:
    """The Munk moment (N m) the model carries at speed ``V`` (m/s) and angle of attack ``alpha`` (rad)."""
    return steady_loads(model, V, alpha)["M_munk"]


def table_from_model(model: GliderModel, V: Any, alpha: Any, delta: Any = 0.0, *, munk: bool = True,
                     source: str = "<model>") -> HydroTable:
    """A steady-flow table of the model, as a CFD code would see it.

    Parameters
    ----------
    model : GliderModel
    V, alpha, delta : array_like
        1-D arrays of the rows (m/s, rad, rad), broadcast against each other.
    munk : bool, default True
        Add the Munk moment to the viscous moment (a steady CFD moment contains it).
    source : str
        Name of the table in messages.
    """
    V, alpha, delta = (a.ravel() for a in np.broadcast_arrays(*(np.asarray(a, dtype=float)
                                                                 for a in (V, alpha, delta))))
    loads = steady_loads(model, V, alpha, delta)
    M = loads["M"] + loads["M_munk"] if munk else loads["M"]
    return HydroTable.from_arrays(V, alpha, delta, loads["L"], loads["D"], M, source=source)
