"""The linear model of one mission phase: exact Jacobians at the phase's trim, zero-order hold.

The prediction states are the model's states without the horizontal position ``x`` and the energy
accumulators (they enter no state equation and nothing constrains them); the depth ``z`` stays, as
the deviation from the nominal path, for the depth envelope (and the depth set point of level
flight and hover). The constant disturbances of
:mod:`controller.disturbances` enter through ``Bd``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import scipy.signal

from controller.disturbances import DISTURBANCE_NAMES
from plant.errors import ParameterError
from plant.linearize import linearize_trim
from plant.model import GliderModel
from plant.signals import ENERGY_STATES
from plant.trim import TrimPoint

UNPREDICTED_STATES = ("x",) + tuple(s.name for s in ENERGY_STATES)
"""States the phase model leaves out: the horizontal position and the energy accumulators (neither feeds
back, nothing constrains them)."""


def prediction_states(model: GliderModel) -> tuple[str, ...]:
    """The states of the phase model: the model's states but :data:`UNPREDICTED_STATES`."""
    return tuple(n for n in model.state_names if n not in UNPREDICTED_STATES)


@dataclass(frozen=True)
class DiscreteModel:
    """ZOH-discretised affine model of one phase in deviations from its trim.

    ``dx[k+1] = A dx[k] + B du[k] + c + Bd d``, ``dy = C dx`` over the prediction states.

    Attributes
    ----------
    states, inputs : tuple of str
        Names of the prediction states (``n``) and the inputs (``nu``), the order of the vectors.
    A, B, c, Bd : numpy.ndarray
        Shapes (n, n), (n, nu), (n,), (n, nd). ``c`` is the depth travelled along the nominal
        path in one sample; ``Bd`` maps the disturbances (:data:`DISTURBANCE_NAMES`).
    x_trim, u_trim : numpy.ndarray
        Trim state over ``states`` (n,) and trim input (nu,).
    dt : float
        Sample time (s).
    """

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    c: np.ndarray
    Bd: np.ndarray
    x_trim: np.ndarray
    u_trim: np.ndarray
    dt: float

    def index(self, name: str) -> int:
        """Position of a prediction state by name."""
        return self.states.index(name)

    def restricted(self, inputs: Sequence[str]) -> DiscreteModel:
        """The model with only some of its inputs (the others held at their trim values), in the order given."""
        cols = [self.inputs.index(n) for n in inputs]
        return replace(self, inputs=tuple(inputs), B=self.B[:, cols], u_trim=self.u_trim[cols])


def disturbance_columns(A: np.ndarray, states: Sequence[str]) -> np.ndarray:
    """Continuous-time disturbance input matrix over ``states``, shape (n, 2): a pitch acceleration
    into ``q``, and a buoyancy error acting as an unseen piston offset (the columns of ``d_p`` in
    ``A``; the measured piston position itself is not moved)."""
    states = list(states)
    iq, idp = states.index("q"), states.index("d_p")
    Bd = np.zeros((len(states), len(DISTURBANCE_NAMES)))
    Bd[iq, DISTURBANCE_NAMES.index("pitch_acceleration")] = 1.0
    j = DISTURBANCE_NAMES.index("buoyancy_offset")
    Bd[:, j] = A[:, idp]
    Bd[idp, j] = 0.0
    return Bd


def discrete_model(model: GliderModel, trim: TrimPoint, dt: float,
                   elevator_side: int | None = None) -> DiscreteModel:
    """The phase model: exact Jacobians at ``trim``, ZOH at ``dt`` seconds, path drift kept.

    ``elevator_side`` (+1 diving, -1 climbing; default the trim's phase) is the side of ``delta = 0``
    the phase's elevator bound allows: a trim at zero elevator is linearised on that side.
    """
    states = prediction_states(model)
    lin = linearize_trim(model, trim, **({} if elevator_side is None else {"elevator_side": elevator_side}))
    idx = [model.state_index(n) for n in states]
    A = lin.A[np.ix_(idx, idx)]
    B = lin.B[idx, :]
    # Only the depth moves at a steady glide: it advances along the nominal path.
    drift = np.zeros(len(idx))
    drift[states.index("z")] = trim["z_dot"]
    Bd = disturbance_columns(A, states)
    nu, nd = B.shape[1], Bd.shape[1]
    Ad, Bmix, _, _, _ = scipy.signal.cont2discrete(
        (A, np.column_stack([B, drift, Bd]), np.eye(len(idx)), np.zeros((len(idx), nu + 1 + nd))), dt,
        method="zoh")
    return DiscreteModel(states=states, inputs=model.input_names, A=Ad, B=Bmix[:, :nu], c=Bmix[:, nu],
                         Bd=Bmix[:, nu + 1:], x_trim=trim.x[idx].copy(), u_trim=trim.u.copy(), dt=float(dt))


def measurement_rows(model: GliderModel, trim: TrimPoint, states: Sequence[str],
                     names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """The measured outputs as an affine map of the prediction states at a trim.

    Returns
    -------
    C : numpy.ndarray, shape (len(names), len(states))
        Exact Jacobian of the outputs ``names`` with respect to ``states`` at ``trim``.
    offset : numpy.ndarray, shape (len(names),)
        ``y_trim - C x_trim``, so that ``y = C x + offset`` to first order (exactly zero for an
        output that is a state).

    Raises
    ------
    ParameterError
        If an output depends on the input directly (the filter has no feedthrough).
    """
    lin = linearize_trim(model, trim)
    rows = [model.output_index(n) for n in names]
    cols = [model.state_index(n) for n in states]
    C = lin.C[np.ix_(rows, cols)]
    if np.any(lin.D[rows] != 0.0):
        bad = names[int(np.argmax(np.any(lin.D[rows] != 0.0, axis=1)))]
        raise ParameterError(f"the measured output '{bad}' depends on the input directly; measure a signal "
                             "without feedthrough")
    x_trim = trim.x[cols]
    return C, trim.y[rows] - C @ x_trim
