"""The controller kinds: one registry entry each, what campaigns, mission plans and the CLI build.

A kind names a controller class and whether it can fly a mission plan (the no-elevator baseline
glides only, so it flies the sawtooth alone). Adding a controller kind is one :class:`ControllerKind`
in :data:`CONTROLLER_KINDS`; everything that builds controllers by name asks this module.

A package above this one adds its kinds with :func:`register_controller_kind`, its factory named by
module path (``"package.module:Class"``, imported on first use): an entry carried to another process (a
campaign's worker) builds there without the registration, and this module imports nothing of the package. A kind that
flies a file (``file``, e.g. a controller FMU) is built as ``factory(path, model, settings, mission)``.

This module sits above :mod:`controller.mpc`, :mod:`controller.baselines` and
:mod:`controller.missions`, so that none of them imports another to build a controller.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from controller.baselines import NoElevatorController, PidController
from controller.missions.plan import MissionPlan
from controller.missions.plan_flight import PlanMission
from controller.modes.interface import MissionController
from controller.modes.phases import Mission
from controller.mpc import MpcController
from controller.settings import Settings
from plant.errors import ParameterError
from plant.model import GliderModel

ControllerFactory = Callable[..., MissionController]
"""``factory(model, settings, mission)``: a controller on a model; ``mission`` None flies the settings' sawtooth.
A kind that flies a file: ``factory(path, model, settings, mission)``."""


@dataclass(frozen=True)
class ControllerKind:
    """One kind of mission controller.

    Attributes
    ----------
    name : str
        The kind's name in campaign files (``[controllers.X] kind``) and on the command line.
    build : ControllerFactory or str
        Builds the controller; a string names it by module path, ``"package.module:attribute"``, imported
        on first use.
    flies_plans : bool
        Whether it can fly a mission plan (level flight, hover) or only the sawtooth's glides.
    description : str
        One line for help texts.
    file : str, optional
        What file the kind flies (``"controller FMU"``): its controllers are built from a file's path,
        which a campaign's controller names by its ``file`` key. None: a kind built from its settings alone.
    """

    name: str
    build: ControllerFactory | str
    flies_plans: bool
    description: str
    file: str | None = None

    def factory(self) -> ControllerFactory:
        """The factory, imported if given by module path.

        Raises
        ------
        ParameterError
            If the module or its attribute cannot be imported.
        """
        if not isinstance(self.build, str):
            return self.build
        module, _, attribute = self.build.partition(":")
        try:
            found = getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError) as exc:
            raise ParameterError(f"the controller kind '{self.name}' is built by '{self.build}', which cannot be "
                                 f"imported: {exc}") from None
        if not callable(found):
            raise ParameterError(f"the controller kind '{self.name}' is built by '{self.build}': expected a class "
                                 f"or function, got {type(found).__name__}")
        return found

    def make(self, model: GliderModel, settings: Settings, mission: Mission | None = None,
             file: str | Path | None = None) -> MissionController:
        """A controller of this kind (``file``: the path a kind that flies a file needs, else None).

        Raises
        ------
        ParameterError
            If ``file`` is given to a kind that flies none, or missing for one that does.
        """
        if (file is None) != (self.file is None):
            wanted = f"the path of its {self.file}" if self.file is not None else "no file"
            raise ParameterError(f"the controller kind '{self.name}' takes {wanted}. Got {file!r} instead.")
        factory = self.factory()
        return factory(model, settings, mission) if file is None else factory(Path(file), model, settings, mission)


CONTROLLER_KINDS: dict[str, ControllerKind] = {k.name: k for k in (
    ControllerKind("mpc", MpcController, True, "the model-predictive pitch controller"),
    ControllerKind("pid", PidController, True, "the PID baseline (pitch by elevator, depth and speed loops)"),
    ControllerKind("no_elevator", NoElevatorController, False, "the piston-only baseline (elevator held at zero)"),
)}
"""Every controller kind, by name (:func:`register_controller_kind` adds one)."""


def register_controller_kind(kind: ControllerKind) -> ControllerKind:
    """Add ``kind`` to :data:`CONTROLLER_KINDS` (registering the same entry again changes nothing).

    Raises
    ------
    ParameterError
        If another kind of that name is registered.
    """
    known = CONTROLLER_KINDS.get(kind.name)
    if known is not None and known != kind:
        raise ParameterError(f"a controller kind named '{kind.name}' is registered already ({known.description}); "
                             f"expected a new name, got '{kind.name}'")
    CONTROLLER_KINDS[kind.name] = kind
    return kind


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


def make_controller(name: str | ControllerKind, model: GliderModel, settings: Settings,
                    plan: MissionPlan | None = None, *, file: str | Path | None = None) -> MissionController:
    """A controller of kind ``name`` (a registered name or the entry itself) on ``model``: flying ``plan``
    (its own :class:`PlanMission`), else the settings' sawtooth; ``file``: the path a kind that flies a
    file needs."""
    kind = name if isinstance(name, ControllerKind) else controller_kind(name, plan=plan is not None)
    if plan is not None and not kind.flies_plans:
        raise ParameterError(f"the controller kind '{kind.name}' cannot fly a mission plan")
    mission = PlanMission(model, plan, settings) if plan is not None else None
    return kind.make(model, settings, mission, file)


def plan_controllers(model: GliderModel, plan: MissionPlan, settings: Settings, *,
                     baselines: bool = True) -> list[MissionController]:
    """The MPC (and with ``baselines`` every other kind that flies plans) on the plan, each with its own
    :class:`PlanMission`."""
    names = [k.name for k in CONTROLLER_KINDS.values()
             if k.flies_plans and k.file is None and (baselines or k.name == "mpc")]
    return [make_controller(n, model, settings, plan) for n in names]


def sawtooth_controllers(model: GliderModel, settings: Settings, *, baselines: bool = True) -> list[MissionController]:
    """The MPC (and with ``baselines`` every other kind) on the settings' sawtooth mission."""
    names = [k.name for k in CONTROLLER_KINDS.values() if k.file is None and (baselines or k.name == "mpc")]
    return [make_controller(n, model, settings) for n in names]
