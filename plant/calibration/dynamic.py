"""The dynamic fit: parameters that make the simulated pitch follow the logged one through the transitions.

The steady fit sees the moment and damping coefficients only through the steady pitch; how the pitch swings
from one glide to the next shows them. Each *window* runs from the last sample of one steady segment
(:mod:`plant.calibration.segments`) to the first of the next: the model starts in its own steady glide of the
first segment (:func:`plant.calibration.fit.glide_of`, at the window's first depth) and is simulated
(:func:`plant.simulate.simulate`, CVODES) with the logged actuators as its inputs -- a rate-driven actuator
(the piston) at the rate its logged positions give, a servo (the elevator) commanded to the position it logs at
the end of each sample interval. The residuals are the simulated minus the logged pitch (and speed through the
water, where logged) at every sample, each quantity divided by its residual RMS of a first, coarse pass; the fit, its
standard errors and correlations are those of :func:`plant.calibration.calibrate`. Samples of one window are
not independent when the model misses something the log has, so the standard errors then come out too small.

Every actuator the vehicle has must be logged: the Slocum's sliding mass is not a log column, so its
transitions cannot be simulated and the dynamic fit refuses it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import pairwise

import casadi as ca
import numpy as np
import scipy.optimize

from plant.calibration.fit import DIFF_STEP, FAILED_RESIDUAL, check_names, check_rank, glide_of, scaling
from plant.calibration.log import FlightLog
from plant.calibration.segments import Segment, SegmentRule, find_segments
from plant.errors import DataError, HtauvError, ParameterError
from plant.model import GliderModel
from plant.params import Params, parameter_specs, with_values
from plant.signals import POSITION
from plant.simulate import DEFAULT_ATOL, DEFAULT_RTOL, integrator

MAX_WINDOW = 900.0
"""Longest window (s): a longer gap between two segments (the surface, a propelled stretch) is no window."""

_INPUT_DECIMALS = 12
"""Decimals kept of the inputs taken from the logged actuator positions (SI units)."""

_FIRST_PASS_TOL = 1e-4
"""Tolerance of the first pass, which only sets each quantity's weight (its residual RMS)."""
_TOL = 1e-10
"""Tolerance of the final pass (``xtol``, ``ftol``, ``gtol`` of :func:`scipy.optimize.least_squares`)."""

DYNAMIC_QUANTITIES: dict[str, str] = {"pitch": "rad", "speed": "m/s"}
"""What the simulation is compared on, with units."""


@dataclass(frozen=True, eq=False)
class DynamicFit:
    """Result of :func:`fit_dynamic`.

    Attributes
    ----------
    source : str
        The log.
    params, fitted : HtauvParams or SlocumParams
        The starting parameter set and the one with the fitted values.
    names : tuple of str
        The fitted parameters, in the order of ``correlation``.
    initial, values, std_errors : dict of str to float
        Starting value, fitted value and one-sigma standard error of each parameter (SI units).
    correlation : numpy.ndarray, shape (k, k)
    quantities : tuple of str
        The quantities compared (``"pitch"``, ``"speed"``).
    windows : tuple of (float, float)
        Start and end time (s) of each window.
    t, measured, before, after : numpy.ndarray
        Every compared sample: its time (s, shape (n,)), and the logged, simulated before and simulated after
        values, shape (n, quantities), SI units.
    evaluations : int
    seconds : float
    """

    source: str
    params: Params
    fitted: Params
    names: tuple[str, ...]
    initial: dict[str, float]
    values: dict[str, float]
    std_errors: dict[str, float]
    correlation: np.ndarray
    quantities: tuple[str, ...]
    windows: tuple[tuple[float, float], ...]
    t: np.ndarray
    measured: np.ndarray
    before: np.ndarray
    after: np.ndarray
    evaluations: int
    seconds: float

    def _rms(self, model: np.ndarray) -> dict[str, float]:
        return {q: float(math.sqrt(np.nanmean((model[:, j] - self.measured[:, j]) ** 2)))
                for j, q in enumerate(self.quantities)}

    @property
    def rms_before(self) -> dict[str, float]:
        """RMS of simulated minus logged of each quantity at the starting values (SI units)."""
        return self._rms(self.before)

    @property
    def rms_after(self) -> dict[str, float]:
        """The same at the fitted values."""
        return self._rms(self.after)

    def format_table(self) -> str:
        """The fitted values with standard errors, the correlations and the residual RMS, as text."""
        units = {s.name: s.unit for s in parameter_specs(self.params)}
        width = max(12, *(len(n) for n in self.names))
        lines = [f"{'parameter':<{width}} {'initial':>12} {'fitted':>12} {'std error':>11}  unit"]
        for n in self.names:
            lines.append(f"{n:<{width}} {self.initial[n]:12.6g} {self.values[n]:12.6g} {self.std_errors[n]:11.3g}"
                         f"  {units[n]}")
        if len(self.names) > 1:
            lines += ["", "correlations:"]
            lines += [f"{n:<{width}} " + " ".join(f"{v:7.3f}" for v in self.correlation[i])
                      for i, n in enumerate(self.names)]
        lines += ["", f"{'residual RMS':<24} {'before':>11} {'after':>11}  unit"]
        before, after = self.rms_before, self.rms_after
        words = {"pitch": "pitch", "speed": "speed through the water"}
        lines += [f"{words[q]:<24} {before[q]:11.4g} {after[q]:11.4g}  {DYNAMIC_QUANTITIES[q]}"
                  for q in self.quantities]
        lines.append(f"{len(self.windows)} transitions ({self.t.size} samples) simulated; {self.evaluations} model "
                     f"evaluations in {self.seconds:.1f} s")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        """Everything but the parameter sets and the time series, JSON-ready (SI units)."""
        units = {s.name: s.unit for s in parameter_specs(self.params)}
        return {"parameters": {n: {"initial": self.initial[n], "value": self.values[n],
                                   "std_error": self.std_errors[n], "unit": units[n]} for n in self.names},
                "correlation": [[float(v) for v in row] for row in self.correlation],
                "quantities": list(self.quantities), "windows": len(self.windows), "samples": int(self.t.size),
                "rms_before": self.rms_before, "rms_after": self.rms_after, "evaluations": self.evaluations,
                "seconds": self.seconds}


@dataclass(frozen=True)
class _Window:
    segment: Segment  # the steady glide it starts in
    k0: int
    k1: int  # samples k0 .. k1 - 1 of the log


def _windows(log: FlightLog, segments: Sequence[Segment]) -> list[_Window]:
    out = []
    for first, second in pairwise(segments):
        if second.start - first.end > MAX_WINDOW:
            continue
        k0 = int(np.searchsorted(log.t, first.end))
        k1 = int(np.searchsorted(log.t, second.start)) + 1
        out.append(_Window(first, k0, k1))
    return out


def _check_logged(model: GliderModel, log: FlightLog) -> None:
    logged = {model.buoyancy_state, *(["delta"] if "delta" in log.optional else []),
              *(["thrust"] if "thrust" in log.optional or not model.has_thruster else [])}
    missing = [a.state for a in model.actuators if a.state not in logged and a.state != "thrust"]
    if missing:
        raise ParameterError(f"{log.source}: the dynamic fit simulates the logged actuators; the '{model.kind}' "
                             f"vehicle's {', '.join(missing)} is not logged (expected a column "
                             f"{', '.join(repr(m) for m in missing)})")


def _inputs(model: GliderModel, log: FlightLog, k0: int, k1: int) -> np.ndarray:
    """The inputs of the sample intervals of a window, shape (k1 - k0 - 1, nu)."""
    U = np.zeros((k1 - k0 - 1, model.nu))
    dt = np.diff(log.t[k0:k1])
    columns = {model.buoyancy_state: log.buoyancy, **{k: v for k, v in log.optional.items()
                                                     if k in ("delta", "thrust")}}
    for a in model.actuators:
        if a.state not in columns:
            continue
        values = columns[a.state][k0:k1]
        j = model.input_index(a.input)
        U[:, j] = values[1:] if a.kind == POSITION else np.clip(np.diff(values) / dt, a.low, a.high)
    # steps of a constant rate differ in their last bits: rounded, a move is one run of equal inputs
    return np.round(U, _INPUT_DECIMALS)


class _Dynamic:
    def __init__(self, log: FlightLog, params: Params, names: list[str], windows: list[_Window],
                 quantities: tuple[str, ...], progress: Callable[[int], None] | None) -> None:
        self.log, self.params, self.names, self.windows, self.quantities = log, params, names, windows, quantities
        self.initial, self.scale, self.bounds = scaling(params, names)
        self.base = GliderModel(params)
        self.inputs = [_inputs(self.base, log, w.k0, w.k1) for w in windows]
        columns = {"pitch": log.theta, "speed": log.optional.get("u_water", log.theta)}
        self.measured = np.vstack([np.column_stack([columns[q][w.k0 + 1:w.k1] for q in quantities])
                                   for w in windows])
        self.integrators: dict[tuple[float, ...], ca.Function] = {}
        self.weights = np.ones(len(quantities))
        self.progress, self.evaluations = progress, 0

    def values(self, x: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, self.initial + self.scale * np.asarray(x))}

    def _integrate(self, x0: np.ndarray, t: np.ndarray, U: np.ndarray, pv: np.ndarray) -> np.ndarray:
        """States at the window's samples ``t`` (s from its start), shape (n, nx): one integrator call per run
        of equal inputs, the integrators (of the parameter vector ``p``) built once per run length."""
        X = np.empty((t.size, self.base.nx))
        X[0] = x0
        change = (np.nonzero(np.any(np.diff(U, axis=0) != 0, axis=1))[0] + 1).tolist()
        for k0, k1 in zip([0, *change], [*change, t.size - 1]):
            rel = tuple(np.round(t[k0 + 1:k1 + 1] - t[k0], 12))
            if rel not in self.integrators:
                self.integrators[rel] = integrator(self.base, rel, "cvodes", DEFAULT_RTOL, DEFAULT_ATOL)
            F = self.integrators[rel]
            X[k0 + 1:k1 + 1] = np.asarray(F(x0=X[k0], u=U[k0], p=pv)["xf"]).T
        return X

    def simulated(self, x: np.ndarray) -> np.ndarray:
        """Simulated quantities at every compared sample, shape (n, quantities); NaN where a window fails."""
        parts = []
        try:
            model: GliderModel | None = GliderModel(with_values(self.params, self.values(x)))
        except ParameterError:
            model = None
        outputs = [self.base.output_index({"pitch": "theta", "speed": "V"}[q]) for q in self.quantities]
        for w, U in zip(self.windows, self.inputs):
            part = np.full((w.k1 - w.k0 - 1, len(self.quantities)), math.nan)
            if model is not None:
                try:
                    x0 = glide_of(model, w.segment, depth=float(self.log.z[w.k0])).x
                    X = self._integrate(x0, self.log.t[w.k0:w.k1] - self.log.t[w.k0], U, model.p0)
                    Y = np.asarray(self.base.h.map(X.shape[0] - 1)(X[1:].T, U.T, model.p0)).T
                    part = Y[:, outputs]
                except (HtauvError, ValueError, RuntimeError):
                    pass
            parts.append(part)
        return np.vstack(parts)

    def residuals(self, x: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        if self.progress is not None:
            self.progress(self.evaluations)
        r = (self.simulated(x) - self.measured) * self.weights
        return np.where(np.isfinite(r), r, FAILED_RESIDUAL).ravel()

    def solve(self, x0: np.ndarray, tol: float) -> scipy.optimize.OptimizeResult:
        return scipy.optimize.least_squares(self.residuals, x0, bounds=self.bounds, method="trf",
                                            diff_step=DIFF_STEP, xtol=tol, ftol=tol, gtol=tol,
                                            max_nfev=100 * (len(self.names) + 1))


def fit_dynamic(log: FlightLog, params: Params, names: Sequence[str], *, rule: SegmentRule | None = None,
                progress: Callable[[int], None] | None = None) -> DynamicFit:
    """Fit named parameters so that simulations of the log's transitions follow its pitch (module docstring).

    Parameters
    ----------
    log : FlightLog
    params : HtauvParams or SlocumParams
        The starting values (typically a steady fit's :attr:`~plant.calibration.Calibration.fitted`).
    names : sequence of str
        The parameters to fit (``"hydrodynamics.KM"``, ``"hydrodynamics.Kq"``, ...).
    rule : SegmentRule, optional
        The steady segments the windows run between.
    progress : callable, optional
        Called with the number of model evaluations after each one.

    Raises
    ------
    ParameterError
        For an unknown or repeated name, or a vehicle whose actuators the log does not all give.
    DataError
        If the log has fewer than two steady segments close enough for a window, the model cannot simulate
        any window at the starting values, or a parameter does not change the simulated pitch.
    """
    names = check_names(params, names)
    started = time.perf_counter()
    model = GliderModel(params)
    _check_logged(model, log)
    segments = find_segments(log, model, rule)
    windows = _windows(log, segments)
    if not windows:
        raise DataError(f"{log.source}: the dynamic fit needs two steady segments at most {MAX_WINDOW:g} s apart; "
                        f"got {len(segments)} steady segment(s) and no such pair")
    quantities = ("pitch", "speed") if "u_water" in log.optional else ("pitch",)
    problem = _Dynamic(log, params, names, windows, quantities, progress)
    x0 = np.zeros(len(names))
    before = problem.simulated(x0)
    if not np.all(np.isfinite(before)):
        raise DataError(f"{log.source}: the model of '{params.name}' cannot simulate every transition of the log "
                        "at the starting values (a steady glide of a segment fails)")
    problem.weights = 1.0 / np.maximum(np.sqrt(np.mean((before - problem.measured) ** 2, axis=0)), 1e-12)
    J0 = scipy.optimize.approx_fprime(x0, problem.residuals, DIFF_STEP)
    check_rank(np.asarray(J0, dtype=float).reshape(-1, x0.size), names, len(segments), log.source)
    first = problem.solve(x0, _FIRST_PASS_TOL)
    m, k = problem.measured.size, len(names)
    scatter = np.sqrt(np.mean((problem.simulated(first.x) - problem.measured) ** 2, axis=0) * m / max(m - k, 1))
    problem.weights = 1.0 / np.maximum(scatter, 1e-12)
    result = problem.solve(first.x, _TOL)
    after = problem.simulated(result.x)
    # each quantity weighed by its scatter at the solution (the coarse first pass only came near it)
    final = np.sqrt(np.mean((after - problem.measured) ** 2, axis=0) * m / max(m - k, 1))
    rows = np.tile(1.0 / np.maximum(final, 1e-12) / problem.weights, problem.measured.shape[0])
    J = np.asarray(result.jac, dtype=float) * rows[:, None]
    check_rank(J, names, len(segments), log.source)
    resid = np.asarray(result.fun, dtype=float) * rows
    cov = float(resid @ resid) / (m - k) * np.linalg.inv(J.T @ J) * np.outer(problem.scale, problem.scale)
    errors = np.sqrt(np.maximum(np.diag(cov), 0.0))
    correlation = cov / np.outer(errors, errors) if np.all(errors > 0) else np.eye(k)
    fitted = problem.values(result.x)
    t = np.concatenate([log.t[w.k0 + 1:w.k1] for w in windows])
    return DynamicFit(source=log.source, params=params, fitted=with_values(params, fitted), names=tuple(names),
                      initial=problem.values(x0), values=fitted,
                      std_errors=dict(zip(names, (float(e) for e in errors))), correlation=correlation,
                      quantities=quantities, windows=tuple((float(log.t[w.k0]), float(log.t[w.k1 - 1]))
                                                           for w in windows),
                      t=t, measured=problem.measured, before=before, after=after,
                      evaluations=problem.evaluations, seconds=time.perf_counter() - started)
