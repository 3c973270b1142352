"""The leg kinds a mission plan flies, one :class:`~controller.modes.mode.LegKind` each, registered in
:data:`LEG_KINDS`:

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

Glides use the settings' piston set points (``mission.piston_dive``, ``mission.piston_climb``) and
turn lead time; level flight holds the depth, the pitch (the plan's, else the least-thrust trim's)
and the surge speed of its trim, with the elevator's sign per ``mpc.level.elevator``; a hover holds
the depth with the piston alone, elevator and thrust at zero (neither has authority at rest).

A new kind of leg is a :class:`~controller.modes.mode.LegKind` subclass here and its entry in
:data:`LEG_KINDS`: the plan reader (:mod:`controller.missions.plan`), the mission
(:class:`controller.missions.plan_flight.PlanMission`) and the leg report (:mod:`controller.reports.legs`)
ask this registry.
"""

from __future__ import annotations

import math

import numpy as np

from controller.modes.mode import LegContext, LegKind, LegProgress, LegRefusal, LegStep, LegValues, PlanKey
from controller.modes.phases import Navigation, Phase, PhaseSpec, glide_phase, held_thrust, turn
from plant.errors import ParameterError, TrimError
from plant.trim import hover, steady_level

MAX_DEPTH = 11000.0
"""m: the deepest depth a plan may name."""
DEFAULT_GLIDE_ANGLE = math.radians(25.0)
"""Glide angle (rad) of descend and surface legs that give none."""

HOVER_SETTLED_RATE = 0.05
"""m/s: a hover is timed from when the depth rate stays below this..."""
HOVER_SETTLED_DEPTH = 0.5
"""m: ...within this distance of the hover depth."""
SURFACE_MARGIN = 0.5
"""m: a surface leg completes this far below the envelope's top."""
HOVER_COST_STATES = ("z", "v3", "d_p")
"""What a hover's cost weighs: at rest heave and piston are decoupled from the pitch, which has no
damping there and which the piston cannot steer."""
LEVEL_SETTLE_TIME = 60.0
"""s: an inspect leg's depth errors count from this long after the leg began (the pull-out)."""

_GLIDE_ANGLE = PlanKey("glide_angle", float, 0.0, math.pi / 2, True, "rad", False, DEFAULT_GLIDE_ANGLE)
_DEPTH = PlanKey("depth", float, 0.0, MAX_DEPTH, True, "m", True, None)


def _glide_specs(leg: LegValues, ctx: LegContext, phases: tuple[Phase, ...]) -> dict[Phase, PhaseSpec]:
    """The glide phases of a leg at its glide angle, with the settings' piston set points."""
    s = ctx.settings.mission
    angle = leg.get("glide_angle")
    where = f"{leg.label} 'glide_angle' {math.degrees(angle or 0.0):.4g} deg"
    pistons = {Phase.DIVE: s.piston_dive, Phase.CLIMB: s.piston_climb}
    try:
        return {p: glide_phase(ctx.model, p, angle, pistons[p], where, leg.index) for p in phases}
    except TrimError as exc:
        raise LegRefusal("glide_angle", f"cannot be flown: {exc}") from None


def _rate(specs: dict[Phase, PhaseSpec], phase: Phase) -> float:
    """m/s: the depth rate of a phase's trim."""
    return abs(specs[phase].trim["z_dot"])


class GlideLeg(LegKind):
    """Dive/climb cycles between two depths, the elevator's sign scheduled."""

    name = "glide"
    description = "dive/climb cycles between two depths, elevator sign scheduled"
    phases = (Phase.DIVE, Phase.CLIMB)
    keys = (PlanKey("cycles", int, 1, 1000, False, "", True, None),
            PlanKey("shallow_depth", float, 0.0, MAX_DEPTH, False, "m", True, None),
            PlanKey("deep_depth", float, 0.0, MAX_DEPTH, True, "m", True, None),
            _GLIDE_ANGLE)
    ordered = (("shallow_depth", "deep_depth"),)
    colour = "tab:blue"

    def phase_specs(self, leg: LegValues, ctx: LegContext) -> dict[Phase, PhaseSpec]:
        return _glide_specs(leg, ctx, self.phases)

    def first_phase(self, leg: LegValues, depth: float) -> Phase:
        """A glide leg below its deep depth begins climbing."""
        return Phase.DIVE if depth < leg["deep_depth"] else Phase.CLIMB

    def end_depth(self, leg: LegValues, start: float, ctx: LegContext) -> float:
        return float(leg["shallow_depth"])

    def expected_duration(self, leg: LegValues, specs: dict[Phase, PhaseSpec], start: float, end: float) -> float:
        span = leg["deep_depth"] - leg["shallow_depth"]
        dive, climb = _rate(specs, Phase.DIVE), _rate(specs, Phase.CLIMB)
        return float(abs(leg["deep_depth"] - start) / dive + leg["cycles"] * span / climb
                     + (leg["cycles"] - 1) * span / dive)

    def advance(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> LegStep:
        turned = turn(progress.phase, nav, leg["shallow_depth"], leg["deep_depth"],
                      ctx.settings.mission.turn_lead_time)
        if turned is None:
            return LegStep()
        progress.turns += 1
        if turned is Phase.DIVE:  # a climb turned at the shallow depth: one cycle done
            progress.cycles += 1
            if progress.cycles >= leg["cycles"]:
                return LegStep(complete=True)
        return LegStep(phase=turned)

    def waiting_for(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> str:
        return f"{progress.cycles} of {leg['cycles']} cycles done ({progress.turns} turns), at {nav.depth:.3g} m"


class DescendLeg(LegKind):
    """A dive to a depth."""

    name = "descend"
    description = "a dive to a depth"
    phases = (Phase.DIVE,)
    keys = (_DEPTH, _GLIDE_ANGLE)
    colour = "tab:cyan"

    def phase_specs(self, leg: LegValues, ctx: LegContext) -> dict[Phase, PhaseSpec]:
        return _glide_specs(leg, ctx, self.phases)

    def end_depth(self, leg: LegValues, start: float, ctx: LegContext) -> float:
        if not leg["depth"] > start:
            raise LegRefusal("depth", f"{leg['depth']:g} m is not below {start:g} m, where the vehicle is when "
                                      "the leg begins: a descent never reaches it")
        return float(leg["depth"])

    def expected_duration(self, leg: LegValues, specs: dict[Phase, PhaseSpec], start: float, end: float) -> float:
        return abs(end - start) / _rate(specs, Phase.DIVE)

    def advance(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> LegStep:
        return LegStep(complete=ctx.ahead(nav) >= leg["depth"])

    def waiting_for(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> str:
        return f"at {nav.depth:.3g} m, not yet at {leg['depth']:g} m"


class SurfaceLeg(LegKind):
    """A climb to the top of the envelope."""

    name = "surface"
    description = "a climb to the top of the envelope"
    phases = (Phase.CLIMB,)
    keys = (_GLIDE_ANGLE,)
    colour = "tab:purple"

    def phase_specs(self, leg: LegValues, ctx: LegContext) -> dict[Phase, PhaseSpec]:
        return _glide_specs(leg, ctx, self.phases)

    def end_depth(self, leg: LegValues, start: float, ctx: LegContext) -> float:
        return ctx.envelope[0]

    def expected_duration(self, leg: LegValues, specs: dict[Phase, PhaseSpec], start: float, end: float) -> float:
        return abs(end - start) / _rate(specs, Phase.CLIMB)

    def advance(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> LegStep:
        return LegStep(complete=ctx.ahead(nav) <= ctx.envelope[0] + SURFACE_MARGIN)

    def waiting_for(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> str:
        return f"at {nav.depth:.3g} m, not yet at {ctx.envelope[0] + SURFACE_MARGIN:g} m"


class InspectLeg(LegKind):
    """Level flight on the thrusters at a depth and speed for a distance, the pitch optional."""

    name = "inspect"
    description = "level flight on the thrusters: depth, speed, distance, optional pitch"
    phases = (Phase.LEVEL,)
    keys = (_DEPTH,
            PlanKey("speed", float, 0.0, 10.0, True, "m/s", True, None),
            PlanKey("distance", float, 0.0, 1e6, True, "m", True, None),
            PlanKey("pitch", float, -math.pi / 2, math.pi / 2, True, "rad", False, None))
    colour = "tab:orange"

    def phase_specs(self, leg: LegValues, ctx: LegContext) -> dict[Phase, PhaseSpec]:
        m = ctx.model
        if not m.has_thruster:
            raise LegRefusal("kind", f"needs thrusters; the '{m.params.name}' parameter set has none "
                                     "(no [thruster] section)")
        try:
            trim = steady_level(m, leg["depth"], leg["speed"], leg["pitch"])
        except TrimError as exc:
            key = "pitch" if leg["pitch"] is not None and "thrust" not in str(exc) else "speed"
            raise LegRefusal(key, f"cannot be flown: {exc}") from None
        max_angle = m.actuator("delta_cmd").high
        sign = ctx.settings.mpc.level.elevator
        elevator = {"either": (-max_angle, max_angle), "positive": (0.0, max_angle),
                    "negative": (-max_angle, 0.0)}[sign]
        if not elevator[0] <= trim["delta"] <= elevator[1]:
            raise LegRefusal("pitch" if leg["pitch"] is not None else "speed",
                             f"needs the elevator at {math.degrees(trim['delta']):.3g} deg in level flight, "
                             f"which 'mpc.level.elevator' = \"{sign}\" forbids")
        side = 1 if (trim["delta"] > 0 or (trim["delta"] == 0 and elevator[1] > 0)) else -1
        return {Phase.LEVEL: PhaseSpec(Phase.LEVEL, trim, {"delta_cmd": elevator},
                                       {"z": leg["depth"], "theta": trim["theta"], "v1": trim["v1"]},
                                       tracked=("z",), side=side, leg=leg.index)}

    def end_depth(self, leg: LegValues, start: float, ctx: LegContext) -> float:
        return float(leg["depth"])

    def expected_duration(self, leg: LegValues, specs: dict[Phase, PhaseSpec], start: float, end: float) -> float:
        return float(leg["distance"] / specs[Phase.LEVEL].trim["V"])

    def advance(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> LegStep:
        return LegStep(complete=nav.distance - progress.start.distance >= leg["distance"])

    def waiting_for(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> str:
        return f"{nav.distance - progress.start.distance:.4g} m of {leg['distance']:g} m travelled"

    def depth_hold(self, leg: LegValues, t: np.ndarray, z: np.ndarray, z_dot: np.ndarray) -> np.ndarray:
        """After the first :data:`LEVEL_SETTLE_TIME` s of the leg."""
        return t >= t[0] + LEVEL_SETTLE_TIME


class HoverLeg(LegKind):
    """A depth hold by the piston for a duration, timed once settled."""

    name = "hover"
    description = "depth hold by the piston for a duration, timed once settled"
    phases = (Phase.HOVER,)
    keys = (_DEPTH, PlanKey("duration", float, 0.0, 1e6, True, "s", True, None))
    colour = "tab:green"

    def phase_specs(self, leg: LegValues, ctx: LegContext) -> dict[Phase, PhaseSpec]:
        try:
            trim = hover(ctx.model, leg["depth"])
        except TrimError as exc:
            raise LegRefusal("depth", f"cannot be held: {exc}") from None
        bounds = {"delta_cmd": (0.0, 0.0), **held_thrust(ctx.model)}
        return {Phase.HOVER: PhaseSpec(Phase.HOVER, trim, bounds, {"z": leg["depth"]}, tracked=("z",),
                                       cost_states=HOVER_COST_STATES, leg=leg.index)}

    def end_depth(self, leg: LegValues, start: float, ctx: LegContext) -> float:
        return float(leg["depth"])

    def expected_duration(self, leg: LegValues, specs: dict[Phase, PhaseSpec], start: float, end: float) -> float:
        return float(leg["duration"])

    @staticmethod
    def _settled(leg: LegValues, depth: float | np.ndarray, rate: float | np.ndarray) -> np.ndarray:
        """Whether the vehicle is settled at the leg's depth, per sample of ``depth`` and ``rate`` (m, m/s)."""
        return (np.abs(np.asarray(depth) - leg["depth"]) <= HOVER_SETTLED_DEPTH) & (np.abs(rate) < HOVER_SETTLED_RATE)

    def advance(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> LegStep:
        event = None
        if progress.settled_at is None and bool(self._settled(leg, nav.depth, nav.depth_rate)):
            progress.settled_at = nav.t
            event = "settled"
        held = progress.settled_at is not None and nav.t - progress.settled_at >= leg["duration"]
        return LegStep(complete=held, event=event)

    def waiting_for(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> str:
        if progress.settled_at is None:
            return f"never settled at {leg['depth']:g} m (depth {nav.depth:.3g} m, rate {nav.depth_rate:.3g} m/s)"
        return (f"settled at t = {progress.settled_at:g} s, {nav.t - progress.settled_at:.4g} s of "
                f"{leg['duration']:g} s held")

    def depth_hold(self, leg: LegValues, t: np.ndarray, z: np.ndarray, z_dot: np.ndarray) -> np.ndarray:
        """From the first sample settled at the depth on."""
        held = np.zeros(np.shape(t), dtype=bool)
        settled = np.flatnonzero(self._settled(leg, z, z_dot))
        if settled.size:
            held[settled[0]:] = True
        return held


LEG_KINDS: dict[str, LegKind] = {k.name: k for k in (GlideLeg(), DescendLeg(), InspectLeg(), HoverLeg(),
                                                     SurfaceLeg())}
"""Every leg kind a plan may hold, by name, in the order the plan docs list them."""


def leg_kind(name: str) -> LegKind:
    """The registered leg kind ``name``.

    Raises
    ------
    ParameterError
        If no kind has that name.
    """
    kind = LEG_KINDS.get(name)
    if kind is None:
        raise ParameterError(f"the leg kind must be one of {', '.join(LEG_KINDS)}. Got {name!r} instead.")
    return kind
