"""The constant disturbances the estimator adds to the phase model, for offset-free tracking.

- ``pitch_acceleration`` (rad/s^2): an unmodelled pitch acceleration, entering the pitch rate ``q``;
- ``buoyancy_offset`` (m): a buoyancy / trim error expressed as an equivalent piston offset,
  entering the velocities and pitch rate as a piston displacement would.

Kept apart from :mod:`controller.mpc.estimator` so that the settings can name them without importing
the filter's dependencies.
"""

from __future__ import annotations

from plant.model import Signal

DISTURBANCES: tuple[Signal, ...] = (
    Signal("pitch_acceleration", "rad/s^2", "unmodelled pitch acceleration"),
    Signal("buoyancy_offset", "m", "buoyancy / trim error as an equivalent piston offset"),
)
"""The disturbance states, in the order of the estimate ``d_hat``."""

DISTURBANCE_NAMES: tuple[str, ...] = tuple(d.name for d in DISTURBANCES)
