"""A mission plan flown leg by leg: gliding, descending, level inspection on the thrusters, hovering, surfacing.

Each leg of a :class:`controller.missions.plan.MissionPlan` becomes one or two phases (:class:`PhaseSpec`), each
with its trim, built once before the run:

========  ==============  ============================================================================
leg       phases          completes when
========  ==============  ============================================================================
glide     dive, climb     the last climb turns at ``shallow_depth`` (the sawtooth's turn rule)
descend   dive            the depth, extrapolated ``mission.turn_lead_time`` ahead, reaches ``depth``
inspect   level           the distance dead-reckoned since the leg began reaches ``distance``
hover     hover           ``duration`` has passed since the vehicle settled at the depth (within
                          :data:`HOVER_SETTLED_DEPTH` of it, depth rate below :data:`HOVER_SETTLED_RATE`)
surface   climb           the extrapolated depth reaches the envelope's top plus :data:`SURFACE_MARGIN`
========  ==============  ============================================================================

A leg that has not completed within its timeout ends the mission with a status naming the leg and
what it was waiting for. What the vehicle decides (a glide angle, a speed the thrusters reach, a
depth where the piston can make the vehicle neutral, a leg that can complete at all) is checked
when the mission is built, before any run, each refusal naming the leg and key.

Glides use the settings' piston set points (``mission.piston_dive``, ``mission.piston_climb``) and
turn lead time; level flight holds the depth, the pitch (the plan's, else the least-thrust trim's)
and the surge speed of its trim, with the elevator's sign per ``mpc.level.elevator``; a hover holds
the depth with the piston alone, elevator and thrust at zero (neither has authority at rest).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from controller.missions.closed_loop import run_mission
from controller.missions.plan import TIMEOUT_MARGIN, TIMEOUT_SLACK, Leg, MissionPlan
from controller.modes.phases import STATUS_COMPLETED, Navigation, Phase, PhaseSpec, glide_phase, held_thrust, turn
from controller.settings import Settings
from plant.errors import ParameterError, TrimError
from plant.model import GliderModel
from plant.trim import hover, steady_level

if TYPE_CHECKING:
    from controller.missions.result import MissionResult
    from controller.modes.interface import MissionController

HOVER_SETTLED_RATE = 0.05
"""m/s: a hover is timed from when the depth rate stays below this..."""
HOVER_SETTLED_DEPTH = 0.5
"""m: ...within this distance of the hover depth."""
SURFACE_MARGIN = 0.5
"""m: a surface leg completes this far below the envelope's top."""
HOVER_COST_STATES = ("z", "v3", "d_p")
"""What a hover's cost weighs: at rest heave and piston are decoupled from the pitch, which has no
damping there and which the piston cannot steer."""

LegKey = tuple[int, Phase]
"""The key of a phase in :attr:`PlanMission.phases`: the leg's index and the phase."""


class PlanMission:
    """The phase logic and phase data of a mission plan (the interface of :class:`controller.modes.phases.Mission`).

    Parameters
    ----------
    model : GliderModel
        An HTAUV model (elevator, piston; thrusters for inspect legs).
    plan : MissionPlan
    settings : Settings
        The piston set points and turn lead time of the glides (``mission``), the elevator's sign in
        level flight (``mpc.level.elevator``).

    Raises
    ------
    ParameterError
        If a leg cannot be flown by this vehicle or can never complete, naming the leg and key.
    """

    def __init__(self, model: GliderModel, plan: MissionPlan, settings: Settings) -> None:
        if not (model.has_elevator and model.has_piston):
            raise ParameterError(f"{plan.source}: a mission plan needs a vehicle with an elevator and a piston. "
                                 f"Got a {model.kind} model instead.")
        self.model = model
        self.plan = plan
        self.settings = settings
        self.legs = plan.legs
        self.phases: dict[Hashable, PhaseSpec] = {}
        self._ends: list[float] = []
        self.timeouts: list[float] = []
        depth = plan.start_depth
        for leg in plan.legs:
            for phase, spec in self._leg_phases(leg).items():
                self.phases[(leg.index, phase)] = spec
            end = self._end_depth(leg, depth)
            self.timeouts.append(self._timeout(leg, depth, end))
            self._ends.append(end)
            depth = end
        self.reset()

    # ------------------------------------------------------------------ building
    def _leg_phases(self, leg: Leg) -> dict[Phase, PhaseSpec]:
        m, s = self.model, self.settings.mission
        angle = leg.get("glide_angle")
        where = f"{leg.label} 'glide_angle' {math.degrees(angle or 0.0):.4g} deg"
        try:
            if leg.kind == "glide":
                return {Phase.DIVE: glide_phase(m, Phase.DIVE, angle, s.piston_dive, where, leg.index),
                        Phase.CLIMB: glide_phase(m, Phase.CLIMB, angle, s.piston_climb, where, leg.index)}
            if leg.kind == "descend":
                return {Phase.DIVE: glide_phase(m, Phase.DIVE, angle, s.piston_dive, where, leg.index)}
            if leg.kind == "surface":
                return {Phase.CLIMB: glide_phase(m, Phase.CLIMB, angle, s.piston_climb, where, leg.index)}
        except TrimError as exc:
            raise self.plan.error(leg, "glide_angle", f"cannot be flown: {exc}") from None
        if leg.kind == "inspect":
            return {Phase.LEVEL: self._level_phase(leg)}
        return {Phase.HOVER: self._hover_phase(leg)}

    def _level_phase(self, leg: Leg) -> PhaseSpec:
        m = self.model
        if not m.has_thruster:
            raise self.plan.error(leg, "kind", f"needs thrusters; the '{m.params.name}' parameter set has none "
                                               "(no [thruster] section)")
        try:
            trim = steady_level(m, leg["depth"], leg["speed"], leg["pitch"])
        except TrimError as exc:
            key = "pitch" if leg["pitch"] is not None and "thrust" not in str(exc) else "speed"
            raise self.plan.error(leg, key, f"cannot be flown: {exc}") from None
        max_angle = m.actuator("delta_cmd").high
        sign = self.settings.mpc.level.elevator
        elevator = {"either": (-max_angle, max_angle), "positive": (0.0, max_angle),
                    "negative": (-max_angle, 0.0)}[sign]
        if not elevator[0] <= trim["delta"] <= elevator[1]:
            raise self.plan.error(leg, "pitch" if leg["pitch"] is not None else "speed",
                                  f"needs the elevator at {math.degrees(trim['delta']):.3g} deg in level flight, "
                                  f"which 'mpc.level.elevator' = \"{sign}\" forbids")
        side = 1 if (trim["delta"] > 0 or (trim["delta"] == 0 and elevator[1] > 0)) else -1
        return PhaseSpec(Phase.LEVEL, trim, {"delta_cmd": elevator},
                         {"z": leg["depth"], "theta": trim["theta"], "v1": trim["v1"]},
                         tracked=("z",), side=side, leg=leg.index)

    def _hover_phase(self, leg: Leg) -> PhaseSpec:
        try:
            trim = hover(self.model, leg["depth"])
        except TrimError as exc:
            raise self.plan.error(leg, "depth", f"cannot be held: {exc}") from None
        bounds = {"delta_cmd": (0.0, 0.0), **held_thrust(self.model)}
        return PhaseSpec(Phase.HOVER, trim, bounds, {"z": leg["depth"]}, tracked=("z",),
                         cost_states=HOVER_COST_STATES, leg=leg.index)

    def _end_depth(self, leg: Leg, start: float) -> float:
        """The depth a leg ends at (m); refuses a descent that cannot reach its depth."""
        if leg.kind == "glide":
            return leg["shallow_depth"]
        if leg.kind == "surface":
            return self.plan.envelope[0]
        if leg.kind == "descend" and not leg["depth"] > start:
            raise self.plan.error(leg, "depth", f"{leg['depth']:g} m is not below {start:g} m, where the vehicle "
                                                "is when the leg begins: a descent never reaches it")
        return leg["depth"]

    def _timeout(self, leg: Leg, start: float, end: float) -> float:
        """The leg's timeout (s): the plan's, which must exceed the least time the leg takes, or
        :data:`TIMEOUT_MARGIN` times the expected duration plus :data:`TIMEOUT_SLACK`."""
        expected = self._expected_duration(leg, start, end)
        given = leg.get("timeout")
        if given is None:
            return TIMEOUT_MARGIN * expected + TIMEOUT_SLACK
        if given <= expected:
            raise self.plan.error(leg, "timeout", f"{given:g} s is shorter than the {expected:.4g} s the leg takes "
                                                  "at its trim: it can never complete")
        return float(given)

    def _expected_duration(self, leg: Leg, start: float, end: float) -> float:
        phases = {p: self.phases[(leg.index, p)] for p in Phase if (leg.index, p) in self.phases}
        if leg.kind == "inspect":
            return leg["distance"] / phases[Phase.LEVEL].trim["V"]
        if leg.kind == "hover":
            return leg["duration"]
        rate = {p: abs(spec.trim["z_dot"]) for p, spec in phases.items()}
        if leg.kind == "glide":
            span = leg["deep_depth"] - leg["shallow_depth"]
            return (abs(leg["deep_depth"] - start) / rate[Phase.DIVE]
                    + leg["cycles"] * span / rate[Phase.CLIMB] + (leg["cycles"] - 1) * span / rate[Phase.DIVE])
        return abs(end - start) / rate[Phase.DIVE if leg.kind == "descend" else Phase.CLIMB]

    # ------------------------------------------------------------------ the Mission interface
    @property
    def depth_envelope(self) -> tuple[float, float]:
        """``(top, bottom)`` of the plan's depth envelope (m, positive down)."""
        return self.plan.envelope

    @property
    def max_duration(self) -> float:
        """The longest the mission may run (s): the sum of the legs' timeouts."""
        return float(sum(self.timeouts))

    @property
    def key(self) -> LegKey:
        """The current phase's key in :attr:`phases`."""
        return self._key

    @property
    def spec(self) -> PhaseSpec:
        return self.phases[self._key]

    @property
    def phase(self) -> Phase:
        return self._key[1]

    @property
    def leg(self) -> Leg:
        """The current leg."""
        return self.legs[self._key[0]]

    def reset(self) -> None:
        """Back to the start of the first leg."""
        self.done = False
        self.status = ""
        self.events: list[tuple[float, int, str]] = []
        """``(t, leg, event)`` of every leg start, turn and end, in order."""
        self._start_leg(0, Navigation(0.0, self.plan.start_depth, 0.0))

    def _start_leg(self, index: int, nav: Navigation) -> None:
        self._key = (index, self._first_phase(self.legs[index], nav.depth))
        self._leg_start = nav.t
        self._leg_distance = nav.distance
        self._settled_at: float | None = None
        self._turns = 0
        self._cycles = 0
        self.events.append((nav.t, index, "start"))

    @staticmethod
    def _first_phase(leg: Leg, depth: float) -> Phase:
        """The phase a leg begins in at a depth (a glide leg below its deep depth begins climbing)."""
        if leg.kind == "glide":
            return Phase.DIVE if depth < leg["deep_depth"] else Phase.CLIMB
        return {"descend": Phase.DIVE, "surface": Phase.CLIMB, "inspect": Phase.LEVEL, "hover": Phase.HOVER}[leg.kind]

    def initial_state(self) -> np.ndarray:
        """The start of the plan, shape (nx,): at rest and neutral at the start depth, or (``start.rest =
        false``) in the first phase's steady state there."""
        if self.plan.start_at_rest:
            return self.rest_state()
        x = self.phases[self._first_key()].trim.x.copy()
        x[self.model.state_index("x")] = 0.0
        x[self.model.state_index("z")] = self.plan.start_depth
        return x

    def _first_key(self) -> LegKey:
        leg = self.legs[0]
        return (0, self._first_phase(leg, self.plan.start_depth))

    def rest_state(self) -> np.ndarray:
        """At rest and neutral at the plan's start depth, shape (nx,)."""
        return self.model.rest_state(self.plan.start_depth)

    def update(self, nav: Navigation) -> bool:
        """Advance the leg logic; True if the phase changed (a turn or a new leg)."""
        if self.done:
            return False
        leg = self.leg
        elapsed = nav.t - self._leg_start
        if elapsed > self.timeouts[leg.index]:
            self.done = True
            self.status = (f"{leg.label} did not complete within its timeout of {self.timeouts[leg.index]:g} s: "
                           f"{self._waiting_for(leg, nav)}")
            self.events.append((nav.t, leg.index, "timeout"))
            return False
        if leg.kind == "glide":
            turned = turn(self.phase, nav, leg["shallow_depth"], leg["deep_depth"],
                          self.settings.mission.turn_lead_time)
            if turned is None:
                return False
            self._turns += 1
            if turned is Phase.DIVE:  # a climb turned at the shallow depth: one cycle done
                self._cycles += 1
                if self._cycles >= leg["cycles"]:
                    return self._next_leg(nav)
            self._key = (leg.index, turned)
            self.events.append((nav.t, leg.index, f"turn to {turned.name.lower()}"))
            return True
        if self._leg_complete(leg, nav):
            return self._next_leg(nav)
        return False

    def _leg_complete(self, leg: Leg, nav: Navigation) -> bool:
        ahead = nav.depth + nav.depth_rate * self.settings.mission.turn_lead_time
        if leg.kind == "descend":
            return ahead >= leg["depth"]
        if leg.kind == "surface":
            return ahead <= self.plan.envelope[0] + SURFACE_MARGIN
        if leg.kind == "inspect":
            return nav.distance - self._leg_distance >= leg["distance"]
        settled = abs(nav.depth - leg["depth"]) <= HOVER_SETTLED_DEPTH and abs(nav.depth_rate) < HOVER_SETTLED_RATE
        if settled and self._settled_at is None:
            self._settled_at = nav.t
            self.events.append((nav.t, leg.index, "settled"))
        return self._settled_at is not None and nav.t - self._settled_at >= leg["duration"]

    def _waiting_for(self, leg: Leg, nav: Navigation) -> str:
        if leg.kind == "glide":
            return f"{self._cycles} of {leg['cycles']} cycles done ({self._turns} turns), at {nav.depth:.3g} m"
        if leg.kind in ("descend", "surface"):
            target = leg["depth"] if leg.kind == "descend" else self.plan.envelope[0] + SURFACE_MARGIN
            return f"at {nav.depth:.3g} m, not yet at {target:g} m"
        if leg.kind == "inspect":
            return f"{nav.distance - self._leg_distance:.4g} m of {leg['distance']:g} m travelled"
        if self._settled_at is None:
            return (f"never settled at {leg['depth']:g} m (depth {nav.depth:.3g} m, rate {nav.depth_rate:.3g} m/s)")
        return f"settled at t = {self._settled_at:g} s, {nav.t - self._settled_at:.4g} s of {leg['duration']:g} s held"

    def _next_leg(self, nav: Navigation) -> bool:
        index = self._key[0]
        self.events.append((nav.t, index, "end"))
        if index + 1 == len(self.legs):
            self.done = True
            self.status = STATUS_COMPLETED
            return False
        self._start_leg(index + 1, nav)
        return True

    def leg_times(self) -> list[tuple[float, float | None]]:
        """``(start, end)`` time (s) of each leg reached so far (``end`` None while it runs)."""
        starts = {leg: t for t, leg, e in self.events if e == "start"}
        ends = {leg: t for t, leg, e in self.events if e in ("end", "timeout")}
        return [(starts[i], ends.get(i)) for i in sorted(starts)]

    def describe(self) -> str:
        """One line: the plan's name and legs."""
        kinds = ", ".join(leg.kind for leg in self.legs)
        return f"plan '{self.plan.name}': {len(self.legs)} legs ({kinds})"


def fly_plan(controllers: Sequence[MissionController], *, seed: int = 0,
             progress: Callable[[str], Callable[[float], None]] | None = None, **run: Any) -> list[MissionResult]:
    """Fly each controller's plan from the plan's start through :func:`controller.missions.closed_loop.run_mission`
    (same noise seed for all); ``progress(name)`` gives each run's progress callback, ``run`` more
    arguments of ``run_mission`` (a plant, a disturbance)."""
    return [run_mission(c, seed=seed, progress=progress(c.name) if progress is not None else None, **run)
            for c in controllers]
