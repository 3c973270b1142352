"""The C core's view of a mission, in Python: a mode and its set points each step (what a host, an FMU master
or a plan's schedule feeds the core), and the phase rule that turns them into one of the baked phases.

:class:`CommandedMission` wraps the mission a controller was built with (its phases are the baked ones) and
meets the :class:`~controller.modes.phases.Mission` protocol, so a Python controller replays the same
``(t, y, mode, set points)`` sequences as the compiled core's ``htauv_mpc_step``; with the ``"c"`` backend
the core's own rule (``htauv_mpc_select``) runs instead. The rule (the same in both):

- ``dive``, ``climb``, ``level``, ``hover`` (the :class:`~controller.modes.phases.Phase` values): the baked
  phase of that mode whose glide angle (dive, climb), depth, speed and pitch (level) or depth (hover) are
  the set points', the current one first;
- ``glide`` (:data:`~controller.mpc.export.tables.GLIDE_MODE`): the dive and climb of the glide angle,
  entered diving above the deep depth and climbing below it, turning as
  :func:`controller.modes.phases.turn` does between the shallow and deep depths (free set points: no trim
  depends on them).
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping, Sequence

import numpy as np

from controller.modes.phases import Mission, Navigation, Phase, PhaseSpec, turn
from controller.mpc.export.tables import GLIDE_MODE, SETPOINT_NAMES, SETPOINT_TOLERANCE, selectors
from plant.errors import ParameterError

MODE_NAMES = tuple(p.name.lower() for p in Phase) + ("glide",)
"""The core's modes by value."""


def _same(value: float, baked: float) -> bool:
    return abs(value - baked) <= SETPOINT_TOLERANCE * (1.0 + abs(baked))


def matches(spec: PhaseSpec, phase: int, sp: np.ndarray) -> bool:
    """Whether a baked phase is the one of mode ``phase`` (a :class:`Phase` value) at the set points ``sp``."""
    if int(spec.phase) != phase:
        return False
    angle, depth, speed, pitch = selectors(spec)
    i = SETPOINT_NAMES.index
    if phase in (Phase.DIVE, Phase.CLIMB):
        return _same(sp[i("glide_angle")], angle)
    if phase == Phase.LEVEL:
        return _same(sp[i("depth")], depth) and _same(sp[i("speed")], speed) and _same(sp[i("pitch")], pitch)
    return _same(sp[i("depth")], depth)


class CommandedMission:
    """A mission whose phase follows a mode and set points given each step (:meth:`command`).

    Parameters
    ----------
    base : Mission
        The mission the controller was built with: its phases are the ones the mode may select, its
        start the filter's.
    turn_lead_time : float
        s: the glide's turn lead time (the settings' ``mission.turn_lead_time``, as the core bakes it).
    """

    def __init__(self, base: Mission, turn_lead_time: float) -> None:
        self.base = base
        self.lead_time = float(turn_lead_time)
        self._keys = list(base.phases)
        self._specs = [base.phases[k] for k in self._keys]
        self.done = False
        self.status = ""
        self.reset()

    # ------------------------------------------------------------ the Mission protocol
    @property
    def phases(self) -> Mapping[Hashable, PhaseSpec]:
        return self.base.phases

    @property
    def key(self) -> Hashable:
        return self._keys[self._index]

    @property
    def spec(self) -> PhaseSpec:
        return self._specs[self._index]

    @property
    def depth_envelope(self) -> tuple[float, float]:
        return self.base.depth_envelope

    @property
    def max_duration(self) -> float:
        return self.base.max_duration

    def initial_state(self) -> np.ndarray:
        return self.base.initial_state()

    def rest_state(self) -> np.ndarray:
        return self.base.rest_state()

    def describe(self) -> str:
        return f"commanded modes over the phases of: {self.base.describe()}"

    def reset(self) -> None:
        """Back to the base mission's first phase, no mode given yet."""
        self.base.reset()
        self._index = self._keys.index(self.base.key)
        self.mode: int | None = None
        self.setpoints = np.full(len(SETPOINT_NAMES), math.nan)

    def update(self, nav: Navigation) -> bool:
        """The phase the mode selects on the controller's view; True if it changed.

        Raises
        ------
        ParameterError
            If no mode was given (:meth:`command`).
        """
        if self.mode is None:
            raise ParameterError("a commanded mission needs a mode before its first step: call command(mode, "
                                 "setpoints)")
        index = self.select(self.mode, self.setpoints, nav)
        changed = index != self._index
        self._index = index
        return changed

    # ------------------------------------------------------------ the core's inputs
    def command(self, mode: int, setpoints: Sequence[float]) -> None:
        """The mode and set points of the next steps (the core's ``mode`` and ``setpoints`` inputs).

        Raises
        ------
        ParameterError
            For a mode that is none of :data:`MODE_NAMES`, a set-point vector of another length, or set
            points no phase of the mission holds.
        """
        sp = np.asarray(setpoints, dtype=float).ravel()
        if sp.size != len(SETPOINT_NAMES):
            raise ParameterError(f"the set points must have {len(SETPOINT_NAMES)} entries "
                                 f"({', '.join(SETPOINT_NAMES)}). Got {sp.size} instead.")
        self.select(mode, sp, Navigation(0.0, 0.0, 0.0))  # refuses what no phase holds
        self.mode, self.setpoints = int(mode), sp

    def follow(self, index: int) -> None:
        """Take the phase the compiled core selected (its ``phase_index``)."""
        self._index = int(index)

    def _find(self, phase: int, sp: np.ndarray) -> int:
        if matches(self._specs[self._index], phase, sp):
            return self._index
        for i, spec in enumerate(self._specs):
            if matches(spec, phase, sp):
                return i
        values = ", ".join(f"{n} {v!r}" for n, v in zip(SETPOINT_NAMES, sp))
        raise ParameterError(f"no phase of the mission holds mode '{MODE_NAMES[phase]}' at the set points {values}: "
                             "a new trim (build the controller with a mission that has it)")

    def select(self, mode: int, sp: np.ndarray, nav: Navigation) -> int:
        """The index of the phase ``mode`` selects at the set points ``sp`` on the view ``nav``."""
        if mode in (Phase.DIVE, Phase.CLIMB, Phase.LEVEL, Phase.HOVER):
            return self._find(int(mode), sp)
        if mode != GLIDE_MODE:
            modes = ", ".join(f"{v} ({n})" for v, n in enumerate(MODE_NAMES))
            raise ParameterError(f"unknown mode: expected one of {modes}. Got {mode!r} instead.")
        dive, climb = self._find(Phase.DIVE, sp), self._find(Phase.CLIMB, sp)
        shallow, deep = sp[SETPOINT_NAMES.index("shallow_depth")], sp[SETPOINT_NAMES.index("deep_depth")]
        if self._index not in (dive, climb):  # a glide begins climbing below its deep depth
            return dive if nav.depth < deep else climb
        turned = turn(self.spec.phase, nav, shallow, deep, self.lead_time)
        if turned is None:
            return self._index
        return dive if turned is Phase.DIVE else climb



def leg_commands(phases: Mapping[Hashable, PhaseSpec], legs: Sequence[Mapping[str, float] | None]
                 ) -> list[tuple[int, np.ndarray]]:
    """The core's mode and set points of each leg of a plan: ``glide`` for a leg of dive and climb phases
    (its depth limits given by ``legs[i]``: ``shallow_depth``, ``deep_depth``), else the mode of its one
    phase; the glide angle, depth, speed and pitch of its phases.

    Parameters
    ----------
    phases : mapping
        The plan mission's phases, keyed ``(leg, phase)`` (:class:`~controller.missions.plan_flight.PlanMission`).
    legs : sequence of mapping or None
        Each leg's values (:attr:`controller.missions.plan.Leg.values`).
    """
    out = []
    for index, values in enumerate(legs):
        specs = [spec for key, spec in phases.items() if isinstance(key, tuple) and key[0] == index]
        sp = np.full(len(SETPOINT_NAMES), math.nan)
        for spec in specs:
            for name, value in zip(("glide_angle", "depth", "speed", "pitch"), selectors(spec)):
                if not math.isnan(value):
                    sp[SETPOINT_NAMES.index(name)] = value
        kinds = {spec.phase for spec in specs}
        if kinds == {Phase.DIVE, Phase.CLIMB}:
            for name in ("shallow_depth", "deep_depth"):
                sp[SETPOINT_NAMES.index(name)] = float((values or {})[name])
            out.append((GLIDE_MODE, sp))
        else:
            out.append((int(specs[0].phase), sp))
    return out
