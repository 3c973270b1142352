"""Open-loop simulation of the glide model with CasADi integrators.

:func:`simulate` integrates ``xdot = f(x, u, p)`` over a time grid with the
input held constant between grid points (zero-order hold), given as a table, a
constant, or a callable ``u(t, x)`` evaluated at each grid point (feedback).
A run ends early, flagged ``surfaced``, when the vehicle reaches the surface
while rising (depth <= 0 and depth rate < 0) after the start.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from plant import interrupts
from plant.errors import ParameterError, SolverError
from plant.model import GliderModel
from plant.simulate.result import SimulationResult
from plant.simulate.steps import DEFAULT_ATOL, DEFAULT_RTOL, integrator
from plant.validate import check_positive, check_vector

InputSpec = np.ndarray | Callable[[float, np.ndarray], np.ndarray]


LEVEL_GLIDE_SPEED = 0.1
"""Surge speed (m/s) of :func:`level_glide_state`: slow, but clear of the model's singularity at V = 0."""


def level_glide_state(model: GliderModel, *, depth: float = 0.0, **actuators: float) -> np.ndarray:
    """A slow level glide (surge 0.1 m/s, pitch 0) at ``depth`` (m), shape (nx,).

    ``actuators`` sets states by name (SI units), e.g. ``d_p=0.05, delta=0.1``.
    """
    x0 = np.zeros(model.nx)
    x0[model.state_index("z")] = depth
    x0[model.state_index("v1")] = LEVEL_GLIDE_SPEED
    for name, value in actuators.items():
        x0[model.state_index(name)] = value
    return x0


MAX_SAMPLES = 1_000_000
"""Most output samples of one run (states, inputs and outputs: about 200 MB of results)."""


def _check_grid(t_grid: np.ndarray) -> np.ndarray:
    t = np.asarray(t_grid, dtype=float).ravel()
    if t.size > MAX_SAMPLES:
        raise ParameterError(f"The time grid must have at most {MAX_SAMPLES} points. Got {t.size} instead.")
    if t.size < 2:
        raise ParameterError(f"The time grid must have at least 2 points. Got {t.size} instead.")
    if not np.all(np.isfinite(t)):
        raise ParameterError("The time grid must be finite. Got a NaN or inf value instead.")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise ParameterError(f"The time grid must be strictly increasing. Got t[{k}] = {float(t[k])!r} "
                             f"then t[{k + 1}] = {float(t[k + 1])!r} instead.")
    return t


def simulate(model: GliderModel, x0: np.ndarray, t_grid: np.ndarray, inputs: InputSpec, *,
             p: np.ndarray | None = None, method: str = "cvodes", rtol: float = DEFAULT_RTOL,
             atol: float = DEFAULT_ATOL, stop_at_surface: bool = True,
             progress: Callable[[float], None] | None = None) -> SimulationResult:
    """Integrate the model over a time grid.

    Parameters
    ----------
    model : GliderModel
    x0 : array_like, shape (nx,)
        Initial state (SI units).
    t_grid : array_like, shape (n,)
        Strictly increasing sample times (s); ``t_grid[0]`` is the start.
    inputs : array_like or callable
        Shape (nu,) for a constant input, (n - 1, nu) or (n, nu) for one input per interval
        (a last row is ignored), or a callable ``u(t, x) -> (nu,)`` evaluated at every sample.
    p : array_like, shape (n_params,), optional
        Parameter vector; defaults to ``model.p0``.
    method : {"cvodes", "rk4"}
        Variable-step BDF (CVODES, tolerances ``rtol``/``atol``) or fixed-step RK4 (4 steps per interval).
    stop_at_surface : bool, default True
        End the run at the first sample where depth <= 0 while rising.
    progress : callable, optional
        Called with the fraction done (0..1) during callable-input runs.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ParameterError
        For malformed arguments.
    SolverError
        If the integrator fails.
    """
    t = _check_grid(t_grid)
    x0 = check_vector("x0", x0, model.nx, model.state_names)
    pv = model.p0 if p is None else check_vector("p", p, model.n_params, model.parameter_names)
    check_positive("rtol", rtol)
    check_positive("atol", atol)
    n = t.size
    if callable(inputs):
        X, U = _simulate_feedback(model, x0, t, inputs, pv, method, rtol, atol, stop_at_surface, progress)
    else:
        U = _input_table(model, inputs, n)
        X = _simulate_table(model, x0, t, U, pv, method, rtol, atol)
    X, U, t, surfaced = _truncate_at_surface(model, X, U, t, pv) if stop_at_surface else (X, U, t, False)
    Y = np.asarray(model.h.map(X.shape[0])(X.T, U.T, pv)).T
    return SimulationResult(model, t, X, U, Y, surfaced)


def _input_table(model: GliderModel, inputs: np.ndarray, n: int) -> np.ndarray:
    U = np.asarray(inputs, dtype=float)
    if U.ndim == 1:
        U = check_vector("inputs", U, model.nu, model.input_names)
        return np.tile(U, (n, 1))
    if U.ndim != 2 or U.shape[1] != model.nu or U.shape[0] not in (n - 1, n):
        raise ParameterError(f"inputs must have shape ({model.nu},), ({n - 1}, {model.nu}) or ({n}, {model.nu}) "
                             f"(columns {', '.join(model.input_names)}). Got {U.shape} instead.")
    if not np.all(np.isfinite(U)):
        row = int(np.argmax(~np.all(np.isfinite(U), axis=1)))
        raise ParameterError(f"inputs must be finite. Got {U[row].tolist()} in row {row} instead.")
    return np.vstack([U, U[-1]]) if U.shape[0] == n - 1 else U


def _simulate_table(model, x0, t, U, pv, method, rtol, atol) -> np.ndarray:
    """Integrate segment by segment, one segment per run of equal inputs.

    Restarting the integrator where the input jumps keeps the step size from collapsing at the
    discontinuity; segments of equal length share one integrator.
    """
    X = np.empty((t.size, model.nx))
    X[0] = x0
    change = np.nonzero(np.any(np.diff(U[:-1], axis=0) != 0, axis=1))[0] + 1
    starts = [0, *change.tolist()]
    ends = [*change.tolist(), t.size - 1]
    cache: dict[tuple, ca.Function] = {}
    for k0, k1 in zip(starts, ends):
        rel = tuple(np.round(t[k0 + 1:k1 + 1] - t[k0], 12))
        if rel not in cache:
            cache[rel] = integrator(model, rel, method, rtol, atol)
        try:
            with interrupts.deferred():  # Ctrl-C is raised after the segment, not inside CasADi's callback
                xs = cache[rel](x0=X[k0], u=U[k0], p=pv)["xf"]
        except RuntimeError as exc:
            interrupts.check()  # an interruption CasADi reported as a failure
            raise SolverError(f"integration failed between t = {t[k0]:g} s and {t[k1]:g} s: {exc}") from None
        X[k0 + 1:k1 + 1] = np.asarray(xs).T
    return X


def _simulate_feedback(model, x0, t, law, pv, method, rtol, atol, stop_at_surface, progress):
    n = t.size
    X = np.empty((n, model.nx))
    U = np.empty((n, model.nu))
    X[0] = x0
    steps: dict[float, ca.Function] = {}
    last = n - 1
    for k in range(n - 1):
        U[k] = check_vector(f"u(t={t[k]:g})", law(float(t[k]), X[k].copy()), model.nu, model.input_names)
        dt = float(t[k + 1] - t[k])
        key = round(dt, 12)
        if key not in steps:
            steps[key] = integrator(model, [dt], method, rtol, atol)
        try:
            with interrupts.deferred():  # Ctrl-C is raised after the step, not inside CasADi's callback
                X[k + 1] = np.asarray(steps[key](x0=X[k], u=U[k], p=pv)["xf"]).ravel()
        except RuntimeError as exc:
            interrupts.check()  # an interruption CasADi reported as a failure
            raise SolverError(f"integration failed at t = {t[k]:g} s: {exc}") from None
        if progress is not None and (k % 50 == 0 or k == n - 2):
            progress((k + 1) / (n - 1))
        if stop_at_surface and _rising_at_surface(model, X[k + 1], U[k], pv):
            last = k + 1
            break
    U[last] = U[last - 1]
    return X[: last + 1], U[: last + 1]


def _rising_at_surface(model: GliderModel, x: np.ndarray, u: np.ndarray, pv: np.ndarray) -> bool:
    z = x[model.state_index("z")]
    if z > 0:
        return False
    return model.rhs(x, u, pv)[model.state_index("z")] < 0


def _truncate_at_surface(model, X, U, t, pv):
    iz = model.state_index("z")
    candidates = np.nonzero(X[1:, iz] <= 0)[0] + 1
    for k in candidates:
        if _rising_at_surface(model, X[k], U[k - 1], pv):
            U = U[: k + 1].copy()
            U[k] = U[k - 1]
            return X[: k + 1], U, t[: k + 1], True
    return X, U, t, False
