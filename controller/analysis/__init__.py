"""Stability and frequency analysis of the linearised glide model, through python-control.

Everything here starts from a :class:`plant.linearize.LinearModel` (deviation
coordinates around a steady glide) and returns plain dataclasses of numbers:

* :func:`modes` -- eigenvalues, natural frequency, damping ratio, time constant
  and eigenvector participation of each state, with a physical name
  (:mod:`~controller.analysis.eigenmodes`);
* :func:`controllability` / :func:`observability` -- rank and conditioning of
  the Kalman matrices, and the modes (PBH test) that an input set cannot reach
  or an output set cannot see (:mod:`~controller.analysis.structure`);
* :func:`transfer_function`, :func:`bode_data`, :func:`pole_zero` -- the SISO
  transfer functions elevator -> pitch, piston -> pitch and piston -> depth rate
  (:mod:`~controller.analysis.frequency`);
* :func:`design_lqr`, :func:`broken_loop`, :func:`loop_margins` -- gain, phase
  and delay margins and the sensitivity peak of a state-feedback loop broken at
  one actuator input (an LQR designed here, or any gain a caller passes)
  (:mod:`~controller.analysis.lqr`, :mod:`~controller.analysis.margins`);
* :func:`stability_map`, :func:`zero_deflection_glides` -- the least-damped
  eigenvalue over a grid of steady glides (:mod:`~controller.analysis.maps`);
* :func:`analyze_glide` -- all of the above at one steady glide, as a
  :class:`GlideAnalysis` (:mod:`~controller.analysis.glide`).

Shared constants and helpers (input roles, :func:`dynamic_states`) live in
``controller.analysis._common``; every public name is re-exported here, so
``from controller.analysis import X`` works for all of them.

Input roles
-----------
The analyses speak of a *pitch actuator* (``delta_cmd`` of the htauv; the
Slocum-like glider has no elevator, so its sliding mass, ``slider_speed_cmd``,
takes that role) and a *buoyancy actuator* (``piston_speed_cmd``, or
``ballast_rate_cmd`` of the Slocum). :func:`pitch_input` and
:func:`buoyancy_input` pick them from the model's input names.

Structural zero eigenvalues
---------------------------
The path states ``x`` and ``z`` enter no state equation (their columns of
``A`` are zero) and the integrating actuators (piston, sliding mass, ballast)
have a zero row of ``A`` away from their stroke ends. Each contributes an
eigenvalue exactly at 0 whatever the glide; :func:`dynamic_states` names the
others, whose block of ``A`` carries every remaining eigenvalue (the matrix is
block triangular), and the stability map uses only those.
"""

from ._common import (
                      BUOYANCY_INPUTS,
                      DEFAULT_MEASURED,
                      DOMINANT_SHARE,
                      PITCH_INPUTS,
                      buoyancy_input,
                      dynamic_states,
                      pitch_input,
)
from .eigenmodes import Mode, least_damped, modes, participation_factors
from .frequency import (
                      NUM_NOISE,
                      PoleZero,
                      bode_data,
                      default_frequencies,
                      pole_zero,
                      standard_transfer_functions,
                      transfer_function,
)
from .glide import JSON_BODE_POINTS, GlideAnalysis, analyze_glide
from .lqr import DEFAULT_MAX_INPUT, DEFAULT_MAX_STATE, LqrDesign, design_lqr
from .maps import GlideFamily, StabilityMap, buoyancy_state, pitch_state, stability_map, zero_deflection_glides
from .margins import PREVIOUS_SUFFIX, Margins, broken_loop, closed_loop_poles, loop_margins, margins_of_loop
from .structure import EIG_CLUSTER_TOL, PBH_TOL, RankTest, controllability, observability

__all__ = [
    "BUOYANCY_INPUTS", "DEFAULT_MAX_INPUT", "DEFAULT_MAX_STATE", "DEFAULT_MEASURED", "DOMINANT_SHARE",
    "EIG_CLUSTER_TOL", "JSON_BODE_POINTS", "NUM_NOISE", "PBH_TOL", "PITCH_INPUTS", "PREVIOUS_SUFFIX",
    "GlideAnalysis", "GlideFamily", "LqrDesign", "Margins", "Mode", "PoleZero", "RankTest", "StabilityMap",
    "analyze_glide", "bode_data", "broken_loop", "buoyancy_input", "buoyancy_state", "closed_loop_poles",
    "controllability", "default_frequencies", "design_lqr", "dynamic_states", "least_damped", "loop_margins",
    "margins_of_loop", "modes", "observability", "participation_factors", "pitch_input", "pitch_state",
    "pole_zero", "stability_map", "standard_transfer_functions", "transfer_function", "zero_deflection_glides",
]
