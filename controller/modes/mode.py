"""What a mode and a leg kind are: the parts the controllers ask of a phase, and a plan of a leg.

- :class:`Mode` (one per :class:`~controller.modes.phases.Phase`, in :data:`MODES`): the settings table
  over the shared MPC weights and filter noise (``mpc.level``, ``mpc.hover``; none for the glides) and
  the law of the PID baseline (:class:`PidLaw`, a name :mod:`controller.baselines` interprets);
- :class:`LegKind`: the keys of a plan leg, its phases and their trims, the phase it begins in, the depth
  it ends at, its expected duration, its completion rule, what a timeout says it was waiting for, and
  the samples the leg report counts as its depth hold. The registered kinds are
  :data:`controller.modes.legs.LEG_KINDS`.

Nothing here imports the MPC, the baselines or the missions: they ask these objects.
"""

from __future__ import annotations

import abc
import enum
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np

from controller.modes.phases import Navigation, Phase, PhaseSpec
from controller.settings import Settings
from plant.errors import ParameterError
from plant.model import GliderModel


class PidLaw(enum.Enum):
    """What the PID baseline does in a mode."""

    PITCH = "pitch"
    """The elevator holds the phase's pitch; the piston runs to its set point."""
    DEPTH_BY_PITCH = "depth by pitch"
    """As PITCH, with a depth loop moving the pitch reference (level flight on the thrusters)."""
    DEPTH_BY_PISTON = "depth by piston"
    """The piston holds the depth; the elevator is held (a hover)."""


class ModeTable(Protocol):
    """A mode's settings table (:class:`controller.settings.LevelSettings`, ``HoverSettings``)."""

    @property
    def weights(self) -> dict[str, float]: ...

    @property
    def process_noise(self) -> dict[str, float]: ...


@dataclass(frozen=True)
class Mode:
    """What the controllers ask of a phase.

    Attributes
    ----------
    phase : Phase
    table : str or None
        The ``mpc.<table>`` settings whose weights and process noise go over ``mpc.weights`` and
        ``estimator.process_noise`` in this mode; None: the shared ones alone.
    pid : PidLaw
        The PID baseline's law.
    """

    phase: Phase
    table: str | None
    pid: PidLaw

    def overrides(self, settings: Settings) -> ModeTable | None:
        """The mode's settings table, None if it has none."""
        return getattr(settings.mpc, self.table) if self.table is not None else None

    @property
    def weights_key(self) -> str:
        """The settings key of the mode's weights (as messages name it)."""
        return f"mpc.{self.table}.weights" if self.table is not None else "mpc.weights"

    @property
    def noise_key(self) -> str:
        """The settings key of the mode's own process noise levels."""
        return f"mpc.{self.table}.process_noise" if self.table is not None else "estimator.process_noise"

    def weights(self, settings: Settings) -> dict[str, float]:
        """The stage-cost weights: ``mpc.weights`` with the mode's table over them."""
        table = self.overrides(settings)
        return {**settings.mpc.weights, **(table.weights if table is not None else {})}

    def process_noise(self, settings: Settings) -> dict[str, float]:
        """The filter's process-noise levels: ``estimator.process_noise`` with the mode's table over them."""
        table = self.overrides(settings)
        return {**settings.estimator.process_noise, **(table.process_noise if table is not None else {})}


MODES: dict[Phase, Mode] = {m.phase: m for m in (
    Mode(Phase.DIVE, None, PidLaw.PITCH),
    Mode(Phase.CLIMB, None, PidLaw.PITCH),
    Mode(Phase.LEVEL, "level", PidLaw.DEPTH_BY_PITCH),
    Mode(Phase.HOVER, "hover", PidLaw.DEPTH_BY_PISTON),
)}
"""Every phase's mode."""


def mode_of(phase: Phase) -> Mode:
    """The mode of a phase."""
    return MODES[phase]


def tabled_modes() -> list[Mode]:
    """The modes with a settings table of their own, in phase order."""
    return [m for m in MODES.values() if m.table is not None]


# ---------------------------------------------------------------------------------------------- leg kinds
class LegValues(Protocol):
    """What a leg kind reads of a plan leg (:class:`controller.missions.plan.Leg`)."""

    @property
    def index(self) -> int: ...

    @property
    def label(self) -> str: ...

    def __getitem__(self, key: str) -> Any: ...

    def get(self, key: str, default: Any = None) -> Any: ...


class PlanKey(NamedTuple):
    """A key a leg of a plan file takes: its type (float, int) and range in SI units."""

    name: str
    value_type: type
    low: float
    high: float
    low_open: bool
    unit: str
    required: bool
    default: Any


@dataclass(frozen=True)
class LegContext:
    """What a leg kind needs of the mission flying it.

    Attributes
    ----------
    model : GliderModel
    settings : Settings
        The glides' piston set points and turn lead time (``mission``), the level elevator's sign
        (``mpc.level.elevator``).
    envelope : tuple of float
        ``(top, bottom)`` of the plan's depth envelope (m, positive down).
    """

    model: GliderModel
    settings: Settings
    envelope: tuple[float, float]

    def ahead(self, nav: Navigation) -> float:
        """The depth extrapolated ``mission.turn_lead_time`` ahead at the current depth rate (m)."""
        return nav.depth + nav.depth_rate * self.settings.mission.turn_lead_time


class LegRefusal(ParameterError):
    """A leg this vehicle cannot fly or that can never complete; the mission names the plan, leg and ``key``."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(f"'{key}' {message}")
        self.key = key
        self.message = message


@dataclass
class LegProgress:
    """What the vehicle has done since the leg began (a leg kind's completion rule reads and advances it).

    Attributes
    ----------
    phase : Phase
        The phase flown now.
    start : Navigation
        The navigation when the leg began (time, distance).
    turns, cycles : int
        Turns and dive/climb cycles made (glides).
    settled_at : float or None
        s: when the vehicle settled at the leg's depth (hovers).
    """

    phase: Phase
    start: Navigation
    turns: int = 0
    cycles: int = 0
    settled_at: float | None = None


class LegStep(NamedTuple):
    """What a step of a leg did: turned to ``phase``, ``complete``d the leg, or neither; ``event`` a
    moment the mission records (``"settled"``)."""

    phase: Phase | None = None
    complete: bool = False
    event: str | None = None


class LegKind(abc.ABC):
    """One kind of plan leg; one instance of each subclass is registered in
    :data:`controller.modes.legs.LEG_KINDS`.

    Attributes
    ----------
    name : str
        The kind's name in plan files (``kind = "glide"``).
    description : str
        One line for help texts and the plan docs.
    phases : tuple of Phase
        The phases the leg flies.
    keys : tuple of PlanKey
        The keys the leg takes besides ``kind`` and ``timeout``.
    ordered : tuple of (str, str)
        Pairs of depth keys of which the first must be shallower than the second.
    colour : str
        The Matplotlib colour that shades the leg in the mission figure.
    """

    name: str
    description: str
    phases: tuple[Phase, ...]
    keys: tuple[PlanKey, ...]
    ordered: tuple[tuple[str, str], ...] = ()
    colour: str

    @abc.abstractmethod
    def phase_specs(self, leg: LegValues, ctx: LegContext) -> dict[Phase, PhaseSpec]:
        """Every phase of the leg with its trim, in :attr:`phases` order.

        Raises
        ------
        LegRefusal
            If the vehicle cannot fly the leg, naming the key.
        """

    def first_phase(self, leg: LegValues, depth: float) -> Phase:
        """The phase the leg begins in when it begins at ``depth`` (m): by default the first of :attr:`phases`."""
        return self.phases[0]

    @abc.abstractmethod
    def end_depth(self, leg: LegValues, start: float, ctx: LegContext) -> float:
        """The depth (m) the leg ends at when it begins at ``start``.

        Raises
        ------
        LegRefusal
            If the leg can never reach it from there.
        """

    @abc.abstractmethod
    def expected_duration(self, leg: LegValues, specs: dict[Phase, PhaseSpec], start: float, end: float) -> float:
        """The time (s) the leg takes at its trims, from depth ``start`` to ``end`` (m)."""

    @abc.abstractmethod
    def advance(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> LegStep:
        """One step of the completion rule on the controller's view of the vehicle."""

    @abc.abstractmethod
    def waiting_for(self, leg: LegValues, progress: LegProgress, nav: Navigation, ctx: LegContext) -> str:
        """What the leg was still waiting for (the end of a timeout's status)."""

    def depth_hold(self, leg: LegValues, t: np.ndarray, z: np.ndarray, z_dot: np.ndarray) -> np.ndarray:
        """Which of the leg's logged samples (time, depth, depth rate: shapes (n,)) hold its ``depth``:
        the samples whose depth errors the leg report counts; by default none."""
        return np.zeros(np.shape(t), dtype=bool)
