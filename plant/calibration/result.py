"""The result of a calibration: fitted values with standard errors and correlations, the segments measured
against the model before and after, and its files (segments CSV, JSON summary)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from plant import water
from plant.calibration.segments import Segment, SegmentRule
from plant.files import atomic_file
from plant.model import GliderModel
from plant.params import Params, parameter_specs
from plant.tables import write_columns_csv

QUANTITY_UNITS: dict[str, str] = {"rate": "m/s", "speed": "m/s", "pitch": "rad"}
"""The unit of each quantity a calibration compares."""

QUANTITY_NAMES: dict[str, str] = {"rate": "vertical speed", "speed": "speed through the water", "pitch": "pitch"}
"""Each quantity in words."""


@dataclass(frozen=True, eq=False)
class Calibration:
    """Result of :func:`plant.calibration.calibrate`.

    Attributes
    ----------
    source : str
        The log.
    params, fitted : HtauvParams or SlocumParams
        The starting parameter set and the one with the fitted values.
    names : tuple of str
        The fitted parameters, in the order of ``correlation``.
    initial, values, std_errors : dict of str to float
        Starting value, fitted value and its one-sigma standard error of each parameter (SI units).
    correlation : numpy.ndarray, shape (k, k)
        Correlation matrix of the fitted values.
    quantities : tuple of str
        The quantities compared (``"rate"``, ``"speed"``, ``"pitch"``), in the column order of ``measured``.
    segments : tuple of Segment
        The segments fitted; ``excluded`` holds those the starting values could not trim, with the reason.
    measured, before, after : numpy.ndarray, shape (segments, quantities)
        Measured values and the model's before and after the fit (SI units; NaN where a trim fails).
    scales : dict of str to float
        The residual scale of each quantity in the final pass (its residual RMS after the first).
    buoyancy : tuple of (str, str)
        The buoyancy state's name and unit (a segment's ``buoyancy``).
    evaluations : int
        Model evaluations (each trims every segment).
    seconds : float
        Wall time of the fit (s).
    rule : SegmentRule
        The rule that found the segments.
    message : str
        The least-squares solver's termination message.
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
    segments: tuple[Segment, ...]
    excluded: tuple[tuple[Segment, str], ...]
    measured: np.ndarray
    before: np.ndarray
    after: np.ndarray
    scales: dict[str, float]
    buoyancy: tuple[str, str]
    evaluations: int
    seconds: float
    rule: SegmentRule
    message: str

    def _rms(self, model: np.ndarray) -> dict[str, float]:
        errors = model - self.measured
        return {q: float(math.sqrt(np.nanmean(errors[:, j] ** 2))) for j, q in enumerate(self.quantities)}

    @property
    def rms_before(self) -> dict[str, float]:
        """RMS of model minus measured of each quantity over the segments, at the starting values (SI units)."""
        return self._rms(self.before)

    @property
    def rms_after(self) -> dict[str, float]:
        """The same at the fitted values."""
        return self._rms(self.after)

    @property
    def units(self) -> dict[str, str]:
        """The unit of each fitted parameter."""
        specs = {s.name: s.unit for s in parameter_specs(self.params)}
        return {n: specs[n] for n in self.names}

    def as_dict(self) -> dict[str, Any]:
        """Everything but the parameter sets, JSON-ready (SI units)."""
        return {
            "log": self.source, "params": self.params.name, "segments": len(self.segments),
            "excluded_segments": [{"start": s.start, "end": s.end, "reason": reason} for s, reason in self.excluded],
            "quantities": list(self.quantities),
            "parameters": {n: {"initial": self.initial[n], "value": self.values[n], "std_error": self.std_errors[n],
                               "unit": self.units[n]} for n in self.names},
            "correlation": [[float(v) for v in row] for row in self.correlation],
            "rms_before": self.rms_before, "rms_after": self.rms_after, "residual_scales": self.scales,
            "evaluations": self.evaluations, "seconds": self.seconds, "solver": self.message,
            "rule": {k: float(v) for k, v in vars(self.rule).items()},
        }

    def write_json(self, path: str | Path, extra: dict[str, Any] | None = None) -> Path:
        """The summary (:meth:`as_dict`, updated with ``extra``) as a JSON file."""
        path = Path(path)
        with atomic_file(path, encoding="utf-8") as fh:
            json.dump(self.as_dict() | (extra or {}), fh, indent=2)
            fh.write("\n")
        return path

    def write_segments_csv(self, path: str | Path) -> Path:
        """One row per fitted segment: its span and means, each quantity measured, before and after, and, where
        the log has the density, the logged one beside the fitted model's water column at the segment (SI)."""
        columns: dict[str, tuple[str, np.ndarray]] = {
            "start": ("s", np.array([s.start for s in self.segments])),
            "end": ("s", np.array([s.end for s in self.segments])),
            "samples": ("", np.array([s.samples for s in self.segments], dtype=float)),
            "depth": ("m", np.array([s.depth for s in self.segments])),
            self.buoyancy[0]: (self.buoyancy[1], np.array([s.buoyancy for s in self.segments])),
            "elevator": ("rad", np.array([s.elevator for s in self.segments])),
            "rate_se": ("m/s", np.array([s.rate_se for s in self.segments])),
        }
        if self.fitted.elevator is None:
            del columns["elevator"]
        for j, q in enumerate(self.quantities):
            unit = QUANTITY_UNITS[q]
            columns[f"{q}_measured"] = (unit, self.measured[:, j])
            columns[f"{q}_before"] = (unit, self.before[:, j])
            columns[f"{q}_after"] = (unit, self.after[:, j])
        logged = np.array([s.density for s in self.segments])
        if np.all(np.isfinite(logged)):
            model = GliderModel(self.fitted)
            P = dict(zip(model.parameter_names, model.p0))
            rows = len(self.fitted.environment.density_table)
            columns["rho_logged"] = ("kg/m^3", logged)
            columns["rho_model"] = ("kg/m^3", np.array([float(water.density(s.depth, P, rows))
                                                       for s in self.segments]))
        comment = (f"steady segments of {self.source} against the model of '{self.params.name}' before and after "
                   f"fitting {', '.join(self.names)}\nrule: {self.rule.describe()}")
        return write_columns_csv(path, [(n, u) for n, (u, _) in columns.items()], lambda n: columns[n][1], comment)

    def format_table(self) -> str:
        """The fitted values with standard errors, the correlations and the residual RMS, as text."""
        width = max(12, *(len(n) for n in self.names))
        lines = [f"{'parameter':<{width}} {'initial':>12} {'fitted':>12} {'std error':>11}  unit"]
        for n in self.names:
            lines.append(f"{n:<{width}} {self.initial[n]:12.6g} {self.values[n]:12.6g} {self.std_errors[n]:11.3g}"
                         f"  {self.units[n]}")
        if len(self.names) > 1:
            lines += ["", "correlations:"]
            for i, n in enumerate(self.names):
                lines.append(f"{n:<{width}} " + " ".join(f"{v:7.3f}" for v in self.correlation[i]))
        lines += ["", f"{'residual RMS':<24} {'before':>11} {'after':>11}  unit"]
        before, after = self.rms_before, self.rms_after
        for q in self.quantities:
            lines.append(f"{QUANTITY_NAMES[q]:<24} {before[q]:11.4g} {after[q]:11.4g}  {QUANTITY_UNITS[q]}")
        lines.append(f"{len(self.segments)} steady segments fitted"
                     + (f", {len(self.excluded)} left out (no steady glide at the starting values)"
                        if self.excluded else "")
                     + f"; {self.evaluations} model evaluations in {self.seconds:.1f} s")
        return "\n".join(lines)
