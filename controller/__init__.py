"""Pitch control of the HTAUV: MPC on OSQP, mission logic, closed-loop runs, baselines, analysis.

Submodules are imported on demand (``from controller.mpc.controller import MpcController``) so that
importing the package stays cheap.
"""
