"""The model-predictive pitch controller: the controller, its condensed QP and backends, the phase
models it predicts with, and the disturbance filter.

``from controller.mpc import MpcController`` is the public path of the controller
(:class:`controller.mpc.controller.MpcController`).
"""

from controller.mpc.controller import MpcController

__all__ = ["MpcController"]
