"""The public path of the closed-loop engine: ``from controller.closed_loop import run_mission``.

The engine lives in :mod:`controller.missions.closed_loop`; its result in :mod:`controller.missions.result`.
"""

from controller.missions.closed_loop import (
    LIMIT_TOL,
    MAX_STEPS,
    STATUS_COMPLETED,
    STATUS_PLANT_FAILURE,
    STATUS_TIME_LIMIT,
    MissionResult,
    compare,
    rms,
    run_mission,
)

__all__ = ["LIMIT_TOL", "MAX_STEPS", "STATUS_COMPLETED", "STATUS_PLANT_FAILURE", "STATUS_TIME_LIMIT",
           "MissionResult", "compare", "rms", "run_mission"]
