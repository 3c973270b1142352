"""Stability and frequency analysis of the linearised vehicle model, through python-control.

Everything here starts from a :class:`plant.linearize.LinearModel` (deviation
coordinates around a trim point: a steady glide, level flight or hover) and returns plain
dataclasses of numbers:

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
* :func:`analyze_trim` -- all of the above at one trim point, as a
  :class:`TrimAnalysis` (:mod:`~controller.analysis.trim_analysis`; also under the earlier names
  :func:`analyze_glide` and :class:`GlideAnalysis`).

Every decision on a computed number (an eigenvalue zero, real or oscillatory, a mode decaying, a rank,
a PBH rank drop, a structural zero, a loop integrating) uses a tolerance relative to the problem's
scale, each named once in :mod:`~controller.analysis.tolerances`.

Shared constants and helpers (input roles, :func:`operating_inputs`, :func:`vehicle_dynamics`,
:func:`dynamic_states`) live in ``controller.analysis._common``; every public name is re-exported
here, so ``from controller.analysis import X`` works for all of them.

Input roles
-----------
The analyses speak of a *pitch actuator* (``delta_cmd`` of the htauv; the
Slocum-like glider has no elevator, so its sliding mass, ``slider_speed_cmd``,
takes that role) and a *buoyancy actuator* (``piston_speed_cmd``, or
``ballast_rate_cmd`` of the Slocum), and the *thrusters* (``thrust_cmd``) of a vehicle that has
them. :func:`pitch_input`, :func:`buoyancy_input` and :func:`thrust_input` pick them from the
model's input names; :func:`operating_inputs` says which are in use at the operating point (the
thrusters not in a glide, where they are off).

Energy accumulators
-------------------
The states ``E_propulsion``, ``E_buoyancy`` and ``E_hotel`` integrate the electric powers and feed
nothing back. They are no part of the vehicle's dynamics: every analysis drops them first
(:func:`vehicle_dynamics`), so they appear as neither modes nor integrators, and a gain has no
columns for them.

Structural zero eigenvalues
---------------------------
The path states ``x`` and ``z`` enter no state equation (their columns of
``A`` are zero; that of ``z`` in a uniform water column) and the integrating actuators
(piston, sliding mass, ballast) have a zero row of ``A`` away from their stroke ends. Each contributes an
eigenvalue exactly at 0 whatever the glide; :func:`dynamic_states` names the
others, whose block of ``A`` carries every remaining eigenvalue (the matrix is
block triangular), and the stability map uses only those.
"""

from ._common import (
                      ACCUMULATOR_STATES,
                      BUOYANCY_INPUTS,
                      DEFAULT_MEASURED,
                      DOMINANT_SHARE,
                      PITCH_INPUTS,
                      THRUST_INPUTS,
                      at_rest,
                      buoyancy_input,
                      dynamic_states,
                      held_path_states,
                      input_label,
                      operating_inputs,
                      pitch_input,
                      thrust_input,
                      vehicle_dynamics,
)
from .eigenmodes import Mode, least_damped, modes, participation_factors
from .frequency import (
                      PoleZero,
                      bode_data,
                      default_frequencies,
                      pole_zero,
                      responds,
                      standard_pairs,
                      standard_transfer_functions,
                      transfer_function,
)
from .lqr import DEFAULT_MAX_INPUT, DEFAULT_MAX_STATE, LqrDesign, design_lqr
from .maps import GlideFamily, StabilityMap, buoyancy_state, pitch_state, stability_map, zero_deflection_glides
from .margins import PREVIOUS_SUFFIX, Margins, broken_loop, closed_loop_poles, loop_margins, margins_of_loop
from .structure import RankTest, controllability, moves_vehicle, observability, scaled_pair
from .tolerances import EIG_CLUSTER_TOL, NUM_NOISE, PBH_TOL, RANK_RTOL, ZERO_EIG_RTOL
from .trim_analysis import (
                      JSON_BODE_POINTS,
                      GlideAnalysis,
                      TrimAnalysis,
                      analyze_glide,
                      analyze_trim,
                      no_authority_reason,
)

__all__ = [
    "ACCUMULATOR_STATES", "BUOYANCY_INPUTS", "DEFAULT_MAX_INPUT", "DEFAULT_MAX_STATE", "DEFAULT_MEASURED",
    "DOMINANT_SHARE", "EIG_CLUSTER_TOL", "JSON_BODE_POINTS", "NUM_NOISE", "PBH_TOL", "PITCH_INPUTS",
    "PREVIOUS_SUFFIX", "RANK_RTOL", "THRUST_INPUTS", "ZERO_EIG_RTOL",
    "GlideAnalysis", "GlideFamily", "LqrDesign", "Margins", "Mode", "PoleZero", "RankTest", "StabilityMap",
    "TrimAnalysis", "analyze_glide", "analyze_trim", "at_rest", "bode_data", "broken_loop", "buoyancy_input",
    "buoyancy_state",
    "closed_loop_poles", "controllability", "default_frequencies", "design_lqr", "dynamic_states",
    "held_path_states", "input_label", "least_damped", "loop_margins", "margins_of_loop", "modes",
    "moves_vehicle", "no_authority_reason", "observability", "operating_inputs", "participation_factors",
    "pitch_input", "pitch_state", "pole_zero", "responds", "scaled_pair", "stability_map", "standard_pairs",
    "standard_transfer_functions", "thrust_input", "transfer_function", "vehicle_dynamics",
    "zero_deflection_glides",
]
