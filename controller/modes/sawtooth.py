"""The sawtooth mission: dive to a target depth, climb to a shallow depth, repeat.

A mission has two phases, each with its steady glide (trim point) at the
requested glide angle and the phase's piston set point:

- ``DIVE``: net buoyancy heavy (piston ``d_p > 0``), elevator in ``[0, +delta_max]``;
- ``CLIMB``: net buoyancy light (``d_p < 0``), elevator in ``[-delta_max, 0]``.

With the piston fixed at its set point the trim solves for the elevator angle
(positive diving, negative climbing), so the glide angle is reached by the
elevator, as the source paper recommends. The supervisor turns when the depth,
extrapolated ``turn_lead_time`` seconds ahead at the current depth rate,
reaches the turning depth: the piston needs tens of seconds to reverse the net
buoyancy, during which the vehicle keeps sinking (rising).

The mission starts at ``surface_depth`` in the dive phase's steady glide (a
launch at glide speed; :meth:`SawtoothMission.rest_state` gives the start at rest
instead) and ends when the last climb turns at the shallow depth."""

from __future__ import annotations

import math

import numpy as np

from controller.modes.phases import STATUS_COMPLETED, Navigation, Phase, PhaseSpec, glide_phase, turn
from controller.settings import MissionSettings
from plant.errors import TrimError
from plant.model import GliderModel
from plant.trim.scale import parameter_values
from plant.water import check_water_column


class SawtoothMission:
    """Phase logic and phase data of a sawtooth mission.

    Parameters
    ----------
    model : GliderModel
        An HTAUV model.
    settings : MissionSettings

    Raises
    ------
    TrimError
        If either phase has no steady glide at the requested glide angle and piston set point.
    ParameterError
        If the water column is not physical down to ``mission.deep_depth``.
    """

    def __init__(self, model: GliderModel, settings: MissionSettings) -> None:
        if not (model.has_elevator and model.has_piston):
            raise TrimError(f"the sawtooth mission needs a vehicle with an elevator and a piston. "
                            f"Got a {model.kind} model instead.")
        self.model = model
        self.settings = settings
        check_water_column(parameter_values(model), len(model.params.environment.density_table),
                           settings.deep_depth, f"the mission ('mission.deep_depth' {settings.deep_depth:g} m)")
        lo, hi = model.actuator_state_bounds["d_p"]
        for key, value in (("mission.piston_dive", settings.piston_dive),
                           ("mission.piston_climb", settings.piston_climb)):
            if not lo < value < hi:
                raise TrimError(f"The '{key}' set point must lie inside the piston stroke ({lo}, {hi}) m "
                                f"(not at an end stop). Got {value!r} instead.")
        angle = f"'mission.glide_angle' {math.degrees(settings.glide_angle):.4g} deg"
        self.phases: dict[Phase, PhaseSpec] = {
            phase: glide_phase(model, phase, settings.glide_angle, piston, f"{angle}, '{key}' {piston:g} m")
            for phase, piston, key in ((Phase.DIVE, settings.piston_dive, "mission.piston_dive"),
                                       (Phase.CLIMB, settings.piston_climb, "mission.piston_climb"))}
        self.reset()

    def reset(self) -> None:
        """Back to the start: dive phase, no turn made."""
        self.phase = Phase.DIVE
        self.turns = 0
        self.done = False
        self.status = ""

    @property
    def key(self) -> Phase:
        """The key of the current phase in :attr:`phases` (the phase itself in a sawtooth mission)."""
        return self.phase

    @property
    def spec(self) -> PhaseSpec:
        """The current phase's data."""
        return self.phases[self.phase]

    def initial_state(self) -> np.ndarray:
        """The dive's steady glide at the surface depth, shape (nx,)."""
        x = self.phases[Phase.DIVE].trim.x.copy()
        x[self.model.state_index("x")] = 0.0
        x[self.model.state_index("z")] = self.settings.surface_depth
        return x

    def rest_state(self) -> np.ndarray:
        """At rest and neutral at the surface depth (:meth:`~plant.model.GliderModel.rest_state`), shape (nx,):
        the paper's suspended start, for ``run_mission(..., x0=mission.rest_state())``."""
        return self.model.rest_state(self.settings.surface_depth)

    @property
    def depth_envelope(self) -> tuple[float, float]:
        """``(top, bottom)`` of the depth envelope (m, positive down)."""
        return self.settings.surface_depth, self.settings.deep_depth

    @property
    def max_duration(self) -> float:
        """The longest the mission may run (s)."""
        return self.settings.max_duration

    def update(self, nav: Navigation) -> bool:
        """Advance the phase logic with the controller's view of the vehicle.

        Returns True if the phase changed. After the last climb turn ``done`` is set.
        """
        s = self.settings
        turned = turn(self.phase, nav, s.shallow_depth, s.deep_depth, s.turn_lead_time)
        if turned is None:
            return False
        self.turns += 1
        if turned is Phase.DIVE and self.turns >= 2 * s.cycles:
            self.done = True
            self.status = STATUS_COMPLETED
            return False
        self.phase = turned
        return True

    def describe(self) -> str:
        """One line: cycles, glide angle, depths, piston set points."""
        s = self.settings
        return (f"{s.cycles} cycle(s) between {s.shallow_depth:g} and {s.deep_depth:g} m at "
                f"{math.degrees(s.glide_angle):.1f} deg, piston {s.piston_dive * 1e3:+.0f}/"
                f"{s.piston_climb * 1e3:+.0f} mm")
