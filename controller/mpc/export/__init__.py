"""The MPC as generated C: the core of :class:`~controller.mpc.controller.MpcController` for a vehicle computer,
an FMU or the Python controller's ``[mpc] backend = "c"``.

- :mod:`~controller.mpc.export.tables`: the core's tables from the controller's own matrices (exact constants);
- :mod:`~controller.mpc.export.solver`: each phase's QP as OSQP generated code, its per-instance regions, and
  the navigation outputs as CasADi generated code;
- ``c/htauv_mpc.h``, ``c/htauv_mpc.c``: the documented API and the discrete logic, written once;
- :mod:`~controller.mpc.export.build`: the source tree, what the core cannot bake, the compiled library;
- :mod:`~controller.mpc.export.runtime`: the compiled core through ctypes (the ``"c"`` backend);
- :mod:`~controller.mpc.export.commanded`: the core's modes and set points as a mission, in Python;
- :mod:`~controller.mpc.export.library`: the library folder of ``htauv mpc export``.
"""

from controller.mpc.export.build import check_bakeable, core_library, core_settings_file, write_sources
from controller.mpc.export.commanded import CommandedMission, leg_commands
from controller.mpc.export.library import export_library, write_replay_csv

__all__ = ["CommandedMission", "check_bakeable", "core_library", "core_settings_file", "export_library",
           "leg_commands", "write_replay_csv", "write_sources"]
