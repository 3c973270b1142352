"""Simulation of the glide model with CasADi integrators.

:func:`simulate` integrates ``xdot = f(x, u, p)`` over a time grid with the
input held constant between grid points (zero-order hold), given as a table, a
constant, or a callable ``u(t, x)`` evaluated at each grid point (feedback).
A run ends early, flagged ``surfaced``, when the vehicle reaches the surface
while rising (depth <= 0 and depth rate < 0) after the start.

:func:`step_function` builds the one-sample map ``x[k+1] = F(x[k], u[k], p)``
used by closed loops and by the FMU's Co-Simulation step.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional, Union

import casadi as ca
import numpy as np

from plant.errors import ParameterError, SolverError
from plant.model import GliderModel
from plant.validate import check_positive, check_vector

InputSpec = Union[np.ndarray, Callable[[float, np.ndarray], np.ndarray]]

DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-10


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
            m = self.model
            raise KeyError(f"unknown signal '{name}'; expected t or one of: "
                           f"{', '.join(dict.fromkeys(m.output_names + m.state_names + m.input_names))}")
        return found

    @property
    def columns(self) -> list[tuple[str, str]]:
        """``(name, unit)`` of every CSV column: time, states, inputs, then outputs not already states."""
        return model_columns(self.model)

    def to_csv(self, path: Union[str, Path]) -> Path:
        """Write the run as CSV with a header ``name [unit]``, SI units. Returns the path."""
        return write_columns_csv(path, self.columns, self.__getitem__)

    def final(self) -> dict[str, float]:
        """The last sample of every state, input and output, by name."""
        return {name: float(self[name][-1]) for name, _ in self.columns}

    def plot(self, path: Optional[Union[str, Path]] = None, *, label: str = "", fig=None):
        """Standard multi-panel figure: depth, pitch, speed, angle of attack, elevator, piston/buoyancy.

        Passing the ``fig`` of an earlier call overlays this run on it. Returns the figure.
        """
        from plant.plotting import plot_runs

        fig = plot_runs([(label, self)], fig=fig)
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig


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


def signal_history(model: GliderModel, t: np.ndarray, x: np.ndarray, u: np.ndarray, y: np.ndarray,
                   name: str) -> Optional[np.ndarray]:
    """The column of ``t``, an output, a state or an input by name (in that order), or None.

    ``x``, ``u``, ``y`` have shapes (n, nx), (n, nu), (n, ny).
    """
    if name == "t":
        return t
    if name in model.output_names:
        return y[:, model.output_index(name)]
    if name in model.state_names:
        return x[:, model.state_index(name)]
    if name in model.input_names:
        return u[:, model.input_index(name)]
    return None


def model_columns(model: GliderModel) -> list[tuple[str, str]]:
    """``(name, unit)`` of time, the states, the inputs and the outputs that are not states."""
    cols = [("t", "s")] + [(s.name, s.unit) for s in model.states] + [(s.name, s.unit) for s in model.inputs]
    cols += [(s.name, s.unit) for s in model.outputs if s.name not in model.state_names]
    return cols


def write_columns_csv(path: Union[str, Path], columns: list[tuple[str, str]],
                      get: Callable[[str], np.ndarray]) -> Path:
    """Write columns ``get(name)`` (each shape (n,)) as CSV with a ``name [unit]`` header, full precision."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.column_stack([get(name) for name, _ in columns])
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow([f"{n} [{u or '-'}]" for n, u in columns])
        writer.writerows([[repr(float(v)) for v in row] for row in data])
    return path


def _check_grid(t_grid: np.ndarray) -> np.ndarray:
    t = np.asarray(t_grid, dtype=float).ravel()
    if t.size < 2:
        raise ParameterError(f"The time grid must have at least 2 points. Got {t.size} instead.")
    if not np.all(np.isfinite(t)):
        raise ParameterError("The time grid must be finite. Got a NaN or inf value instead.")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise ParameterError(f"The time grid must be strictly increasing. Got t[{k}] = {float(t[k])!r} "
                             f"then t[{k + 1}] = {float(t[k + 1])!r} instead.")
    return t


def _integrator(model: GliderModel, t_out: np.ndarray, method: str, rtol: float, atol: float) -> ca.Function:
    x = ca.MX.sym("x", model.nx)
    u = ca.MX.sym("u", model.nu)
    p = ca.MX.sym("p", model.np)
    dae = {"x": x, "u": u, "p": p, "ode": model.f(x, u, p)}
    if method == "cvodes":
        opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000}
    elif method == "rk4":
        opts = {"number_of_finite_elements": 4}
        method = "rk"
    else:
        raise ParameterError(f"The 'method' argument must be 'cvodes' or 'rk4'. Got {method!r} instead.")
    return ca.integrator("sim", method, dae, 0.0, list(t_out), opts)


def simulate(model: GliderModel, x0: np.ndarray, t_grid: np.ndarray, inputs: InputSpec, *,
             p: Optional[np.ndarray] = None, method: str = "cvodes", rtol: float = DEFAULT_RTOL,
             atol: float = DEFAULT_ATOL, stop_at_surface: bool = True,
             progress: Optional[Callable[[float], None]] = None) -> SimulationResult:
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
    p : array_like, shape (np,), optional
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
    pv = model.p0 if p is None else check_vector("p", p, model.np, model.parameter_names)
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
            cache[rel] = _integrator(model, rel, method, rtol, atol)
        try:
            xs = cache[rel](x0=X[k0], u=U[k0], p=pv)["xf"]
        except RuntimeError as exc:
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
            steps[key] = _integrator(model, [dt], method, rtol, atol)
        try:
            X[k + 1] = np.asarray(steps[key](x0=X[k], u=U[k], p=pv)["xf"]).ravel()
        except RuntimeError as exc:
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


def step_function(model: GliderModel, dt: float, *, method: str = "cvodes", rtol: float = DEFAULT_RTOL,
                  atol: float = DEFAULT_ATOL, substeps: int = 10) -> ca.Function:
    """The one-sample map ``x_next = F(x, u, p)`` over ``dt`` seconds with ``u`` held.

    ``method="rk4"`` gives a fixed-step Runge-Kutta map of ``substeps`` steps built from
    ``model.f`` (pure SX expressions, suitable for C code generation).
    """
    check_positive("dt", dt, "seconds")
    if method == "rk4":
        if not isinstance(substeps, int) or substeps < 1:
            raise ParameterError(f"The 'substeps' argument must be a positive integer. Got {substeps!r} instead.")
        x = ca.SX.sym("x", model.nx)
        u = ca.SX.sym("u", model.nu)
        p = ca.SX.sym("p", model.np)
        h = dt / substeps
        xk = x
        for _ in range(substeps):
            k1 = model.f(xk, u, p)
            k2 = model.f(xk + h / 2 * k1, u, p)
            k3 = model.f(xk + h / 2 * k2, u, p)
            k4 = model.f(xk + h * k3, u, p)
            xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return ca.Function("step", [x, u, p], [xk], ["x", "u", "p"], ["x_next"])
    F = _integrator(model, [dt], method, rtol, atol)
    x = ca.MX.sym("x", model.nx)
    u = ca.MX.sym("u", model.nu)
    p = ca.MX.sym("p", model.np)
    return ca.Function("step", [x, u, p], [F(x0=x, u=u, p=p)["xf"]], ["x", "u", "p"], ["x_next"])
