"""Exact linearisation of the glide model with CasADi Jacobians.

At a steady glide the velocities, pitch and actuators are constant while the
position ``(x, z)`` moves along a straight line; those two states do not enter
the dynamics, so the linear model's ``x`` and ``z`` are deviations from the
nominal straight glide path. :func:`linearize` refuses a point whose other
state rates are not zero (it is no equilibrium) unless ``affine=True`` asks for
the first-order Taylor form ``dx/dt = A dx + B du + c``.

The Jacobian ``casadi.Function`` is built once per model and reused, so sweeps
over many trim points are cheap.

The elevator drag ``KD_delta |delta|`` (``elevator.drag_form = "abs"``) has a kink at ``delta = 0``.
There the derivative the phase-constrained controller sees is the one-sided derivative on the side
its phase allows (``delta >= 0`` diving, ``<= 0`` climbing, as the seed recommends): at
``delta = 0`` :func:`linearize` takes that side's branch of ``|delta|``
(:attr:`~plant.model.GliderModel.f_side`), ``elevator_side`` (+1, -1) or, by default, the side of the
glide's phase from the sign of its net buoyancy (heavy: diving, +1). Elsewhere, and for the smooth
``"square"`` form, the Jacobian is the ordinary one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import casadi as ca
import numpy as np
import scipy.signal

from plant.errors import LinearizationError, ParameterError
from plant.model import GliderModel, Signal, SignalNames
from plant.signals import PATH_STATES
from plant.validate import check_positive

EQUILIBRIUM_TOL = 1e-8
"""Largest state rate (other than the path states x, z) accepted at an equilibrium."""



@dataclass(frozen=True)
class LinearModel(SignalNames):
    """``dx/dt = A dx + B du + c``, ``dy = C dx + D du`` in deviations from ``(x0, u0, y0)``.

    For a discrete model (``dt`` set) ``dx[k+1] = A dx[k] + B du[k] + c``.

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        Shapes (nx, nx), (nx, nu), (ny, nx), (ny, nu).
    c : numpy.ndarray
        Affine term, shape (nx,); zero at an equilibrium.
    x0, u0, y0 : numpy.ndarray
        Operating point (SI units).
    states, inputs, outputs : tuple of Signal
    dt : float or None
        Sample time (s) of a discrete model, None for continuous time.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    c: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    states: tuple[Signal, ...]
    inputs: tuple[Signal, ...]
    outputs: tuple[Signal, ...]
    dt: float | None = None

    def to_statespace(self):
        """A ``control.StateSpace`` with named states, inputs and outputs (ignores ``c``)."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, self.dt if self.dt is not None else 0,
                          states=list(self.state_names), inputs=list(self.input_names),
                          outputs=list(self.output_names))

    def discretize(self, dt: float) -> LinearModel:
        """Zero-order-hold discretisation at sample time ``dt`` (s), affine term included."""
        if self.dt is not None:
            raise LinearizationError("the model is already discrete")
        check_positive("dt", dt, "seconds")
        nu = self.B.shape[1]
        Bc = np.column_stack([self.B, self.c])
        Ad, Bd, _, _, _ = scipy.signal.cont2discrete((self.A, Bc, self.C, np.zeros((self.C.shape[0], nu + 1))),
                                                     dt, method="zoh")
        return replace(self, A=Ad, B=Bd[:, :nu], c=Bd[:, nu], dt=float(dt))

    def select(self, states: Sequence[str] | None = None, inputs: Sequence[str] | None = None,
               outputs: Sequence[str] | None = None) -> LinearModel:
        """A model restricted to some states, inputs and outputs (by name, in the given order).

        Dropping a state is exact only when no kept state depends on it (as for ``x``); this is
        checked and refused otherwise.
        """
        si = _indices(self.state_names, states, "state")
        ii = _indices(self.input_names, inputs, "input")
        oi = _indices(self.output_names, outputs, "output")
        dropped = [i for i in range(len(self.states)) if i not in si]
        coupled = [i for i in dropped if si and np.any(self.A[si, i])]
        if coupled:
            coupling = float(np.abs(self.A[np.ix_(si, coupled)]).max())
            raise LinearizationError(f"cannot drop states {[self.state_names[i] for i in coupled]}: kept states "
                                     f"depend on them (A coupling {coupling:.3g})")
        if dropped and np.abs(self.C[np.ix_(oi, dropped)]).max() > 0:
            raise LinearizationError("cannot drop states that the kept outputs measure")
        return replace(self, A=self.A[np.ix_(si, si)], B=self.B[np.ix_(si, ii)], C=self.C[np.ix_(oi, si)],
                       D=self.D[np.ix_(oi, ii)], c=self.c[si], x0=self.x0[si], u0=self.u0[ii], y0=self.y0[oi],
                       states=tuple(self.states[i] for i in si), inputs=tuple(self.inputs[i] for i in ii),
                       outputs=tuple(self.outputs[i] for i in oi))


def _indices(names: tuple[str, ...], wanted: Sequence[str] | None, what: str) -> list[int]:
    if wanted is None:
        return list(range(len(names)))
    out = []
    for w in wanted:
        if w not in names:
            raise ParameterError(f"unknown {what} '{w}'; expected one of: {', '.join(names)}")
        out.append(names.index(w))
    return out


ELEVATOR_SIDES = (1, -1)
"""Values of ``elevator_side``: the side of ``delta = 0`` a phase allows (+1 diving, -1 climbing)."""


@lru_cache(maxsize=32)
def jacobian_function(model: GliderModel, side: int = 0) -> ca.Function:
    """``(x, u, p) -> (A, B, C, D, f, h)``: exact Jacobians of ``f`` and ``h``, built once per model.

    With ``side`` (+1 or -1) the Jacobian at ``delta = 0`` is that side's (:attr:`GliderModel.f_side`).
    """
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", model.n_params)
    f = model.f_side(x, u, p, side) if side else model.f(x, u, p)
    h = model.h(x, u, p)
    return ca.Function("linearization", [x, u, p],
                       [ca.jacobian(f, x), ca.jacobian(f, u), ca.jacobian(h, x), ca.jacobian(h, u), f, h],
                       ["x", "u", "p"], ["A", "B", "C", "D", "f", "h"])


def elevator_side_at(model: GliderModel, x0: np.ndarray, u0: np.ndarray, pv: np.ndarray,
                     elevator_side: int | None) -> int:
    """The side of ``delta = 0`` whose one-sided derivative :func:`linearize` takes (0: none needed)."""
    if elevator_side is not None and elevator_side not in ELEVATOR_SIDES:
        raise ParameterError(f"The 'elevator_side' argument must be +1 (diving: delta >= 0), -1 (climbing: "
                             f"delta <= 0) or None. Got {elevator_side!r} instead.")
    if "delta" not in model.state_names or model.drag_form != "abs":
        return 0
    if elevator_side is not None:
        return int(elevator_side)
    m_0 = float(model.output(x0, u0, pv)[model.output_index("m_0")])
    return 1 if m_0 > 0 else (-1 if m_0 < 0 else 0)


def linearize(model: GliderModel, x0: np.ndarray, u0: np.ndarray, *, p: np.ndarray | None = None,
              affine: bool = False, tol: float = EQUILIBRIUM_TOL, elevator_side: int | None = None) -> LinearModel:
    """Linearise the model at ``(x0, u0)``.

    Parameters
    ----------
    model : GliderModel
    x0 : array_like, shape (nx,)
    u0 : array_like, shape (nu,)
    p : array_like, shape (n_params,), optional
        Defaults to ``model.p0``.
    affine : bool, default False
        Keep the drift ``c = f(x0, u0)`` and accept a non-equilibrium point.
    tol : float
        Equilibrium tolerance on the rates of every state but ``x`` and ``z``.
    elevator_side : {+1, -1}, optional
        At ``delta = 0`` with the elevator drag on ``|delta|``: the side whose one-sided derivative to
        take (+1: ``delta >= 0``, diving; -1: climbing). Default: the phase of the glide, from the sign
        of its net buoyancy (neither at zero net buoyancy: the mean of the two sides).

    Returns
    -------
    LinearModel

    Raises
    ------
    LinearizationError
        If ``(x0, u0)`` is not an equilibrium and ``affine`` is False.
    """
    x0 = np.asarray(x0, dtype=float).ravel()
    u0 = np.asarray(u0, dtype=float).ravel()
    if x0.size != model.nx or u0.size != model.nu:
        raise ParameterError(f"x0 must have {model.nx} entries and u0 {model.nu}. "
                             f"Got {x0.size} and {u0.size} instead.")
    pv = model.p0 if p is None else np.asarray(p, dtype=float).ravel()
    side = elevator_side_at(model, x0, u0, pv, elevator_side)
    A, B, C, D, f, h = (np.asarray(v) for v in jacobian_function(model, side)(x0, u0, pv))
    f = f.ravel()
    c = f.copy()
    path = [model.state_index(n) for n in PATH_STATES if n in model.state_names]
    c[path] = 0.0
    rate = np.abs(c)
    if not affine and rate.max() > tol:
        worst = int(np.argmax(rate))
        raise LinearizationError(
            f"({'x0, u0'}) is not an equilibrium: d{model.state_names[worst]}/dt = {f[worst]:.3g} "
            f"{model.states[worst].unit}/s (tolerance {tol:g}); trim first, or pass affine=True for the "
            "first-order Taylor form")
    if not affine:
        c = np.zeros_like(c)
    return LinearModel(A, B, C, D, c, x0, u0, h.ravel(), model.states, model.inputs, model.outputs)


def linearize_trim(model: GliderModel, trim, **kwargs) -> LinearModel:
    """Linearise at a :class:`~plant.trim.TrimPoint`; at ``delta = 0`` on its phase's side (climb: -1)."""
    kwargs.setdefault("elevator_side", -1 if trim.climb else 1)
    return linearize(model, trim.x, trim.u, **kwargs)
