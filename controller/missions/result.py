"""The result of one closed-loop mission: what :func:`controller.missions.closed_loop.run_mission` returns.

:class:`MissionResult` holds the true states, inputs, outputs and the controller's own log; it
writes CSV and computes the summary numbers (:meth:`MissionResult.summary`). :func:`compare`
gives the largest differences of two runs, :func:`rms` the RMS of an error history.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path

import numpy as np

from controller.modes.phases import STATUS_COMPLETED as MISSION_COMPLETED
from controller.modes.phases import Phase
from plant.errors import ParameterError
from plant.model import GliderModel, Signal, SignalNames
from plant.simulate import (
    FittedRangeExcursion,
    fitted_range_excursion,
    signal_columns,
    signal_history,
    unknown_signal,
)
from plant.tables import write_columns_csv

LIMIT_TOL = 1e-9
"""Tolerance of the limit checks in :meth:`MissionResult.summary` (SI units)."""

STATUS_COMPLETED = MISSION_COMPLETED
"""The controller's mission ended within the run, as planned."""
STATUS_TIME_LIMIT = "time limit"
"""The run reached its end time first."""
STATUS_PLANT_FAILURE = "plant failure"
"""Start of the status of a run the plant could not advance."""


@dataclass
class MissionResult(SignalNames):
    """One closed-loop mission.

    Attributes
    ----------
    name : str
        Controller name.
    model : GliderModel or None
        The controller's model: its actuator limits are what :meth:`summary` checks.
    states, inputs, outputs : tuple of Signal
        The plant's signals (names, units), the columns of ``x``, ``u`` and ``y``.
    t : numpy.ndarray
        Sample times (s), shape (n,).
    x : numpy.ndarray
        True plant states at the samples, shape (n, nx).
    u : numpy.ndarray
        Inputs applied from ``t[k]`` to ``t[k] + Ts``, shape (n, nu).
    y : numpy.ndarray
        True plant outputs at the samples, shape (n, ny).
    log : dict of numpy.ndarray
        The controller's per-step log (each shape (n,)); ``log_units`` gives their units.
    sample_time, wall_time : float
        Sample time and wall time of the run (s).
    depth_envelope : tuple of float or None
        ``(top, bottom)`` of the mission's depth envelope (m).
    completed : bool
        True if the controller's mission ended within the run.
    status : str
        How the run ended: :data:`STATUS_COMPLETED`, :data:`STATUS_TIME_LIMIT`, or
        ``"plant failure at t = ... s: ..."`` (the plant could not be advanced; the log holds the run so far).
    """

    name: str
    model: GliderModel | None
    states: tuple[Signal, ...]
    inputs: tuple[Signal, ...]
    outputs: tuple[Signal, ...]
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    log: dict[str, np.ndarray]
    log_units: dict[str, str]
    sample_time: float
    depth_envelope: tuple[float, float] | None
    wall_time: float
    completed: bool
    status: str = ""
    meta: dict = field(default_factory=dict)

    @property
    def failed(self) -> bool:
        """True if the run ended because the plant failed."""
        return self.status.startswith(STATUS_PLANT_FAILURE)

    def __getitem__(self, name: str) -> np.ndarray:
        """A plant state, input or output, or a controller-log column, by name; shape (n,)."""
        found = signal_history(self, self.t, self.x, self.u, self.y, name)
        if found is not None:
            return found
        if name in self.log:
            return self.log[name]
        raise unknown_signal(self, name, tuple(self.log))

    def columns(self) -> list[tuple[str, str]]:
        """``(name, unit)`` of every CSV column."""
        cols = signal_columns(self)
        taken = {n for n, _ in cols}
        cols += [(n, self.log_units.get(n, "-")) for n in self.log if n not in taken]
        return cols

    def to_csv(self, path: str | Path) -> Path:
        """Write every state, input, output and controller-log column per step (SI units)."""
        return write_columns_csv(path, self.columns(), self.__getitem__)

    # ------------------------------------------------------------ numbers
    def fitted_range(self) -> FittedRangeExcursion:
        """Time spent, and the largest |alpha| and extreme speeds reached, outside the range the controller
        model's hydrodynamic coefficients were fitted over (:mod:`plant.simulate.excursion`)."""
        if self.model is None:
            raise ParameterError("the fitted range is the controller model's: this run has no model")
        return fitted_range_excursion(self.model.params, self.t, self["alpha"], self["V"], self.sample_time)

    def pitch_error(self) -> np.ndarray:
        """True pitch minus the phase's reference (rad), shape (n,); NaN where no phase holds a pitch (a
        hover), everywhere for a mission of such phases alone (its log has no ``theta_ref``)."""
        reference = self.log.get("theta_ref")
        if reference is None:
            return np.full(self.t.shape, math.nan)
        return self["theta"] - reference

    def summary(self) -> dict[str, float]:
        """Pitch RMS error per phase and overall, limit and envelope violations, solver numbers.

        Violations are how far a signal went past its limit (0 when within); the elevator command
        sign is checked against the phase's sign bound at every sample.
        """
        if self.model is None or self.depth_envelope is None or "phase" not in self.log:
            raise ParameterError("the summary needs a mission controller's run (its model, depth envelope and "
                                 "phase log)")
        m = self.model
        Ts = self.sample_time
        err = self.pitch_error()
        phase = self.log["phase"].astype(int)
        out: dict[str, float] = {"duration": float(self.t[-1] - self.t[0] + Ts), "steps": int(self.t.size),
                                 "pitch_rms_deg": _rms_deg(err)}
        if "dropouts" in self.log:
            out["dropouts"] = int(np.sum(self.log["dropouts"]))
        for ph in Phase:
            sel = phase == int(ph)
            out[f"pitch_rms_{ph.name.lower()}_deg"] = _rms_deg(err[sel]) if sel.any() else math.nan
        cmd = self["delta_cmd"]
        dive, climb = phase == int(Phase.DIVE), phase == int(Phase.CLIMB)
        out["elevator_sign_violation"] = float(max(0.0, np.max(-cmd[dive], initial=0.0),
                                                   np.max(cmd[climb], initial=0.0)))
        elevator = m.actuator("delta_cmd")
        max_angle = elevator.high
        rate = float(elevator.rate_limit or math.inf)
        out["elevator_angle_violation"] = float(max(np.max(np.abs(cmd)) - max_angle,
                                                    np.max(np.abs(self["delta"])) - max_angle, 0.0))
        switch = np.r_[False, phase[1:] != phase[:-1]]
        moves = np.abs(np.diff(cmd))[~switch[1:]]
        out["elevator_cmd_rate_violation"] = float(max(np.max(moves, initial=0.0) / Ts - rate, 0.0))
        out["elevator_rate_violation"] = float(max(np.max(np.abs(np.diff(self["delta"])), initial=0.0) / Ts
                                                   - rate, 0.0))
        piston = m.actuator("piston_speed_cmd")
        out["piston_speed_violation"] = float(max(np.max(np.abs(self["piston_speed_cmd"])) - piston.high, 0.0))
        lo, hi = piston.travel
        dp = self["d_p"]
        out["piston_stroke_violation"] = float(max(np.max(dp) - hi, lo - np.min(dp), 0.0))
        top, bottom = self.depth_envelope
        z = self["z"]
        out["depth_envelope_violation"] = float(max(np.max(z) - bottom, top - np.min(z), 0.0))
        out["depth_max"] = float(np.max(z))
        out["depth_min"] = float(np.min(z))
        if "status" in self.log:
            st = self.log["solve_time"]
            out["solver_failures"] = int(np.count_nonzero(self.log["fallback"] > 0))
            out["solve_time_median_ms"] = float(np.median(st) * 1e3)
            out["solve_time_p95_ms"] = float(np.percentile(st, 95) * 1e3)
            out["solve_time_max_ms"] = float(np.max(st) * 1e3)
            out["iterations_median"] = float(np.median(self.log["iterations"]))
            out["slack_pitch_max"] = float(np.max(self.log["slack_pitch"]))
            out["slack_depth_max"] = float(np.max(self.log["slack_depth"]))
        out.update(self.glide_figures())
        fitted = self.fitted_range()
        out["fit_range_time_s"] = fitted.time_outside
        out["fit_range_alpha_max_deg"] = math.degrees(fitted.alpha_max)
        out["fit_range_speed_min"] = fitted.speed_min
        out["fit_range_speed_max"] = fitted.speed_max
        out["wall_time_s"] = self.wall_time
        return out

    def glide_figures(self) -> dict[str, float]:
        """Mean glide angle, speed and depth rate over the steady part of each phase (40 % to 85 %
        of every phase segment: after the turn's transient, before the next turn begins),
        as in the source paper's figs 13-15."""
        phase = self.log["phase"].astype(int)
        zeta, V, zdot = self["zeta"], self["V"], self["z_dot"]
        out = {}
        for ph in Phase:
            keep = np.zeros(phase.size, dtype=bool)
            edges = np.flatnonzero(np.diff(np.r_[-1, phase, -1]) != 0)
            for a, b in pairwise(edges):
                if phase[a] == int(ph):
                    keep[a + int(0.4 * (b - a)):a + int(0.85 * (b - a))] = True
            name = ph.name.lower()
            if keep.any():
                out[f"glide_angle_{name}_deg"] = float(np.degrees(np.mean(np.abs(zeta[keep]))))
                out[f"speed_{name}"] = float(np.mean(V[keep]))
                out[f"depth_rate_{name}"] = float(np.mean(zdot[keep]))
        return out


def rms(e: np.ndarray) -> float:
    """Root mean square of the finite entries of ``e`` (an error is NaN where there is no reference,
    e.g. the pitch in a hover), NaN if there are none."""
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e ** 2))) if e.size else math.nan


def _rms_deg(e: np.ndarray) -> float:
    """:func:`rms` of errors in rad, in deg."""
    return float(np.degrees(rms(e)))


def compare(result: MissionResult, reference: MissionResult, names: Sequence[str]) -> dict[str, float]:
    """Largest difference of each named signal between two runs on their common samples.

    Returns
    -------
    dict
        ``{name: max |difference|}`` (SI units) over the first ``min(len)`` samples, plus
        ``{name + "_rel": difference / range of the reference}``.

    Raises
    ------
    ParameterError
        If the runs do not share their sample times.
    """
    n = min(result.t.size, reference.t.size)
    if n == 0 or not np.allclose(result.t[:n], reference.t[:n], rtol=0, atol=1e-9):
        raise ParameterError("the runs must share their sample times to be compared")
    out: dict[str, float] = {}
    for name in names:
        a, b = result[name][:n], reference[name][:n]
        diff = float(np.max(np.abs(a - b)))
        span = float(np.ptp(b)) or 1.0
        out[name] = diff
        out[f"{name}_rel"] = diff / span
    return out
