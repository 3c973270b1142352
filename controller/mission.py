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
instead) and ends when the last climb turns at the shallow depth.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from controller.settings import MissionSettings
from plant.errors import TrimError
from plant.model import Actuator, GliderModel
from plant.trim import TrimPoint, steady_glide


class Phase(enum.IntEnum):
    """Mission phase; the integer value is what the logs store."""

    DIVE = 0
    CLIMB = 1


@dataclass(frozen=True)
class PhaseSpec:
    """Everything phase-specific: trim, input bounds, set points.

    Attributes
    ----------
    phase : Phase
    trim : TrimPoint
        Steady glide at the mission's glide angle with the piston at its set point.
    input_bounds : dict of str to (float, float)
        ``(low, high)`` of the inputs this phase restricts beyond their actuator limits (the
        elevator's sign bound), by input name.
    setpoints : dict of str to float
        The states the phase holds in steady state and their values (pitch of the steady glide,
        piston set point), by state name.
    """

    phase: Phase
    trim: TrimPoint
    input_bounds: dict[str, tuple[float, float]]
    setpoints: dict[str, float]

    def bounds(self, actuator: Actuator) -> tuple[float, float]:
        """``(low, high)`` of an actuator's input in this phase."""
        return self.input_bounds.get(actuator.input, (actuator.low, actuator.high))

    @property
    def elevator_bounds(self) -> tuple[float, float]:
        """``(low, high)`` of the elevator command in this phase (rad)."""
        return self.input_bounds["delta_cmd"]

    @property
    def elevator_side(self) -> int:
        """The side of ``delta = 0`` the phase's elevator bound allows: +1 diving, -1 climbing (the one-sided
        derivative of the elevator drag there, :func:`plant.linearize.linearize`)."""
        return 1 if self.elevator_bounds[0] >= 0.0 else -1

    @property
    def piston_setpoint(self) -> float:
        """Piston displacement the phase drives to (m)."""
        return self.setpoints["d_p"]

    @property
    def pitch_reference(self) -> float:
        """Pitch of the phase's steady glide (rad)."""
        return self.setpoints["theta"]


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
    """

    def __init__(self, model: GliderModel, settings: MissionSettings) -> None:
        if model.kind != "htauv":
            raise TrimError(f"the sawtooth mission needs an htauv model (elevator and piston). "
                            f"Got a {model.kind} model instead.")
        self.model = model
        self.settings = settings
        lo, hi = model.actuator_state_bounds["d_p"]
        for key, value in (("mission.piston_dive", settings.piston_dive),
                           ("mission.piston_climb", settings.piston_climb)):
            if not lo < value < hi:
                raise TrimError(f"The '{key}' set point must lie inside the piston stroke ({lo}, {hi}) m "
                                f"(not at an end stop). Got {value!r} instead.")
        max_angle = model.actuator("delta_cmd").high
        self.phases: dict[Phase, PhaseSpec] = {}
        for phase, piston, bounds in ((Phase.DIVE, settings.piston_dive, (0.0, max_angle)),
                                      (Phase.CLIMB, settings.piston_climb, (-max_angle, 0.0))):
            key = "mission.piston_dive" if phase is Phase.DIVE else "mission.piston_climb"
            try:
                trim = steady_glide(model, glide_angle=settings.glide_angle, climb=phase is Phase.CLIMB,
                                    piston=piston)
            except TrimError as exc:
                raise TrimError(f"the {phase.name.lower()} phase ('mission.glide_angle' "
                                f"{math.degrees(settings.glide_angle):.4g} deg, '{key}' {piston:g} m): {exc}") from None
            self.phases[phase] = PhaseSpec(phase, trim, {"delta_cmd": bounds},
                                           {"theta": trim["theta"], "d_p": piston})
        self.reset()

    def reset(self) -> None:
        """Back to the start: dive phase, no turn made."""
        self.phase = Phase.DIVE
        self.turns = 0
        self.done = False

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

    def update(self, depth: float, depth_rate: float) -> bool:
        """Advance the phase logic with the current depth (m) and depth rate (m/s, down positive).

        Returns True if the phase changed. After the last climb turn ``done`` is set.
        """
        s = self.settings
        ahead = depth + depth_rate * s.turn_lead_time
        if self.phase is Phase.DIVE and ahead >= s.deep_depth:
            self.phase = Phase.CLIMB
            self.turns += 1
            return True
        if self.phase is Phase.CLIMB and ahead <= s.shallow_depth:
            self.turns += 1
            if self.turns >= 2 * s.cycles:
                self.done = True
                return False
            self.phase = Phase.DIVE
            return True
        return False

    def describe(self) -> str:
        """One line: cycles, glide angle, depths, piston set points."""
        s = self.settings
        return (f"{s.cycles} cycle(s) between {s.shallow_depth:g} and {s.deep_depth:g} m at "
                f"{math.degrees(s.glide_angle):.1f} deg, piston {s.piston_dive * 1e3:+.0f}/"
                f"{s.piston_climb * 1e3:+.0f} mm")
