"""QP backends of the MPC: one protocol (:class:`QpBackend`) and the project's own status
(:class:`QpStatus`).

=========  ==========================================================================
``osqp``   OSQP, ADMM on the sparse QP: :mod:`.osqp_solver`
=========  ==========================================================================
"""

from __future__ import annotations

from collections.abc import Callable

from controller.mpc.backends.base import BackendResult, QpBackend, QpProblem, QpStatus
from controller.mpc.backends.osqp_solver import OsqpBackend
from controller.settings import MpcSettings

BACKENDS: dict[str, Callable[[QpProblem, MpcSettings], QpBackend]] = {"osqp": OsqpBackend}
"""Each backend by its name."""


def make_backend(problem: QpProblem, settings: MpcSettings) -> QpBackend:
    """The backend of the settings, set up on ``problem``."""
    return BACKENDS["osqp"](problem, settings)


__all__ = ["BACKENDS", "BackendResult", "OsqpBackend", "QpBackend", "QpProblem", "QpStatus", "make_backend"]
