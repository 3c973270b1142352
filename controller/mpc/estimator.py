"""Steady-state Kalman filter with disturbance augmentation (offset-free output feedback).

The filter runs on the phase's discrete affine model (deviations from its trim)
augmented with the constant disturbances ``d`` of :mod:`controller.disturbances`::

    x[k+1] = A x[k] + B u[k] + c + B_d d[k],    d[k+1] = d[k],    y[k] = C x[k] + y_0 + v[k]

- ``pitch_acceleration`` (rad/s^2): an unmodelled pitch acceleration, entering the pitch rate ``q``;
- ``buoyancy_offset`` (m): a buoyancy / trim error expressed as an equivalent piston offset,
  entering the velocities and pitch rate as a piston displacement would.

Two disturbances for the two measurements whose steady values the model does not
reproduce by itself (depth rate and pitch; the pitch rate is zero in any steady
glide, and the piston and elevator positions follow their commands exactly): at a
steady state the innovations then vanish, which makes the pitch tracking
offset-free. A third one (e.g. a depth-rate offset) would make the augmented model
undetectable.

The measured outputs are the settings' measurement set: any model output, as the exact
Jacobian ``C`` of the outputs at the phase trim and the offset ``y_0`` (zero for an output that
is a state). The gain is the steady-state solution of ``control.dlqe`` on the phase's
linear model. The time update can use the nonlinear model's one-sample map
instead of the linear one (``step`` argument of the filter): the large
transients at a phase change then do not show up as spurious disturbance
estimates; but the steady state is then no longer exactly offset-free, since
the MPC predicts with the linear model (measured: ~0.1 deg under a 1.6 N m
moment, against < 1e-6 deg with the linear time update). The measurement
update is the filtered (current) form ``x_hat = x_pred + M (y - C x_pred - y_0)`` with
``M = P C' (C P C' + R)^-1`` (``P`` the a-priori covariance), so the controller
acts on the estimate of the current sample.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from controller.mpc.ordered import matvec
from plant.errors import SolverError


@dataclass(frozen=True)
class FilterModel:
    """The augmented model and steady-state gain of one phase.

    Attributes
    ----------
    A, B, c, Bd, C : numpy.ndarray
        Shapes (n, n), (n, nu), (n,), (n, nd), (ny, n); deviations from ``x_trim``, ``u_trim``
        (``C`` maps absolute states to outputs).
    y_offset : numpy.ndarray
        ``y = C x + y_offset`` to first order, shape (ny,) (zero for outputs that are states).
    x_trim, u_trim : numpy.ndarray
        Operating point, shapes (n,), (nu,).
    M : numpy.ndarray
        Filter gain on the augmented state ``(x, d)``, shape (n + nd, ny).
    P : numpy.ndarray
        Steady-state a-priori covariance of the augmented state, shape (n + nd, n + nd).
    R : numpy.ndarray
        Measurement-noise covariance, shape (ny, ny).
    held : tuple of int
        States the filter holds at the trim (:func:`held_states`).
    """

    A: np.ndarray
    B: np.ndarray
    c: np.ndarray
    Bd: np.ndarray
    C: np.ndarray
    y_offset: np.ndarray
    x_trim: np.ndarray
    u_trim: np.ndarray
    M: np.ndarray
    P: np.ndarray
    R: np.ndarray
    held: tuple[int, ...] = ()
    _partial: dict[bytes, np.ndarray] = field(default_factory=dict, compare=False, repr=False)

    def gain(self, available: np.ndarray) -> np.ndarray:
        """The gain on the measurements that are ``available`` (boolean mask, shape (ny,)), shape
        (n + nd, available.sum()): ``P C_a' (C_a P C_a' + R_a)^-1`` with the steady-state ``P`` (a
        sensor dropout corrects with the others and predicts the rest)."""
        if available.all():
            return self.M
        key = available.tobytes()
        if key not in self._partial:
            nd = self.Bd.shape[1]
            Ca = np.hstack([self.C[available], np.zeros((int(available.sum()), nd))])
            Ra = self.R[np.ix_(available, available)]
            self._partial[key] = self.P @ Ca.T @ np.linalg.inv(Ca @ self.P @ Ca.T + Ra) if available.any() \
                else np.zeros((self.P.shape[0], 0))
        return self._partial[key]


def filter_model(A: np.ndarray, B: np.ndarray, c: np.ndarray, Bd: np.ndarray, C: np.ndarray,
                 y_offset: np.ndarray, x_trim: np.ndarray, u_trim: np.ndarray, process_std: np.ndarray,
                 measurement_std: np.ndarray) -> FilterModel:
    """Steady-state gain of the disturbance-augmented model.

    Parameters
    ----------
    process_std : array_like, shape (n + nd,)
        Per-sample standard deviation of the noise on each state and disturbance.
    measurement_std : array_like, shape (ny,)

    Raises
    ------
    SolverError
        If the augmented model is not detectable from the measurements.
    """
    import control  # deferred: the settings import this package's light modules

    n, nd = A.shape[0], Bd.shape[1]
    Aa = np.block([[A, Bd], [np.zeros((nd, n)), np.eye(nd)]])
    Ca = np.hstack([C, np.zeros((C.shape[0], nd))])
    Qn = np.diag(np.asarray(process_std, dtype=float) ** 2)
    Rn = np.diag(np.asarray(measurement_std, dtype=float) ** 2)
    held = held_states(A, C)
    keep = np.array([i for i in range(n + nd) if i not in held])
    try:
        _, Pk, _ = control.dlqe(Aa[np.ix_(keep, keep)], np.eye(keep.size), Ca[:, keep], Qn[np.ix_(keep, keep)], Rn)
    except (ValueError, np.linalg.LinAlgError, control.ControlArgument) as exc:
        raise SolverError("no steady-state Kalman filter for the disturbance model with these noise levels "
                          f"('estimator.measurements', 'estimator.process_noise'): {exc}") from None
    P = np.zeros((n + nd, n + nd))
    P[np.ix_(keep, keep)] = np.asarray(Pk)
    M = P @ Ca.T @ np.linalg.inv(Ca @ P @ Ca.T + Rn)
    return FilterModel(A, B, c, Bd, C, np.asarray(y_offset, dtype=float), x_trim, u_trim, M, P, Rn, held)


def held_states(A: np.ndarray, C: np.ndarray) -> tuple[int, ...]:
    """States the filter cannot estimate and need not: nothing measures them, no other state depends on
    them, and they do not decay (a hover's surge speed: quadratic drag has no linear damping at rest).
    The filter holds them at the trim."""
    n = A.shape[0]
    return tuple(i for i in range(n) if abs(A[i, i]) >= 1.0 - 1e-9 and not np.any(np.delete(A[:, i], i))
                 and not np.any(C[:, i]))


class DisturbanceKalmanFilter:
    """The running estimate; the phase model is switched with :meth:`set_model`.

    The estimate is kept in absolute units, so it carries over a phase change.

    Parameters
    ----------
    model : FilterModel
    x0 : numpy.ndarray
        Initial absolute state (n,).
    step : callable, optional
        ``step(x, u) -> x_next`` (absolute, shapes (n,), (nu,) -> (n,)): the nonlinear one-sample
        map for the time update; the disturbance is added through ``Bd``. Defaults to the linear model.
    """

    def __init__(self, model: FilterModel, x0: np.ndarray,
                 step: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None) -> None:
        self.model = model
        self.step = step
        self.reset(x0)

    def reset(self, x0: np.ndarray) -> None:
        """Start from the absolute state ``x0`` with zero disturbance."""
        self.x_pred = np.asarray(x0, dtype=float).copy()
        self.d_pred = np.zeros(self.model.Bd.shape[1])
        self.x_hat = self.x_pred.copy()
        self.d_hat = self.d_pred.copy()

    def set_model(self, model: FilterModel) -> None:
        self.model = model

    def correct(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measurement update with the absolute measurement ``y`` (ny,); a non-finite entry is a sensor
        dropout, corrected for by the other measurements only. Returns ``(x_hat, d_hat)``."""
        m = self.model
        available = np.isfinite(y)
        n = m.A.shape[0]
        if available.all():
            innovation = y - matvec(m.C, self.x_pred) - m.y_offset
            gain = matvec(m.M, innovation)
        else:
            innovation = (y - matvec(m.C, self.x_pred) - m.y_offset)[available]
            gain = matvec(m.gain(available), innovation)
        self.x_hat = self.x_pred + gain[:n]
        if m.held:
            held = list(m.held)
            self.x_hat[held] = m.x_trim[held]
        self.d_hat = self.d_pred + gain[n:]
        return self.x_hat, self.d_hat

    def predict(self, u: np.ndarray) -> None:
        """Time update with the applied absolute input ``u`` (nu,)."""
        m = self.model
        u = np.asarray(u, dtype=float)
        if self.step is not None:
            self.x_pred = self.step(self.x_hat, u) + m.Bd @ self.d_hat
        else:
            dx = self.x_hat - m.x_trim
            self.x_pred = m.x_trim + matvec(m.A, dx) + matvec(m.B, u - m.u_trim) + m.c + matvec(m.Bd, self.d_hat)
        self.d_pred = self.d_hat.copy()
