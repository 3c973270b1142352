"""Every analysis of one trim point (steady glide, level flight, hover): :func:`analyze_trim` and
:class:`TrimAnalysis` (also under their earlier names :func:`analyze_glide` and :class:`GlideAnalysis`).

Inputs in use
-------------
A glide flies on the elevator and the piston (the thrusters are off, at zero thrust); level flight and
hover use the thrusters too (:func:`~controller.analysis.operating_inputs`). The LQR, its loops and the
transfer functions are those of the inputs in use; controllability is tested from each input alone, from
the inputs in use and from all inputs.

Inputs without authority
------------------------
An input that moves no state of the vehicle beyond its own actuator (the elevator at rest: no flow over
it, :func:`~controller.analysis.moves_vehicle`) has no loop through the vehicle and no transfer function
to it: the analysis lists such loops and transfer functions with the reason instead of margins and
frequency responses, and names the modes lost from that input (:attr:`RankTest.lost`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np

from plant.errors import SolverError
from plant.linearize import LinearModel, linearize_trim
from plant.model import GliderModel
from plant.trim import TrimPoint

from ._common import DEFAULT_MEASURED, at_rest, input_label, operating_inputs, pitch_input, vehicle_dynamics
from .eigenmodes import Mode, modes
from .frequency import bode_data, default_frequencies, pole_zero, responds, standard_pairs, transfer_function
from .lqr import LqrDesign, design_lqr
from .margins import Margins, loop_margins
from .structure import RankTest, controllability, moves_vehicle, observability

JSON_BODE_POINTS = 121
"""Frequencies of the Bode data stored by :meth:`TrimAnalysis.to_dict` (1e-4..1e2 rad/s)."""


# -------------------------------------------------------------- whole analysis
@dataclass
class TrimAnalysis:
    """Every analysis of one trim point; see :func:`analyze_trim`.

    Attributes
    ----------
    trim : TrimPoint
    lin : LinearModel
        The linear model of the vehicle's dynamics (:func:`~controller.analysis.vehicle_dynamics`: the
        energy accumulators left out).
    modes : list of Mode
    controllability : list of RankTest
        Each input alone, then the inputs in use (if more than one) and all inputs (if more); for a glide
        of a vehicle without thrusters: pitch actuator alone, buoyancy actuator alone, both.
    observability : RankTest
    transfer_functions : dict of str to control.TransferFunction
        The standard transfer functions that are not identically zero.
    lqr : LqrDesign or None
        None when no stabilising LQR exists from the inputs in use (:attr:`lqr_failure` says why).
    margins : dict of str to Margins
        ``"lqr"`` (broken at the pitch actuator), in level flight and hover ``"lqr at <input>"`` for the
        other inputs in use, and one entry per extra gain passed in; only loops through the vehicle.
    inputs : tuple of str
        The inputs in use.
    authority : dict of str to bool
        Whether each input moves the vehicle (:func:`~controller.analysis.moves_vehicle`).
    absent_transfer_functions : dict of str to str
        The standard transfer functions that are identically zero, with the reason.
    absent_loops : dict of str to (str, str)
        The loops that do not pass through the vehicle (or that have no LQR): ``{label: (input, reason)}``.
    lqr_failure : str
        Why no LQR was designed, or ``""``.
    """

    trim: TrimPoint
    lin: LinearModel
    modes: list[Mode]
    controllability: list[RankTest]
    observability: RankTest
    transfer_functions: dict[str, control.TransferFunction]
    lqr: LqrDesign | None
    margins: dict[str, Margins]
    inputs: tuple[str, ...] = ()
    authority: dict[str, bool] = field(default_factory=dict)
    absent_transfer_functions: dict[str, str] = field(default_factory=dict)
    absent_loops: dict[str, tuple[str, str]] = field(default_factory=dict)
    lqr_failure: str = ""

    def controllability_of(self, inputs: Sequence[str]) -> RankTest:
        """The controllability test of exactly these inputs (``KeyError`` if it was not run)."""
        for test in self.controllability:
            if set(test.signals) == set(inputs):
                return test
        raise KeyError(f"no controllability test of {', '.join(inputs)}; tested: "
                       f"{'; '.join(', '.join(t.signals) for t in self.controllability)}")

    def authority_notes(self) -> list[str]:
        """Sentences on the inputs without authority and the modes lost from them and from all inputs
        (empty when every input moves the vehicle)."""
        lacking = [u for u, moves in self.authority.items() if not moves]
        if not lacking:
            return []
        notes = [f"{no_authority_reason(self.lin, u)}; lost from it: {self.controllability_of([u]).lost_text()}."
                 for u in lacking]
        every = self.controllability_of(self.lin.input_names)
        notes.append("From all inputs together every mode is reachable." if not (every.lost or every.lost_either)
                     else f"From all inputs together: lost {every.lost_text()}.")
        return notes

    def to_dict(self) -> dict:
        """The numbers as plain Python types (SI units; complex numbers split in real and imaginary
        parts). Infinities and NaN stay floats; :func:`controller.analysis.report.report_data` makes them
        strict JSON."""
        lin = self.lin
        tfs = {}
        for name, tf in self.transfer_functions.items():
            pz = pole_zero(tf)
            bode = bode_data(tf, default_frequencies(lin.dt, JSON_BODE_POINTS))
            tfs[name] = {"num": np.asarray(tf.num[0][0]).tolist(), "den": np.asarray(tf.den[0][0]).tolist(),
                         "poles": [[p.real, p.imag] for p in pz["poles"]],
                         "zeros": [[z.real, z.imag] for z in pz["zeros"]],
                         "dc_gain": _finite_or_none(pz["dc_gain"].real),
                         "bode": {"omega_rad_s": bode["omega"].tolist(), "magnitude_db": bode["magnitude_db"].tolist(),
                                  "phase_deg": bode["phase_deg"].tolist()}}
        return {
            "vehicle": self.trim.model.params.name, "kind": self.trim.model.kind, "trim_kind": self.trim.kind,
            "trim": {k: (v if isinstance(v, bool) else float(v)) for k, v in self.trim.as_dict().items()},
            "states": [{"name": s.name, "unit": s.unit} for s in lin.states],
            "inputs": [{"name": s.name, "unit": s.unit} for s in lin.inputs],
            "inputs_in_use": list(self.inputs),
            "authority": dict(self.authority),
            "authority_notes": self.authority_notes(),
            "A": lin.A.tolist(), "B": lin.B.tolist(),
            "modes": [m.to_dict() for m in self.modes],
            "controllability": [c.to_dict() for c in self.controllability],
            "observability": self.observability.to_dict(),
            "transfer_functions": tfs,
            "absent_transfer_functions": dict(self.absent_transfer_functions),
            "lqr": None if self.lqr is None else {
                "states": list(self.lqr.states), "inputs": list(self.lqr.inputs), "K": self.lqr.K.tolist(),
                "Q_diag": np.diag(self.lqr.Q).tolist(), "R_diag": np.diag(self.lqr.R).tolist(),
                "closed_loop_poles": [[p.real, p.imag] for p in self.lqr.closed_loop_poles]},
            "lqr_failure": self.lqr_failure,
            "margins": {k: m.to_dict() for k, m in self.margins.items()},
            "absent_loops": {k: {"input": u, "reason": r} for k, (u, r) in self.absent_loops.items()},
        }


def _finite_or_none(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


def no_authority_reason(lin: LinearModel, input: str) -> str:
    """``"the elevator (delta_cmd) moves no state of the vehicle at rest (V = 0: no flow over it), only its
    own actuator"``: why an input without authority (:func:`moves_vehicle` False) has no loop."""
    where = "at rest (V = 0: no flow over it)" if at_rest(lin) else "at this trim"
    return f"the {input_label(input)} moves no state of the vehicle {where}, only its own actuator"


def _controllability_tests(lin: LinearModel, used: tuple[str, ...]) -> list[RankTest]:
    sets: list[tuple[str, ...]] = [(u,) for u in lin.input_names]
    for group in (used, tuple(lin.input_names)):
        if len(group) > 1 and group not in sets:
            sets.append(group)
    return [controllability(lin, list(group)) for group in sets]


def analyze_trim(model: GliderModel, trim: TrimPoint, *, measured: Sequence[str] = DEFAULT_MEASURED,
                 gains: dict[str, tuple[np.ndarray, Sequence[str], Sequence[str]]] | None = None) -> TrimAnalysis:
    """Modes, controllability, observability, transfer functions, LQR and loop margins at one trim point.

    Parameters
    ----------
    model : GliderModel
    trim : TrimPoint
        A steady glide, level flight or hover of ``model``.
    measured : sequence of str
        Outputs for the observability test.
    gains : dict, optional
        Extra state-feedback gains to assess, ``{label: (K, states, inputs)}`` in the model's
        continuous time, each broken at the pitch actuator like the LQR.

    Returns
    -------
    TrimAnalysis
    """
    lin = vehicle_dynamics(linearize_trim(model, trim))
    used = operating_inputs(lin)
    pitch = pitch_input(lin)
    authority = {u: moves_vehicle(lin, u) for u in lin.input_names}
    ctrb = _controllability_tests(lin, used)
    lqr: LqrDesign | None = None
    failure = ""
    try:
        lqr = design_lqr(lin, inputs=used)
    except SolverError as exc:
        failure = str(exc)
    broken = [pitch] + ([u for u in used if u != pitch] if trim.kind != "glide" else [])
    loops: list[tuple[str, str, tuple[np.ndarray, Sequence[str], Sequence[str]] | None]] = [
        ("lqr" if u == pitch else f"lqr at {u}", u, None if lqr is None else (lqr.K, lqr.states, lqr.inputs))
        for u in broken]
    loops += [(label, pitch, gain) for label, gain in (gains or {}).items()]
    margins: dict[str, Margins] = {}
    absent_loops: dict[str, tuple[str, str]] = {}
    for label, u, gain in loops:
        if not authority[u]:
            absent_loops[label] = (u, f"no loop through the vehicle: {no_authority_reason(lin, u)}")
        elif gain is None:
            absent_loops[label] = (u, f"no loop: {failure}")
        else:
            K, st, ins = gain
            margins[label] = loop_margins(lin, K, u, states=st, inputs=ins)
    tfs: dict[str, control.TransferFunction] = {}
    absent_tfs: dict[str, str] = {}
    for u, y in standard_pairs(lin, used):
        name = f"{u}->{y}"
        if responds(lin, u, y):
            tfs[name] = transfer_function(lin, u, y)
        elif not authority[u]:
            absent_tfs[name] = f"identically zero: {no_authority_reason(lin, u)}"
        else:
            absent_tfs[name] = f"identically zero: {y} does not respond to {u} at this trim"
    return TrimAnalysis(trim, lin, modes(lin), ctrb, observability(lin, measured), tfs, lqr, margins,
                        used, authority, absent_tfs, absent_loops, failure)


GlideAnalysis = TrimAnalysis
"""The earlier name of :class:`TrimAnalysis`, from when only glides were analysed; kept for scripts."""

analyze_glide = analyze_trim
"""The earlier name of :func:`analyze_trim`, from when only glides were analysed; kept for scripts."""
