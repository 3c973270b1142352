"""Every analysis of one steady glide: :func:`analyze_glide` and :class:`GlideAnalysis`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from plant.linearize import LinearModel, linearize_trim
from plant.model import GliderModel
from plant.trim import TrimPoint

from ._common import DEFAULT_MEASURED, buoyancy_input, pitch_input
from .eigenmodes import Mode, modes
from .frequency import bode_data, default_frequencies, pole_zero, standard_transfer_functions
from .lqr import LqrDesign, design_lqr
from .margins import Margins, loop_margins
from .structure import RankTest, controllability, observability

JSON_BODE_POINTS = 121
"""Frequencies of the Bode data stored by :meth:`GlideAnalysis.to_dict` (1e-4..1e2 rad/s)."""


# -------------------------------------------------------------- whole analysis
@dataclass
class GlideAnalysis:
    """Every analysis of one steady glide; see :func:`analyze_glide`.

    Attributes
    ----------
    trim : TrimPoint
    lin : LinearModel
    modes : list of Mode
    controllability : list of RankTest
        Pitch actuator alone, buoyancy actuator alone, both.
    observability : RankTest
    transfer_functions : dict of str to control.TransferFunction
    lqr : LqrDesign
    margins : dict of str to Margins
        ``"lqr"`` and one entry per extra gain passed in.
    """

    trim: TrimPoint
    lin: LinearModel
    modes: list[Mode]
    controllability: list[RankTest]
    observability: RankTest
    transfer_functions: dict[str, control.TransferFunction]
    lqr: LqrDesign
    margins: dict[str, Margins]

    def to_dict(self) -> dict:
        """The numbers as plain Python types (SI units; complex numbers split in real and imaginary
        parts). Infinities and NaN stay floats; :func:`controller.report.report_data` makes them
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
            "vehicle": self.trim.model.params.name, "kind": self.trim.model.kind,
            "trim": {k: (v if isinstance(v, bool) else float(v)) for k, v in self.trim.as_dict().items()},
            "states": [{"name": s.name, "unit": s.unit} for s in lin.states],
            "inputs": [{"name": s.name, "unit": s.unit} for s in lin.inputs],
            "A": lin.A.tolist(), "B": lin.B.tolist(),
            "modes": [m.to_dict() for m in self.modes],
            "controllability": [c.to_dict() for c in self.controllability],
            "observability": self.observability.to_dict(),
            "transfer_functions": tfs,
            "lqr": {"states": list(self.lqr.states), "inputs": list(self.lqr.inputs), "K": self.lqr.K.tolist(),
                    "Q_diag": np.diag(self.lqr.Q).tolist(), "R_diag": np.diag(self.lqr.R).tolist(),
                    "closed_loop_poles": [[p.real, p.imag] for p in self.lqr.closed_loop_poles]},
            "margins": {k: m.to_dict() for k, m in self.margins.items()},
        }


def _finite_or_none(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


def analyze_glide(model: GliderModel, trim: TrimPoint, *, measured: Sequence[str] = DEFAULT_MEASURED,
                  gains: dict[str, tuple[np.ndarray, Sequence[str], Sequence[str]]] | None = None) -> GlideAnalysis:
    """Modes, controllability, observability, transfer functions, LQR and loop margins at one glide.

    Parameters
    ----------
    model : GliderModel
    trim : TrimPoint
        A steady glide of ``model``.
    measured : sequence of str
        Outputs for the observability test.
    gains : dict, optional
        Extra state-feedback gains to assess, ``{label: (K, states, inputs)}`` in the model's
        continuous time, each broken at the pitch actuator like the LQR.

    Returns
    -------
    GlideAnalysis
    """
    lin = linearize_trim(model, trim)
    pitch, buoy = pitch_input(lin), buoyancy_input(lin)
    ctrb = [controllability(lin, [pitch]), controllability(lin, [buoy]), controllability(lin, [pitch, buoy])]
    lqr = design_lqr(lin)
    margins = {"lqr": loop_margins(lin, lqr.K, pitch, states=lqr.states, inputs=lqr.inputs)}
    for label, (K, st, ins) in (gains or {}).items():
        margins[label] = loop_margins(lin, K, pitch, states=st, inputs=ins)
    return GlideAnalysis(trim, lin, modes(lin), ctrb, observability(lin, measured),
                         standard_transfer_functions(lin), lqr, margins)
