"""Steady glides (trim points) of the glide model.

In a steady glide the velocities, pitch and actuators are constant. For either
vehicle five quantities describe one: the angle of attack ``alpha``, the glide
angle ``zeta``, the speed ``V`` and two actuator positions (HTAUV: piston
``d_p`` and elevator ``delta``; Slocum: sliding mass ``r_p1`` and ballast
``m_b``). The three balance equations (surge, heave, pitch) leave two to be
chosen: fix any two of glide angle, pitch, speed, net buoyancy / piston position,
elevator angle (HTAUV) or sliding-mass position (Slocum), and :func:`steady_glide`
solves for the rest with a CasADi Newton root finder on the model's own
right-hand side, so the trim is exact for the model (residual ~1e-12), at the
depth asked for in the parameter set's water column.

A vehicle with thrusters also flies level (:func:`steady_level`: thrust, elevator and piston at a
depth and speed, the pitch given or that of least thrust) and hovers (:func:`hover`).
"""

from plant.trim.explain import BOUNDARY_BISECTIONS, BOUNDARY_SWEEP
from plant.trim.glide import steady_glide
from plant.trim.level import hover, max_level_speed, steady_level
from plant.trim.point import TRIM_RESIDUAL_TOL, TrimPoint
from plant.trim.solve import min_glide_angle

__all__ = ["BOUNDARY_BISECTIONS", "BOUNDARY_SWEEP", "TRIM_RESIDUAL_TOL", "TrimPoint", "hover", "max_level_speed",
           "min_glide_angle", "steady_glide", "steady_level"]
