"""A mission plan flown leg by leg: gliding, descending, level inspection on the thrusters, hovering, surfacing.

Each leg of a :class:`controller.missions.plan.MissionPlan` becomes the phases (:class:`PhaseSpec`) of its
kind, each with its trim, built once before the run; the leg kinds (their phases, trims and completion
rules) are the registry :data:`controller.modes.legs.LEG_KINDS`, which this mission asks.

A leg that has not completed within its timeout ends the mission with a status naming the leg and
what it was waiting for. What the vehicle decides (a water column that is physical down to the
envelope's bottom, a glide angle, a speed the thrusters reach, a depth where the piston can make the
vehicle neutral, a leg that can complete at all, timeouts that add up to at most
:data:`controller.settings.MAX_MISSION_STEPS` steps) is checked when the mission is built, before any
QP and any run, each refusal naming the leg and key.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from controller.missions.closed_loop import run_mission
from controller.missions.plan import TIMEOUT_MARGIN, TIMEOUT_SLACK, Leg, MissionPlan
from controller.modes.legs import leg_kind
from controller.modes.mode import LegContext, LegKind, LegProgress, LegRefusal
from controller.modes.phases import STATUS_COMPLETED, Navigation, Phase, PhaseSpec
from controller.settings import MAX_MISSION_STEPS, Settings
from plant.errors import ParameterError
from plant.model import GliderModel
from plant.trim.scale import parameter_values
from plant.water import check_water_column

if TYPE_CHECKING:
    from controller.missions.result import MissionResult
    from controller.modes.interface import MissionController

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
        self.kinds: list[LegKind] = [leg_kind(leg.kind) for leg in plan.legs]
        """The kind of each leg (:data:`controller.modes.legs.LEG_KINDS`)."""
        self._context = LegContext(model, settings, plan.envelope)
        try:
            check_water_column(parameter_values(model), len(model.params.environment.density_table),
                               plan.envelope[1], f"the plan's envelope ('envelope.bottom' {plan.envelope[1]:g} m)")
        except ParameterError as exc:
            raise ParameterError(f"{plan.source}: {exc}") from None
        self.phases: dict[Hashable, PhaseSpec] = {}
        self._ends: list[float] = []
        self.timeouts: list[float] = []
        depth = plan.start_depth
        for leg, kind in zip(plan.legs, self.kinds):
            try:
                specs = kind.phase_specs(leg, self._context)
                end = kind.end_depth(leg, depth, self._context)
            except LegRefusal as exc:
                raise self.plan.error(leg, exc.key, exc.message) from None
            for phase, spec in specs.items():
                self.phases[(leg.index, phase)] = spec
            self.timeouts.append(self._timeout(leg, kind.expected_duration(leg, specs, depth, end)))
            self._check_steps(leg)
            self._ends.append(end)
            depth = end
        self.reset()

    # ------------------------------------------------------------------ building
    def _timeout(self, leg: Leg, expected: float) -> float:
        """The leg's timeout (s): the plan's, which must exceed the ``expected`` time (s) the leg takes, or
        :data:`TIMEOUT_MARGIN` times the expected duration plus :data:`TIMEOUT_SLACK`."""
        given = leg.get("timeout")
        if given is None:
            return TIMEOUT_MARGIN * expected + TIMEOUT_SLACK
        if given <= expected:
            raise self.plan.error(leg, "timeout", f"{given:g} s is shorter than the {expected:.4g} s the leg takes "
                                                  "at its trim: it can never complete")
        return float(given)

    def _check_steps(self, leg: Leg) -> None:
        """Refuse the plan once its legs' timeouts, up to ``leg``, exceed :data:`MAX_MISSION_STEPS` steps."""
        Ts = self.settings.mpc.sample_time
        total = sum(self.timeouts)
        if total / Ts <= MAX_MISSION_STEPS:
            return
        given = leg.get("timeout")
        own = f"{given:g} s" if given is not None else f"{self.timeouts[-1]:g} s by default"
        raise self.plan.error(leg, "timeout", f"({own}) brings the plan's longest duration to {total:g} s, "
                                              f"{math.ceil(total / Ts)} steps of 'mpc.sample_time' = {Ts:g} s; at "
                                              f"most {MAX_MISSION_STEPS} are allowed (shorter legs, or smaller "
                                              "timeouts)")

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
        phase = self.kinds[index].first_phase(self.legs[index], nav.depth)
        self._key = (index, phase)
        self._progress = LegProgress(phase, nav)
        self.events.append((nav.t, index, "start"))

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
        return (0, self.kinds[0].first_phase(self.legs[0], self.plan.start_depth))

    def rest_state(self) -> np.ndarray:
        """At rest and neutral at the plan's start depth, shape (nx,)."""
        return self.model.rest_state(self.plan.start_depth)

    def update(self, nav: Navigation) -> bool:
        """Advance the leg logic; True if the phase changed (a turn or a new leg)."""
        if self.done:
            return False
        leg, kind, progress = self.leg, self.kinds[self._key[0]], self._progress
        if nav.t - progress.start.t > self.timeouts[leg.index]:
            self.done = True
            self.status = (f"{leg.label} did not complete within its timeout of {self.timeouts[leg.index]:g} s: "
                           f"{kind.waiting_for(leg, progress, nav, self._context)}")
            self.events.append((nav.t, leg.index, "timeout"))
            return False
        step = kind.advance(leg, progress, nav, self._context)
        if step.event is not None:
            self.events.append((nav.t, leg.index, step.event))
        if step.complete:
            return self._next_leg(nav)
        if step.phase is None:
            return False
        progress.phase = step.phase
        self._key = (leg.index, step.phase)
        self.events.append((nav.t, leg.index, f"turn to {step.phase.name.lower()}"))
        return True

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
