"""The MPC as a Co-Simulation FMU (FMI 2.0 and 3.0) around the generated C core, and the Python side that
drives such an FMU as a mission controller.

* :mod:`fmu.controller.core` -- the core's sources and name tables (:mod:`controller.mpc.export`);
* :mod:`fmu.controller.layout` -- the FMU's variables;
* :mod:`fmu.controller.description` -- ``modelDescription.xml``, ``buildDescription.xml``, the C tables;
* :mod:`fmu.controller.build` -- compiling and packaging (:func:`build_controller_fmu`);
* :mod:`fmu.controller.schedule` -- a plan's modes and set points as a recorded time table and its FMU;
* :mod:`fmu.controller.fmu_controller` -- :class:`FmuController`, the FMU as a mission controller.

Importing the package registers the controller kind ``"fmu"`` (:data:`CONTROLLER_KIND`) in
:mod:`controller.kinds`, so a campaign's ``[controllers.NAME]`` with ``kind = "fmu"`` and ``file = "mpc.fmu"``
flies a controller FMU.
"""

from controller.kinds import ControllerKind, register_controller_kind
from fmu.controller.build import build_controller_fmu
from fmu.controller.fmu_controller import FmuController
from fmu.controller.schedule import Schedule, build_schedule_fmu, record_schedule

CONTROLLER_KIND = register_controller_kind(ControllerKind(
    "fmu", "fmu.controller.fmu_controller:FmuController", True,
    "a controller FMU of 'htauv fmu build --controller' (its 'file')", file="controller FMU"))
"""The controller kind of a controller FMU, its factory named by module path (a campaign's worker imports it)."""

__all__ = ["CONTROLLER_KIND", "FmuController", "Schedule", "build_controller_fmu", "build_schedule_fmu",
           "record_schedule"]
