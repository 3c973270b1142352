"""The modes a controller flies and what every mission shares: phases, their specs, the mission protocol.

- :class:`Phase`: the mode (dive, climb, level, hover), the integer the logs store;
- :class:`PhaseSpec`: everything phase-specific (trim, input bounds, set points, cost states);
- :class:`Mission`: the interface a controller drives (``phases``, ``key``, ``spec``, ``update(Navigation)``,
  ``done``, ``status``), met by :class:`controller.modes.sawtooth.SawtoothMission` and
  :class:`controller.missions.plan_flight.PlanMission`;
- :func:`glide_phase` and :func:`turn`: the glide modes' trim and turn rule, shared by both missions.

Gliding follows the source paper's elevator rule: net buoyancy heavy (piston ``d_p > 0``) with the
elevator in ``[0, +delta_max]`` diving, light with it in ``[-delta_max, 0]`` climbing.
"""

from __future__ import annotations

import enum
import functools
from collections.abc import Hashable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from plant.errors import TrimError
from plant.model import Actuator, GliderModel
from plant.trim import TrimPoint, steady_glide


class Phase(enum.IntEnum):
    """Mission phase (the mode the controller flies); the integer value is what the logs store."""

    DIVE = 0
    CLIMB = 1
    LEVEL = 2
    HOVER = 3


GLIDE_PHASES = (Phase.DIVE, Phase.CLIMB)
"""The phases of gliding (no thrust, the elevator's sign scheduled)."""


@dataclass(frozen=True)
class Navigation:
    """What the mission logic sees of the vehicle at a step (the controller's estimates).

    Attributes
    ----------
    t : float
        Time (s).
    depth, depth_rate : float
        m and m/s, positive down.
    distance : float
        Horizontal distance travelled since the start (m), dead-reckoned through the water.
    """

    t: float
    depth: float
    depth_rate: float
    distance: float = 0.0


@dataclass(frozen=True)
class PhaseSpec:
    """Everything phase-specific: trim, input bounds, set points.

    Attributes
    ----------
    phase : Phase
    trim : TrimPoint
        The phase's steady state: a steady glide at the mission's glide angle with the piston at its set
        point, level flight at the leg's depth and speed, or hover.
    input_bounds : dict of str to (float, float)
        ``(low, high)`` of the inputs this phase restricts beyond their actuator limits (the
        elevator's sign bound), by input name. An input with ``low == high`` is held there (the
        thrust while gliding; elevator and thrust in a hover): the QP leaves it out.
    setpoints : dict of str to float
        The states the phase holds in steady state and their values (pitch of the steady glide,
        piston set point; depth, pitch and surge speed in level flight; depth in a hover), by state
        name, one per free input.
    tracked : tuple of str
        Path states the phase holds (the depth of level flight and hover): weighed in its cost.
    side : int or None
        Side of ``delta = 0`` whose one-sided derivative the phase model takes (+1, -1); by default that
        of the elevator's sign bound.
    weights : dict of str to float or None
        The phase's stage-cost weights, if not the settings' (:func:`controller.mpc.controller.phase_weights`).
    cost_states : tuple of str or None
        The states the phase's cost weighs, if not all but the path states (and ``tracked``).
    leg : int
        The plan leg the phase belongs to (0 in a sawtooth mission).
    """

    phase: Phase
    trim: TrimPoint
    input_bounds: dict[str, tuple[float, float]]
    setpoints: dict[str, float]
    tracked: tuple[str, ...] = ()
    side: int | None = None
    weights: dict[str, float] | None = None
    cost_states: tuple[str, ...] | None = None
    leg: int = 0

    def bounds(self, actuator: Actuator) -> tuple[float, float]:
        """``(low, high)`` of an actuator's input in this phase."""
        return self.input_bounds.get(actuator.input, (actuator.low, actuator.high))

    @functools.cached_property
    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """``(low, high)`` of every input in this phase, in model order, shapes (nu,)."""
        bounds = [self.bounds(a) for a in self.trim.model.actuators]
        return np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])

    @property
    def free_inputs(self) -> tuple[str, ...]:
        """The inputs the phase's controller moves (not held by ``low == high``), in model order."""
        return tuple(a.input for a in self.trim.model.actuators if self.bounds(a)[0] < self.bounds(a)[1])

    @property
    def elevator_bounds(self) -> tuple[float, float]:
        """``(low, high)`` of the elevator command in this phase (rad)."""
        return self.bounds(self.trim.model.actuator("delta_cmd"))

    @property
    def elevator_side(self) -> int:
        """The side of ``delta = 0`` the phase's model is linearised on: +1 diving, -1 climbing (the
        one-sided derivative of the elevator drag there, :func:`plant.linearize.linearize`)."""
        if self.side is not None:
            return self.side
        return 1 if self.elevator_bounds[0] >= 0.0 else -1

    @property
    def piston_setpoint(self) -> float:
        """Piston displacement the phase drives to (m): its set point, or the trim's."""
        return self.setpoints.get("d_p", self.trim["d_p"])

    @property
    def pitch_reference(self) -> float:
        """Pitch the phase holds (rad): its set point, or the trim's."""
        return self.setpoints.get("theta", self.trim["theta"])


def held_thrust(model: GliderModel) -> dict[str, tuple[float, float]]:
    """The input bound that holds the thrust at zero (nothing without thrusters)."""
    return {"thrust_cmd": (0.0, 0.0)} if model.has_thruster else {}


def glide_phase(model: GliderModel, phase: Phase, glide_angle: float, piston: float, where: str,
                leg: int = 0) -> PhaseSpec:
    """The dive or climb phase at a glide angle (rad) with the piston at its set point (m), the elevator's
    sign scheduled and no thrust. ``where`` names the settings (or plan keys) a trim error quotes."""
    max_angle = model.actuator("delta_cmd").high
    bounds = (0.0, max_angle) if phase is Phase.DIVE else (-max_angle, 0.0)
    try:
        trim = steady_glide(model, glide_angle=glide_angle, climb=phase is Phase.CLIMB, piston=piston)
    except TrimError as exc:
        raise TrimError(f"the {phase.name.lower()} phase ({where}): {exc}") from None
    return PhaseSpec(phase, trim, {"delta_cmd": bounds, **held_thrust(model)}, {"theta": trim["theta"], "d_p": piston},
                     leg=leg)


class Mission(Protocol):
    """What a controller needs of a mission (:class:`SawtoothMission`,
    :class:`controller.missions.plan_flight.PlanMission`)."""

    done: bool
    status: str

    @property
    def phases(self) -> Mapping[Any, PhaseSpec]: ...

    @property
    def key(self) -> Hashable: ...

    @property
    def spec(self) -> PhaseSpec: ...

    @property
    def depth_envelope(self) -> tuple[float, float]: ...

    @property
    def max_duration(self) -> float: ...

    def reset(self) -> None: ...

    def update(self, nav: Navigation) -> bool: ...

    def initial_state(self) -> np.ndarray: ...

    def rest_state(self) -> np.ndarray: ...

    def describe(self) -> str: ...


STATUS_COMPLETED = "completed"
"""The status of a mission that ended as planned."""


def turn(phase: Phase, nav: Navigation, shallow: float, deep: float, lead_time: float) -> Phase | None:
    """The glide phase to turn to, or None: a dive turns when the depth, extrapolated ``lead_time``
    seconds ahead at the current rate, reaches ``deep``; a climb when it reaches ``shallow``."""
    ahead = nav.depth + nav.depth_rate * lead_time
    if phase is Phase.DIVE and ahead >= deep:
        return Phase.CLIMB
    if phase is Phase.CLIMB and ahead <= shallow:
        return Phase.DIVE
    return None
