"""The controller kinds: one registry entry each, what campaigns, mission plans and the CLI build.

A kind names a controller class and whether it can fly a mission plan (the no-elevator baseline
glides only, so it flies the sawtooth alone). Adding a controller kind is one :class:`ControllerKind`
in :data:`CONTROLLER_KINDS`; everything that builds controllers by name asks this module.

This module sits above :mod:`controller.mpc`, :mod:`controller.baselines` and
:mod:`controller.missions`, so that none of them imports another to build a controller.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from controller.baselines import NoElevatorController, PidController
from controller.missions.plan import MissionPlan
from controller.missions.plan_flight import PlanMission
from controller.modes.interface import MissionController
from controller.modes.phases import Mission
from controller.mpc import MpcController
from controller.settings import Settings
from plant.errors import ParameterError
from plant.model import GliderModel

ControllerFactory = Callable[[GliderModel, Settings, "Mission | None"], MissionController]
"""``factory(model, settings, mission)``: a controller on a model; ``mission`` None flies the settings' sawtooth."""


@dataclass(frozen=True)
class ControllerKind:
    """One kind of mission controller.

    Attributes
    ----------
    name : str
        The kind's name in campaign files (``[controllers.X] kind``) and on the command line.
    build : ControllerFactory
        Builds the controller.
    flies_plans : bool
        Whether it can fly a mission plan (level flight, hover) or only the sawtooth's glides.
    description : str
        One line for help texts.
    """

    name: str
    build: ControllerFactory
    flies_plans: bool
    description: str


CONTROLLER_KINDS: dict[str, ControllerKind] = {k.name: k for k in (
    ControllerKind("mpc", MpcController, True, "the model-predictive pitch controller"),
    ControllerKind("pid", PidController, True, "the PID baseline (pitch by elevator, depth and speed loops)"),
    ControllerKind("no_elevator", NoElevatorController, False, "the piston-only baseline (elevator held at zero)"),
)}
"""Every controller kind, by name."""


def controller_kind(name: object, where: str = "kind", *, plan: bool = False) -> ControllerKind:
    """The registered kind ``name``.

    Parameters
    ----------
    name : object
        The kind's name as given (a non-string is refused).
    where : str
        The file key the value came from, for the message.
    plan : bool
        Whether the controller must fly a mission plan.

    Raises
    ------
    ParameterError
        If no kind has that name, or (with ``plan``) the kind cannot fly a plan.
    """
    kinds = [k for k in CONTROLLER_KINDS.values() if k.flies_plans or not plan]
    kind = CONTROLLER_KINDS.get(name) if isinstance(name, str) else None
    if kind is None or kind not in kinds:
        purpose = " to fly a mission plan" if plan and kind is not None else ""
        raise ParameterError(f"The '{where}' key must be one of {[k.name for k in kinds]}{purpose}. "
                             f"Got {name!r} instead.")
    return kind


def make_controller(name: str, model: GliderModel, settings: Settings, plan: MissionPlan | None = None,
                     ) -> MissionController:
    """A controller of kind ``name`` on ``model``: flying ``plan`` (its own :class:`PlanMission`), else the
    settings' sawtooth."""
    kind = controller_kind(name, plan=plan is not None)
    mission = PlanMission(model, plan, settings) if plan is not None else None
    return kind.build(model, settings, mission)


def plan_controllers(model: GliderModel, plan: MissionPlan, settings: Settings, *,
                     baselines: bool = True) -> list[MissionController]:
    """The MPC (and with ``baselines`` every other kind that flies plans) on the plan, each with its own
    :class:`PlanMission`."""
    names = [k.name for k in CONTROLLER_KINDS.values() if k.flies_plans and (baselines or k.name == "mpc")]
    return [make_controller(n, model, settings, plan) for n in names]


def sawtooth_controllers(model: GliderModel, settings: Settings, *, baselines: bool = True) -> list[MissionController]:
    """The MPC (and with ``baselines`` every other kind) on the settings' sawtooth mission."""
    names = [n for n in CONTROLLER_KINDS if baselines or n == "mpc"]
    return [make_controller(n, model, settings) for n in names]
