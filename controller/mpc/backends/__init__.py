"""QP backends of the MPC: one protocol (:class:`QpBackend`), the project's own status
(:class:`QpStatus`), and the solvers by the name ``[mpc] solver`` gives.

=========  ==========================================================================
``osqp``   OSQP, ADMM on the sparse QP (the default): :mod:`.osqp_solver`
``daqp``   DAQP, a dual active-set solver for small dense QPs: :mod:`.daqp_solver`
=========  ==========================================================================
"""

from __future__ import annotations

from collections.abc import Callable

from controller.mpc.backends.base import BackendResult, QpBackend, QpProblem, QpStatus
from controller.mpc.backends.daqp_solver import DaqpBackend
from controller.mpc.backends.osqp_solver import OsqpBackend
from controller.settings import MpcSettings

BACKENDS: dict[str, Callable[[QpProblem, MpcSettings], QpBackend]] = {"osqp": OsqpBackend, "daqp": DaqpBackend}
"""Each backend by its name in ``[mpc] solver``."""


def make_backend(problem: QpProblem, settings: MpcSettings) -> QpBackend:
    """The backend ``settings.solver`` names, set up on ``problem``."""
    return BACKENDS[settings.solver](problem, settings)


__all__ = ["BACKENDS", "BackendResult", "DaqpBackend", "OsqpBackend", "QpBackend", "QpProblem", "QpStatus",
           "make_backend"]
