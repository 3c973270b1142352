"""The steady fit: parameters that make the model's steady glides fly the log's steady segments.

For candidate values of the named parameters each segment (:mod:`plant.calibration.segments`) is trimmed
with :func:`plant.trim.steady_glide` at its depth in the parameter set's water column (density,
compressibility and thermal expansion as the model has them), with its logged buoyancy state and

* on a vehicle with an elevator, its logged elevator angle (0 if not logged): the model gives the pitch;
* otherwise (the Slocum's sliding mass is not logged) its logged pitch.

The residuals are the model's minus the measured vertical speed, through-water speed (where ``u_water`` is
logged) and pitch (where the model gives it), each divided by a scale of its quantity.
:func:`scipy.optimize.least_squares` (trust-region reflective, finite-difference Jacobian, the parameters'
ranges as bounds) fits them in two passes: the first with the a-priori scales of :data:`PRIOR_SCALES`, the
second with each quantity's residual RMS of the first, so that each quantity weighs as its scatter
warrants. The covariance of the fitted values is ``s^2 (J^T J)^-1`` with the Jacobian ``J`` at the solution
and ``s^2`` the weighted residual variance ``RSS / (m - k)`` (m residuals, k parameters).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np
import scipy.optimize

from plant.calibration.log import FlightLog
from plant.calibration.result import Calibration
from plant.calibration.segments import Segment, SegmentRule, find_segments
from plant.errors import DataError, HtauvError, ParameterError
from plant.model import GliderModel
from plant.params import Params, parameter_specs, with_values
from plant.trim import TrimPoint, steady_glide

QUANTITIES: dict[str, str] = {"rate": "m/s", "speed": "m/s", "pitch": "rad"}
"""What a segment's model is compared on (vertical speed, speed through the water, pitch), with units."""

PRIOR_SCALES: dict[str, float] = {"rate": 0.01, "speed": 0.01, "pitch": math.radians(0.5)}
"""Residual scales of the first pass (SI units): a typical scatter of each quantity's segment means."""

FAILED_RESIDUAL = 100.0
"""Weighted residual of each quantity of a segment the candidate values cannot trim (it has no steady glide)."""

DIFF_STEP = 1e-6
"""Relative step of the finite-difference Jacobian (the trims converge to ~1e-12)."""

_RANK_RTOL = 1e-9
"""A singular value of the scaled Jacobian below this fraction of the largest leaves a direction unidentified."""


def check_names(params: Params, names: Sequence[str]) -> list[str]:
    """The parameter names to fit, checked against the set's numeric parameters.

    Raises
    ------
    ParameterError
        For an empty list, a repeated name or a name the set has not, listing the valid names (the keys of
        its section, or the sections).
    """
    specs = parameter_specs(params)
    valid = [s.name for s in specs]
    names = [str(n).strip() for n in names]
    if not names or not all(names):
        raise ParameterError("The parameters to fit must be one or more names 'section.key'. Got an empty name "
                             "instead.")
    for name in names:
        if name in valid:
            continue
        section = name.partition(".")[0]
        keys = [s.key for s in specs if s.section == section]
        if keys:
            raise ParameterError(f"unknown parameter to fit {name!r}: section '{section}' of the '{params.kind}' "
                                 f"set has the parameters {', '.join(keys)}")
        sections = ", ".join(dict.fromkeys(s.section for s in specs))
        raise ParameterError(f"unknown parameter to fit {name!r}: expected 'section.key' with a section of the "
                             f"'{params.kind}' set among {sections}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ParameterError(f"The parameters to fit must differ. Got {', '.join(repeated)} more than once instead.")
    return names


def quantities_of(model: GliderModel, segments: Sequence[Segment]) -> tuple[str, ...]:
    """The quantities the segments are fitted on: the vertical speed, the speed through the water if
    logged, the pitch if the model gives it (a vehicle with an elevator)."""
    out = ["rate"]
    if segments and all(math.isfinite(s.speed) for s in segments):
        out.append("speed")
    if model.has_elevator:
        out.append("pitch")
    return tuple(out)


def glide_of(model: GliderModel, segment: Segment, depth: float | None = None) -> TrimPoint:
    """The model's steady glide of a segment (module docstring), at its mean depth or at ``depth`` (m).

    Raises
    ------
    TrimError, ParameterError
        If the model has no steady glide there.
    """
    depth = segment.depth if depth is None else depth
    m_0 = model.net_buoyancy(segment.buoyancy, depth)
    knob = model.vehicle.glide_knob(model.buoyancy_state)
    fixed = {knob: segment.buoyancy} if knob is not None else {"net_buoyancy": m_0}
    if model.has_elevator:
        fixed["elevator"] = segment.elevator
    else:
        fixed["pitch"] = segment.pitch
    return steady_glide(model, climb=m_0 < 0.0, depth=depth, **fixed)


def predict(model: GliderModel, segment: Segment) -> dict[str, float]:
    """The vertical speed, speed and pitch of the model's steady glide of a segment (SI units).

    Raises
    ------
    TrimError, ParameterError
        If the model has no steady glide there.
    """
    trim = glide_of(model, segment)
    return {"rate": trim["z_dot"], "speed": trim["V"], "pitch": trim["theta"]}


def scaling(params: Params, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """The starting values of named parameters, their scales (``|value|``, 1 for a zero) and the bounds of the
    scaled parameters ``(value - initial) / scale`` from the parameters' ranges."""
    specs = {s.name: s for s in parameter_specs(params)}
    initial = np.array([specs[n].value for n in names])
    scale = np.where(initial != 0.0, np.abs(initial), 1.0)
    low = np.array([np.nextafter(specs[n].low, np.inf) if specs[n].low_open else specs[n].low for n in names])
    high = np.array([specs[n].high for n in names])
    return initial, scale, ((low - initial) / scale, (high - initial) / scale)


def _measured(segment: Segment) -> dict[str, float]:
    return {"rate": segment.rate, "speed": segment.speed, "pitch": segment.pitch}


class _Problem:
    """The residuals of the fit as a function of the scaled parameters ``x = (value - initial) / scale``."""

    def __init__(self, params: Params, names: list[str], segments: list[Segment], quantities: tuple[str, ...],
                 progress: Callable[[int], None] | None) -> None:
        self.params, self.names, self.segments, self.quantities = params, names, segments, quantities
        self.initial, self.scale, self.bounds = scaling(params, names)
        self.measured = np.array([[_measured(s)[q] for q in quantities] for s in segments])
        self.weights = np.array([1.0 / PRIOR_SCALES[q] for q in quantities])
        self.progress = progress
        self.evaluations = 0

    def values(self, x: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, self.initial + self.scale * np.asarray(x))}

    def predictions(self, x: np.ndarray) -> np.ndarray:
        """Model quantities of every segment, shape (segments, quantities); NaN rows where a trim fails."""
        out = np.full(self.measured.shape, math.nan)
        try:
            model = GliderModel(with_values(self.params, self.values(x)))
        except ParameterError:
            return out
        for i, segment in enumerate(self.segments):
            try:
                found = predict(model, segment)
            except (HtauvError, ValueError):
                continue
            out[i] = [found[q] for q in self.quantities]
        return out

    def residuals(self, x: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        if self.progress is not None:
            self.progress(self.evaluations)
        r = (self.predictions(x) - self.measured) * self.weights
        return np.where(np.isfinite(r), r, FAILED_RESIDUAL).ravel()

    def solve(self, x0: np.ndarray) -> scipy.optimize.OptimizeResult:
        return scipy.optimize.least_squares(self.residuals, x0, bounds=self.bounds, method="trf",
                                            diff_step=DIFF_STEP, x_scale=1.0, xtol=1e-10, ftol=1e-10,
                                            gtol=1e-10, max_nfev=100 * (len(self.names) + 1))


def check_rank(J: np.ndarray, names: Sequence[str], segments: int, source: str) -> None:
    """Refuse a Jacobian (residuals by scaled parameters) with a zero column or a (nearly) dependent set.

    Raises
    ------
    DataError
        Naming the parameters that cannot be identified from the log's ``segments`` steady segments.
    """
    dead = [n for n, column in zip(names, J.T) if not np.any(column)]
    singular = np.linalg.svd(J, compute_uv=False)
    if dead or singular[-1] <= _RANK_RTOL * singular[0]:
        raise DataError(f"{source}: cannot identify {', '.join(dead) if dead else ', '.join(names)} from the "
                        f"log's {segments} steady segments: "
                        + ("the model's glides there do not depend on it" if dead else
                           "the fitted parameters change the glides in the same way (their effects are "
                           "linearly dependent); fit fewer of them or fly more buoyancy and elevator settings"))


def _check_identifiable(problem: _Problem, x0: np.ndarray, source: str) -> None:
    """:func:`check_rank` at the starting values (a finite-difference Jacobian), before any iteration."""
    J = scipy.optimize.approx_fprime(x0, problem.residuals, DIFF_STEP)
    check_rank(np.atleast_2d(np.asarray(J, dtype=float).reshape(-1, x0.size)), problem.names,
                len(problem.segments), source)


def _rms(errors: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(errors ** 2, axis=0))


def calibrate(log: FlightLog, params: Params, names: Sequence[str], *, rule: SegmentRule | None = None,
              progress: Callable[[int], None] | None = None) -> Calibration:
    """Fit named parameters so that the model's steady glides match the log's steady segments.

    Parameters
    ----------
    log : FlightLog
        From :func:`plant.calibration.read_log` with a model of ``params``.
    params : HtauvParams or SlocumParams
        The starting values; the other parameters stay as they are.
    names : sequence of str
        The parameters to fit, as the parameter file names them (``"hydrodynamics.KD0"``).
    rule : SegmentRule, optional
        The thresholds of the steady segments (default ``SegmentRule()``).
    progress : callable, optional
        Called with the number of model evaluations after each one.

    Returns
    -------
    Calibration

    Raises
    ------
    ParameterError
        For a name the set does not have (listing the valid names) or a repeated one.
    DataError
        If the log has no steady segment by the rule, the model cannot trim any of them at the starting
        values, there are not more residuals than parameters, or a parameter does not change any segment's
        glide (it cannot be identified from the log).
    """
    names = check_names(params, names)
    rule = SegmentRule() if rule is None else rule
    started = time.perf_counter()
    model = GliderModel(params)
    found = find_segments(log, model, rule)
    if not found:
        raise DataError(f"{log.source}: no steady segments in {len(log)} rows ({log.duration:g} s): expected "
                        f"dives or climbs with {rule.describe()}")
    excluded: list[tuple[Segment, str]] = []
    segments: list[Segment] = []
    for segment in found:
        try:
            predict(model, segment)
            segments.append(segment)
        except (HtauvError, ValueError) as exc:
            excluded.append((segment, str(exc)))
    if not segments:
        raise DataError(f"{log.source}: the model of '{params.name}' has no steady glide at any of the "
                        f"{len(found)} steady segments (first: {excluded[0][1]})")
    quantities = quantities_of(model, segments)
    problem = _Problem(params, names, segments, quantities, progress)
    m, k = problem.measured.size, len(names)
    if m <= k:
        raise DataError(f"{log.source}: {len(segments)} steady segment(s) give {m} residual(s); more than {k} are "
                        f"needed to fit {k} parameter(s) and their standard errors")
    x0 = np.zeros(k)
    before = problem.predictions(x0)
    _check_identifiable(problem, x0, log.source)
    first = problem.solve(x0)
    scatter = _rms(problem.predictions(first.x) - problem.measured) * math.sqrt(m / max(m - k, 1))
    floor = np.array([1e-6 * PRIOR_SCALES[q] for q in quantities])
    problem.weights = 1.0 / np.maximum(scatter, floor)
    result = problem.solve(first.x)
    after = problem.predictions(result.x)
    J = np.asarray(result.jac, dtype=float)
    check_rank(J, names, len(segments), log.source)
    resid = np.asarray(result.fun, dtype=float)
    s2 = float(resid @ resid) / (m - k)
    cov_x = s2 * np.linalg.inv(J.T @ J)
    cov = cov_x * np.outer(problem.scale, problem.scale)
    errors = np.sqrt(np.maximum(np.diag(cov), 0.0))
    correlation = cov / np.outer(errors, errors) if np.all(errors > 0) else np.eye(k)
    fitted = problem.values(result.x)
    return Calibration(
        source=log.source, params=params, fitted=with_values(params, fitted), names=tuple(names),
        initial=problem.values(x0), values=fitted, std_errors=dict(zip(names, (float(e) for e in errors))),
        correlation=correlation, quantities=quantities, segments=tuple(segments), excluded=tuple(excluded),
        measured=problem.measured, before=before, after=after,
        scales=dict(zip(quantities, (float(1.0 / w) for w in problem.weights))),
        buoyancy=(model.buoyancy_state, model.signal(model.buoyancy_state).unit), evaluations=problem.evaluations,
        seconds=time.perf_counter() - started, rule=rule, message=str(result.message))
